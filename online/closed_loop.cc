#include "online/closed_loop.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>

#include "io/errors.h"
#include "online/stage_cost.h"

namespace cms {
namespace {

VecY ReferenceAt(const Recording& r, int i) {
  const int n = static_cast<int>(r.time.size());
  i = std::clamp(i, 0, n - 1);
  VecY y;
  y << r.specific_force.row(i).transpose(), r.angular_velocity.row(i).transpose();
  return y;
}

// The offline state at fractional stage index s (linear interpolation, clamped to the ends).
VecX OfflineStateAt(const Trajectory& t, double s) {
  const int n = static_cast<int>(t.time.size());
  s = std::clamp(s, 0.0, static_cast<double>(n - 1));
  const int k = std::min(static_cast<int>(std::floor(s)), n - 1);
  const int k1 = std::min(k + 1, n - 1);
  const double f = s - k;
  VecX x;
  x << (1 - f) * t.q.row(k).transpose() + f * t.q.row(k1).transpose(),
      (1 - f) * t.v.row(k).transpose() + f * t.v.row(k1).transpose();
  return x;
}

double LimitViolation(const AxisLimits& lim, const VecX& x, const VecU& u) {
  double worst = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < kNumAxes; ++i) {
    worst = std::max({worst, x[i] - lim.q_max[i], lim.q_min[i] - x[i],
                      std::abs(x[kNumAxes + i]) - lim.v_max[i], std::abs(u[i]) - lim.u_max[i]});
  }
  return worst;
}

template <typename Model>
Trajectory Run(const CmsParameters& params, const Recording& reference,
               const ClosedLoopOptions& options, ClosedLoopSummary* summary) {
  using State = typename Model::State;
  const auto wall_start = std::chrono::steady_clock::now();
  const int n = static_cast<int>(reference.time.size());
  const int N = params.horizon;
  const int m = params.stage_steps;
  RtiController<Model> controller(params, options.rti);

  VecX x_initial = params.x_neutral();
  if (options.warm_start != nullptr) {
    const Trajectory& ws = *options.warm_start;
    x_initial << ws.q.row(0).transpose(), ws.v.row(0).transpose();
    std::vector<State> xs(N + 1, State::Zero());
    std::vector<VecU> us(N, VecU::Zero());
    const int rows = static_cast<int>(ws.time.size());
    for (int k = 0; k <= N; ++k) {
      xs[k].template head<kNx>() = OfflineStateAt(ws, k);
      if (k < N) us[k] = ws.u.row(std::min(k, rows - 1)).transpose();
    }
    controller.SetWorkingTrajectory(xs, us);
  } else {
    State x0 = State::Zero();
    x0.template head<kNx>() = x_initial;
    controller.Reset(x0);
  }
  PlantSimulator plant(params, options.plant, x_initial);
  AxisKalmanFilter kalman(params, options.kalman);
  kalman.Reset(x_initial);

  Trajectory out;
  out.model = Model::kName;
  out.stage_time = params.stage_time();
  out.time = reference.time;
  out.q.resize(n, kNumAxes);
  out.v.resize(n, kNumAxes);
  out.u.resize(n, kNumAxes);
  out.y_reference.resize(n, kNy);
  out.y_model.resize(n, kNy);
  out.y_measured.resize(n, kNy);
  out.timing_preparation.resize(n);
  out.timing_feedback.resize(n);

  std::vector<VecY> preview(N + 1);
  State x0 = State::Zero();
  double max_violation = -std::numeric_limits<double>::infinity();
  size_t next_fault = 0;
  std::vector<std::pair<int, InjectedFault>> faults = options.faults;
  std::sort(faults.begin(), faults.end());
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k <= N; ++k) preview[k] = ReferenceAt(reference, i + k * m);
    if (options.track_warm_start_states && options.warm_start != nullptr) {
      auto& x_ref = controller.mutable_state_reference();
      for (int k = 0; k <= N; ++k) {
        x_ref[k] = OfflineStateAt(*options.warm_start, static_cast<double>(i) / m + k);
      }
    }
    while (next_fault < faults.size() && faults[next_fault].first <= i) {
      if (faults[next_fault].first == i) controller.InjectFault(faults[next_fault].second);
      ++next_fault;
    }
    controller.Prepare();
    const PlantMeasurement meas = plant.Measure();
    kalman.Update(meas.q, meas.v_axes_0_7);
    // The vibration state (AM) is the controller's own prediction: the shifted plan's first state.
    x0 = Model::FromAxisState(kalman.state(), controller.working_states()[0]);
    const VecX x_plant = plant.state();
    const RtiCommand command = controller.Feedback(x0, preview);
    const VecU u_applied = plant.Step(command.increment);
    kalman.Predict(command.acceleration);

