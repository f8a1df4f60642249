#include "io/vehicle_maneuver.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "io/errors.h"

namespace cms {
namespace {

constexpr double kGravity = 9.81;       // [m/s^2], the project's |g| (docs/model.md)
constexpr int kSubSteps = 12;           // RK4 steps per sample
constexpr double kSteeringLag = 0.05;   // [s], first-order lag of the steering actuator

// x = [X, Y, psi, v_y, r, phi, phi', delta].
using VehicleState = Eigen::Matrix<double, 8, 1>;

struct Path {
  double x1, x2, x3, x4, offset;  // starts and ends of the two transitions [m]
  double Lateral(double x) const {
    if (x <= x1 || x >= x4) return 0.0;
    if (x < x2) return offset * 0.5 * (1.0 - std::cos(M_PI * (x - x1) / (x2 - x1)));
    if (x <= x3) return offset;
    return offset * 0.5 * (1.0 + std::cos(M_PI * (x - x3) / (x4 - x3)));
  }
};

class SingleTrack {
 public:
  SingleTrack(const DoubleLaneChangeOptions& o, const Path& path)
      : o_(o), v_(o.speed_kmh / 3.6), path_(path) {}

  double Speed() const { return v_; }

  // The driver's steering command at the wheels (before the actuator).
  double SteeringCommand(const VehicleState& x) const {
    const double ahead = v_ * o_.preview_time;
    const double target = path_.Lateral(x[0] + ahead);
    const double predicted = x[1] + ahead * std::sin(x[2]);
    const double delta = o_.path_gain * (target - predicted) - o_.yaw_damping * x[4];
    return std::clamp(delta, -o_.max_steering, o_.max_steering);
  }

  // Lateral acceleration a_y = v_y' + v r and the state derivative.
  VehicleState Derivative(const VehicleState& x, double* a_y = nullptr) const {
    const VehicleParameters& p = o_.vehicle;
    const double vy = x[3], r = x[4], phi = x[5], phi_rate = x[6], delta = x[7];
    const double front = p.front_cornering * (delta - (vy + p.front_axle * r) / v_);
    const double rear = p.rear_cornering * (-(vy - p.rear_axle * r) / v_);
    const double lateral = (front + rear) / p.mass;  // a_y
    const double w = 2.0 * M_PI * p.roll_frequency;
    VehicleState d;
    d[0] = v_ * std::cos(x[2]) - vy * std::sin(x[2]);
    d[1] = v_ * std::sin(x[2]) + vy * std::cos(x[2]);
    d[2] = r;
    d[3] = lateral - v_ * r;
    d[4] = (p.front_axle * front - p.rear_axle * rear) / p.yaw_inertia;
    d[5] = phi_rate;
    d[6] = w * w * (p.roll_gradient * lateral - phi) - 2.0 * p.roll_damping * w * phi_rate;
    d[7] = std::clamp((SteeringCommand(x) - delta) / kSteeringLag, -o_.max_steering_rate,
                      o_.max_steering_rate);
    if (a_y != nullptr) *a_y = lateral;
    return d;
  }

 private:
  const DoubleLaneChangeOptions& o_;
  double v_;
  Path path_;
};

}  // namespace

Recording MakeDoubleLaneChange(const DoubleLaneChangeOptions& o) {
  if (!(o.speed_kmh > 0.0) || !std::isfinite(o.speed_kmh)) throw InputError("--speed must be > 0 km/h");
  if (!(o.sample_time > 0.0)) throw InputError("sample time must be > 0");
  if (!(o.offset >= 0.0) || !(o.transition_1 > 0.0) || !(o.transition_2 > 0.0) || !(o.side_lane >= 0.0) ||
      !(o.entry >= 0.0) || !(o.exit >= 0.0) || !(o.lead_in >= 0.0) || !(o.tail >= 0.0)) {
    throw InputError("double lane change: lengths must be >= 0 and transitions > 0");
  }
  const double v = o.speed_kmh / 3.6;
  Path path;
  path.offset = o.offset;
  path.x1 = v * o.lead_in + o.entry;
  path.x2 = path.x1 + o.transition_1;
  path.x3 = path.x2 + o.side_lane;
  path.x4 = path.x3 + o.transition_2;
  const double duration = (path.x4 + o.exit) / v + o.tail;
  const SingleTrack car(o, path);
  const Eigen::Index n = std::lround(duration / o.sample_time) + 1;

  Recording rec;
  rec.sample_time = o.sample_time;
  rec.time.resize(n);
  rec.specific_force.resize(n, 3);
  rec.angular_velocity.resize(n, 3);
  VehicleState x = VehicleState::Zero();
  const double h = o.sample_time / kSubSteps;
  double max_ay = 0.0, max_r = 0.0, max_error = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double a_y = 0.0;
    car.Derivative(x, &a_y);
    const double vy = x[3], r = x[4], phi = x[5];
    const double a_x = -vy * r;
    rec.time[i] = i * o.sample_time;
    rec.specific_force.row(i) << -a_x, -a_y * std::cos(phi) - kGravity * std::sin(phi),
        a_y * std::sin(phi) - kGravity * std::cos(phi);
    rec.angular_velocity.row(i) << x[6], r * std::sin(phi), r * std::cos(phi);
    max_ay = std::max(max_ay, std::abs(a_y));
    max_r = std::max(max_r, std::abs(r));
    max_error = std::max(max_error, std::abs(x[1] - path.Lateral(x[0])));
    for (int j = 0; j < kSubSteps; ++j) {  // RK4
      const VehicleState k1 = car.Derivative(x);
      const VehicleState k2 = car.Derivative(x + 0.5 * h * k1);
      const VehicleState k3 = car.Derivative(x + 0.5 * h * k2);
      const VehicleState k4 = car.Derivative(x + h * k3);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
  rec.string_attributes["source"] = "double_lane_change";
  rec.numeric_attributes["speed_kmh"] = o.speed_kmh;
  rec.numeric_attributes["offset"] = o.offset;
  rec.numeric_attributes["max_lateral_acceleration"] = max_ay;
  rec.numeric_attributes["max_yaw_rate"] = max_r;
  rec.numeric_attributes["max_path_error"] = max_error;
  ValidateRecording(rec, "double lane change");
  return rec;
}

}  // namespace cms
