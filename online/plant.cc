#include "online/plant.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/kinematics.h"
#include "io/errors.h"

namespace cms {
namespace {

// Samples of a pure delay `tau` at sample time `ts`: round(tau / ts) (0.072 s / 12 ms = 6).
int DelaySamples(double tau, double ts, const char* what) {
  if (!(std::isfinite(tau) && tau >= 0.0)) {
    throw std::invalid_argument(std::string("PlantSimulator: ") + what + " must be finite and >= 0");
  }
  const double samples = std::round(tau / ts);
  if (samples > 1e6) throw std::invalid_argument(std::string("PlantSimulator: ") + what + " is too long");
  return static_cast<int>(samples);
}

}  // namespace

PlantKind ParsePlantKind(const std::string& name) {
  if (name == "ideal") return PlantKind::kIdeal;
  if (name == "vibration") return PlantKind::kVibration;
  throw InputError("unknown plant kind '" + name + "' (expected 'ideal' or 'vibration')");
}

const char* ToString(PlantKind kind) {
  switch (kind) {
    case PlantKind::kIdeal:
      return "ideal";
    case PlantKind::kVibration:
      return "vibration";
  }
  return "unknown";
}

bool PlantOptions::IsValid(std::string* why) const {
  const auto check = [&](double value, const char* name) {
    if (std::isfinite(value) && value >= 0.0) return true;
    if (why != nullptr) *why = std::string(name) + " must be finite and >= 0";
    return false;
  };
  if (kind != PlantKind::kIdeal && kind != PlantKind::kVibration) {
    if (why != nullptr) *why = "unknown plant kind";
    return false;
  }
  return check(imu_force_noise, "imu_force_noise") && check(imu_rate_noise, "imu_rate_noise") &&
         check(position_noise, "position_noise") && check(velocity_noise, "velocity_noise");
}

void ApplyPlantConfig(ConfigFile& config, PlantOptions* options) {
  const auto take_noise = [&](const std::string& key, double* out) {
    if (!config.Has(key)) return;
    const double value = config.TakeScalar(key);
    if (value < 0.0) {
      throw ConfigError(config.Where(key) + ": key '" + key + "' must be >= 0 (a standard deviation)");
    }
    *out = value;
  };
  take_noise("plant.imu_force_noise", &options->imu_force_noise);
  take_noise("plant.imu_rate_noise", &options->imu_rate_noise);
  take_noise("plant.position_noise", &options->position_noise);
  take_noise("plant.velocity_noise", &options->velocity_noise);
  const std::string seed_key = "plant.seed";
  if (config.Has(seed_key)) {
    const double value = config.TakeScalar(seed_key);
    if (value != std::floor(value) || value < 0.0 || value > 4294967295.0) {
      throw ConfigError(config.Where(seed_key) + ": key '" + seed_key +
                        "' must be an integer in [0, 4294967295]");
    }
    options->seed = static_cast<uint32_t>(value);
  }
}

PlantSimulator::PlantSimulator(const CmsParameters& params, const PlantOptions& options,
                               const VecX& x_initial)
    : params_(params),
      options_(options),
      x_(x_initial),
      imu_rng_(options.seed),
      // A fixed odd offset decorrelates the sensor stream from the IMU stream for the same seed.
      sensor_rng_(options.seed ^ 0x9E3779B9u) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("PlantOptions: " + why);
  const double ts = params.sample_time;
  if (!(std::isfinite(ts) && ts > 0.0)) {
    throw std::invalid_argument("PlantSimulator: sample_time must be positive");
  }
  if (!x_initial.allFinite()) throw std::invalid_argument("PlantSimulator: initial state is not finite");
  vibration_ = DiscretizeVibration(params, ts);
  delay_samples_.fill(0);
  if (options.kind == PlantKind::kVibration) {
    const char* names[3] = {"vibration_x delay", "vibration_y delay", "vibration_z delay"};
    for (int c = 0; c < 3; ++c) delay_samples_[c] = DelaySamples(params.vibration[c].delay, ts, names[c]);
    const int omega_delay = DelaySamples(params.angular_velocity_delay, ts, "angular_velocity_delay");
    for (int c = 3; c < kNy; ++c) delay_samples_[c] = omega_delay;
  }
  const int max_delay = *std::max_element(delay_samples_.begin(), delay_samples_.end());
  // Rest value of the delay line: zero deviation of f (i.e. f0) and zero angular velocity.
  delay_line_ = Eigen::Matrix<double, kNy, Eigen::Dynamic>::Zero(kNy, max_delay + 1);
  head_ = 0;
  // Before the first Step the IMU reads the rest value.
  imu_noise_free_.head<3>() = vibration_.f_rest;
  imu_noise_free_.tail<3>().setZero();
  imu_ = imu_noise_free_;
}

VecU PlantSimulator::Step(const VecAxes& increment) {
  const double ts = params_.sample_time;
  const VecAxes v = x_.tail<kNumAxes>();
  // eq. (3): the average acceleration that the increment implies.
  const VecU u = (increment - ts * v) / (ts * ts);
  const VecY y = InertialOutput(params_, x_, u);  // y(x_k, u_k), eq. (10)

  if (options_.kind == PlantKind::kIdeal) {
    imu_noise_free_ = y;
  } else {
    const Vec3& f0 = vibration_.f_rest;
    const int length = static_cast<int>(delay_line_.cols());
    head_ = (head_ + 1) % length;
    delay_line_.col(head_).head<3>() = y.head<3>() - f0;
    delay_line_.col(head_).tail<3>() = y.tail<3>();
    VecY delayed;
    for (int c = 0; c < kNy; ++c) delayed(c) = delay_line_(c, (head_ - delay_samples_[c] + length) % length);
    // Rational part of Table IV on the delayed deviation (same convention as eq. 16: the output uses
    // the state before the update).
    const Vec3 deviation = delayed.head<3>();
    imu_noise_free_.head<3>() = f0 + vibration_.C_v * w_ + vibration_.D_v * deviation;
    imu_noise_free_.tail<3>() = delayed.tail<3>();
    const VecW w_next = vibration_.A_v * w_ + vibration_.B_v * deviation;
    w_ = w_next;
  }
  for (int c = 0; c < 3; ++c) imu_(c) = imu_noise_free_(c) + options_.imu_force_noise * imu_normal_(imu_rng_);
  for (int c = 3; c < kNy; ++c)
    imu_(c) = imu_noise_free_(c) + options_.imu_rate_noise * imu_normal_(imu_rng_);

  // eq. (2): the position controller follows the increment.
  x_.head<kNumAxes>() += increment;
  x_.tail<kNumAxes>() = increment / ts;
  ++steps_;
  return u;
}

PlantMeasurement PlantSimulator::Measure() {
  PlantMeasurement m;
  for (int i = 0; i < kNumAxes; ++i) m.q(i) = x_(i) + options_.position_noise * sensor_normal_(sensor_rng_);
  m.v_axes_0_7(0) = x_(kNumAxes + 0) + options_.velocity_noise * sensor_normal_(sensor_rng_);
  m.v_axes_0_7(1) = x_(kNumAxes + 7) + options_.velocity_noise * sensor_normal_(sensor_rng_);
  return m;
}

}  // namespace cms