    State x_model = x0;
    x_model.template head<kNx>() = x_plant;
    out.q.row(i) = x_plant.head<kNumAxes>().transpose();
    out.v.row(i) = x_plant.tail<kNumAxes>().transpose();
    out.u.row(i) = u_applied.transpose();
    out.y_reference.row(i) = preview[0].transpose();
    out.y_model.row(i) = controller.model().Output(x_model, u_applied).transpose();
    out.y_measured.row(i) = plant.imu().transpose();
    out.timing_preparation[i] = controller.last_step().preparation_time_s;
    out.timing_feedback[i] = controller.last_step().feedback_time_s;
    max_violation = std::max(max_violation, LimitViolation(params.limits, x_plant, u_applied));
    if (options.progress) options.progress(i + 1, n);
  }
  max_violation = std::max(max_violation, LimitViolation(params.limits, plant.state(), VecU::Zero()));

  const RtiSummary& rs = controller.summary();
  out.status = rs.fallbacks == 0 ? "completed" : "completed_with_fallbacks";
  out.objective = MeanStageCost(params, out, params.x_neutral());
  out.numeric_attributes["steps"] = static_cast<double>(rs.steps);
  out.numeric_attributes["fallbacks"] = static_cast<double>(rs.fallbacks);
  out.numeric_attributes["limited_commands"] = static_cast<double>(rs.limited_commands);
  out.numeric_attributes["mean_qp_iterations"] =
      rs.steps > 0 ? static_cast<double>(rs.qp_iteration_total) / rs.steps : 0.0;
  out.numeric_attributes["max_limit_violation"] = max_violation;
  out.numeric_attributes["sample_time"] = params.sample_time;
  std::vector<double> prep(out.timing_preparation.data(), out.timing_preparation.data() + n);
  std::vector<double> feed(out.timing_feedback.data(), out.timing_feedback.data() + n);
  const TimingStats ps = ComputeTimingStats(prep), fs = ComputeTimingStats(feed);
  out.numeric_attributes["preparation_median_s"] = ps.median;
  out.numeric_attributes["preparation_p99_s"] = ps.p99;
  out.numeric_attributes["preparation_max_s"] = ps.max;
  out.numeric_attributes["feedback_median_s"] = fs.median;
  out.numeric_attributes["feedback_p99_s"] = fs.p99;
  out.numeric_attributes["feedback_max_s"] = fs.max;
  out.string_attributes["plant"] = ToString(options.plant.kind);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  out.numeric_attributes["wall_time_s"] = wall;
  if (summary != nullptr) {
    summary->rti = rs;
    summary->wall_time_s = wall;
    summary->max_limit_violation = max_violation;
    summary->preparation_time_s = std::move(prep);
    summary->feedback_time_s = std::move(feed);
  }
  return out;
}

}  // namespace

ControllerModel ParseControllerModel(const std::string& text) {
  std::string t = text;
  for (char& c : t) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (t == "sm") return ControllerModel::kSm;
  if (t == "am") return ControllerModel::kAm;
  throw InputError("unknown model '" + text + "' (expected sm or am)");
}

const char* ToString(ControllerModel model) { return model == ControllerModel::kSm ? "SM" : "AM"; }

TimingStats ComputeTimingStats(std::vector<double> samples) {
  TimingStats s;
  if (samples.empty()) return s;
  std::sort(samples.begin(), samples.end());
  const auto rank = [&](double p) {
    const size_t r = static_cast<size_t>(std::ceil(p * samples.size()));
    return samples[std::clamp<size_t>(r, 1, samples.size()) - 1];
  };
  s.median = rank(0.5);
  s.p99 = rank(0.99);
  s.max = samples.back();
  return s;
}

Trajectory RunClosedLoop(const CmsParameters& params, const Recording& reference,
                         const ClosedLoopOptions& options, ClosedLoopSummary* summary) {
  const int n = static_cast<int>(reference.time.size());
  if (std::abs(reference.sample_time - params.sample_time) > 1e-9) {
    throw InputError("reference sample time " + std::to_string(reference.sample_time) +
                     " s is not the controller's t_s = " + std::to_string(params.sample_time) + " s");
  }
  if (n < params.stage_steps + 1) {
    throw InputError("reference has " + std::to_string(n) + " samples, fewer than one stage");
  }
  if (options.warm_start != nullptr) {
    const Trajectory& ws = *options.warm_start;
    if (std::abs(ws.stage_time - params.stage_time()) > 1e-9) {
      throw InputError("warm start has stage_time " + std::to_string(ws.stage_time) +
                       " s, the controller uses " + std::to_string(params.stage_time()) + " s");
    }
    const double span = reference.time[n - 1] - reference.time[0];
    const double ws_span = ws.time[ws.time.size() - 1] - ws.time[0];
    if (std::abs(span - ws_span) > params.stage_time() + 1e-9) {
      throw InputError("warm start covers " + std::to_string(ws_span) + " s, the reference " +
                       std::to_string(span) + " s: not the same recording");
    }
  }
  if (options.model == ControllerModel::kSm) {
    return Run<PlainStageModel>(params, reference, options, summary);
  }
  return Run<AugmentedStageModel>(params, reference, options, summary);
}

}  // namespace cms
