#include "online/closed_loop.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <thread>

#include "io/errors.h"
#include "io/h5_util.h"
#include "online/presets.h"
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
               const ClosedLoopOptions& options, ClosedLoopSummary* summary, SupervisorTrace* trace) {
  using State = typename Model::State;
  const auto wall_start = std::chrono::steady_clock::now();
  const int n = static_cast<int>(reference.time.size());
  const int N = params.horizon;
  const int m = params.stage_steps;
  const double ts = params.sample_time;

  VecX x_initial = params.x_neutral();
  if (options.warm_start != nullptr) {
    x_initial << options.warm_start->q.row(0).transpose(), options.warm_start->v.row(0).transpose();
  }
  ControlCycleOptions cycle_options = options.cycle;
  cycle_options.rti = options.rti;
  cycle_options.kalman = options.kalman;
  cycle_options.initial_state = SupervisorState::kCueing;  // the run starts at rest where it should
  ControlCycle<Model> cycle(params, cycle_options, x_initial);
  RtiController<Model>& controller = cycle.controller();
  if (options.warm_start != nullptr) StartOnPlan(*options.warm_start, &controller);
  PlantSimulator plant(options.plant_params != nullptr ? *options.plant_params : params, options.plant,
                       x_initial);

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
  if (trace != nullptr) {
    trace->state.resize(n);
    trace->measurement_replaced.resize(n);
    trace->fault_injected.resize(n);
    trace->reference_age.resize(n);
    trace->rti_status.resize(n);
    trace->faults = options.faults;
  }

  std::vector<VecY> preview(N + 1);
  double max_violation = -std::numeric_limits<double>::infinity();
  long replaced = 0, qp_failures = 0;
  int last_fresh = 0;  // the last sample whose reference reached the controller
  std::vector<std::string> dumps;
  // The faults active at sample i: on its measurement and reference, and those injected into the QP
  // of the preparation before its step.
  struct ActiveFaults {
    bool nan_measurement = false, jump = false, stale = false;
    int injected = 0;
  };
  const auto active_at = [&](int i) {
    ActiveFaults a;
    for (const FaultInjection& f : options.faults) {
      if (i < f.step || i >= f.step + f.count) continue;
      a.injected = std::max(a.injected, static_cast<int>(f.kind));
      a.nan_measurement |= f.kind == FaultKind::kNanMeasurement;
      a.jump |= f.kind == FaultKind::kMeasurementJump;
      a.stale |= f.kind == FaultKind::kStaleReference;
    }
    return a;
  };
  // The preparation for sample i, with the reference (its preview) that sample's step uses.
  const auto prepare = [&](int i) {
    for (const FaultInjection& f : options.faults) {
      if (i < f.step || i >= f.step + f.count) continue;
      if (f.kind == FaultKind::kQpFailure) controller.InjectFault(InjectedFault::kQpFailure);
      if (f.kind == FaultKind::kNonFiniteSolution) controller.InjectFault(InjectedFault::kNonFiniteSolution);
    }
    if (!active_at(i).stale) {
      last_fresh = i;
      for (int k = 0; k <= N; ++k) preview[k] = ReferenceAt(reference, i + params.stage_offset(k));
    }
    if (options.track_warm_start_states && options.warm_start != nullptr) {
      auto& x_ref = controller.mutable_state_reference();
      for (int k = 0; k <= N; ++k) {
        x_ref[k] = OfflineStateAt(*options.warm_start, static_cast<double>(i + params.stage_offset(k)) / m);
      }
    }
    cycle.Prepare(&preview);
  };
  // As the live runtime: each step when its sample is due (with a cycle period), the preparation for
  // the next one right after it, so that a second plan on the worker has the rest of the cycle. The
  // first preparation is the previous cycle's: the first step is due when it is done.
  // The plan for sample 0 is converged before the run (nothing waits for it yet); the cycles then take
  // rti.max_sqp_iterations each (docs/online.md, "The first plan").
  cycle.ConvergeNextPlan();
  prepare(0);
  const double first_plan_time = cycle.last_preparation_time_s();
  const auto loop_start = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) {
    if (options.cycle_period_s > 0.0) {
      std::this_thread::sleep_until(loop_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                     std::chrono::duration<double>(i * options.cycle_period_s)));
    }
    // Without a cycle period a cycle lasts as long as its work: a second plan on the worker is waited
    // for here (its comparison is then the one-thread run's); with one, the step does not wait (live).
    if (options.cycle_period_s <= 0.0 && cycle.plan_worker() != nullptr) cycle.plan_worker()->Wait();
    const ActiveFaults faults = active_at(i);
    const bool nan_measurement = faults.nan_measurement, jump = faults.jump;
    const int injected = faults.injected;
    PlantMeasurement meas = plant.Measure();
    if (nan_measurement) {
      meas.q.setConstant(std::numeric_limits<double>::quiet_NaN());
      meas.v_axes_0_7.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    if (jump) meas.q.array() += kInjectedJump;
    const VecX x_plant = plant.state();
    CycleInput input;
    input.time = reference.time[i];
    input.q_measured = meas.q;
    input.v_measured_axes_0_7 = meas.v_axes_0_7;
    input.preview = &preview;
    input.reference_age_s = (i - last_fresh) * ts;
    const CycleOutput step = cycle.Step(input);
    const VecU u_applied = plant.Step(step.command.increment);
    const std::string dump = cycle.WritePendingQpDump();  // outside the cycle
    if (!dump.empty()) dumps.push_back(dump);
    if (step.verdict != MeasurementVerdict::kAccepted) ++replaced;
    if (step.qp_ran && step.rti_status != RtiStatus::kOk) ++qp_failures;

    State x_model = controller.working_states()[0];
    x_model.template head<kNx>() = x_plant;
    out.q.row(i) = x_plant.head<kNumAxes>().transpose();
    out.v.row(i) = x_plant.tail<kNumAxes>().transpose();
    out.u.row(i) = u_applied.transpose();
    out.y_reference.row(i) = ReferenceAt(reference, i).transpose();
    out.y_model.row(i) = controller.model().Output(x_model, u_applied).transpose();
    out.y_measured.row(i) = plant.imu().transpose();
    // Both plans' with two; sample 0's plan was converged before the run, which no cycle waited for (its
    // time is the attribute first_plan_time_s).
    out.timing_preparation[i] = step.qp_ran && i > 0 ? cycle.last_preparation_time_s() : 0.0;
    out.timing_feedback[i] = controller.last_step().feedback_time_s + cycle.last_exchange_time_s();
    if (trace != nullptr) {
      trace->state[i] = static_cast<double>(step.state);
      trace->measurement_replaced[i] = step.verdict != MeasurementVerdict::kAccepted ? 1.0 : 0.0;
      trace->fault_injected[i] = injected;
      trace->reference_age[i] = input.reference_age_s;
      trace->rti_status[i] = static_cast<double>(step.rti_status);
    }
    max_violation = std::max(max_violation, LimitViolation(params.limits, x_plant, u_applied));
    if (options.progress) options.progress(i + 1, n);
    if (i + 1 < n) prepare(i + 1);
  }
  max_violation = std::max(max_violation, LimitViolation(params.limits, plant.state(), VecU::Zero()));

  const Supervisor& sup = cycle.supervisor();
  std::vector<SupervisorTransition> transitions(sup.transitions().begin(),
                                                sup.transitions().begin() + sup.num_transitions());
  const RtiSummary& rs = controller.summary();
  if (IsFault(sup.state())) {
    out.status = std::string("fault_stop: ") + ToString(sup.fault_reason());
  } else if (sup.state() != SupervisorState::kCueing) {
    out.status = std::string("stopped: ") + ToString(transitions.back().reason);
  } else {
    out.status = rs.fallbacks == 0 ? "completed" : "completed_with_fallbacks";
  }
  out.objective = MeanStageCost(params, out, params.x_neutral());
  out.numeric_attributes["steps"] = static_cast<double>(n);
  out.numeric_attributes["fallbacks"] = static_cast<double>(rs.fallbacks);
  out.numeric_attributes["limited_commands"] = static_cast<double>(rs.limited_commands);
  out.numeric_attributes["measurements_replaced"] = static_cast<double>(replaced);
  out.numeric_attributes["qp_failures"] = static_cast<double>(qp_failures);
  out.numeric_attributes["mean_qp_iterations"] =
      rs.steps > 0 ? static_cast<double>(rs.qp_iteration_total) / rs.steps : 0.0;
  out.numeric_attributes["max_limit_violation"] = max_violation;
  out.numeric_attributes["first_plan_sqp_iterations"] = static_cast<double>(cycle.first_plan_iterations());
  out.numeric_attributes["first_plan_time_s"] = first_plan_time;
  if (!std::isnan(cycle.first_plan_objective())) {
    out.numeric_attributes["first_plan_objective"] = cycle.first_plan_objective();
  }
  if (cycle_options.alternative.enabled) {
    out.numeric_attributes["first_mirror_sqp_iterations"] = static_cast<double>(cycle.first_mirror_iterations());
    out.numeric_attributes["first_plan_mirrored"] = cycle.first_plan_mirrored() ? 1.0 : 0.0;
    if (!std::isnan(cycle.first_mirror_objective())) {
      out.numeric_attributes["first_mirror_objective"] = cycle.first_mirror_objective();
    }
  }
  if (cycle_options.alternative.enabled) {
    out.numeric_attributes["alternative_swaps"] = static_cast<double>(cycle.alternative_swaps());
    out.numeric_attributes["alternative_restarts"] = static_cast<double>(cycle.alternative_restarts());
    out.numeric_attributes["alternative_late"] = static_cast<double>(cycle.alternative_late());
    out.numeric_attributes["alternative_waits"] = static_cast<double>(cycle.alternative_waits());
    // The interior-point iterations of the second controller's QPs, per step it took (the plans are
    // exchanged between the controllers, the counts stay with the controller).
    const RtiSummary& as = cycle.alternative().summary();
    out.numeric_attributes["alternative_mean_qp_iterations"] =
        as.steps > 0 ? static_cast<double>(as.qp_iteration_total) / as.steps : 0.0;
  }
  out.numeric_attributes["sample_time"] = params.sample_time;
  out.string_attributes["supervisor_state"] = ToString(sup.state());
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
  if (trace != nullptr) trace->transitions = transitions;
  if (summary != nullptr) {
    summary->rti = rs;
    summary->wall_time_s = wall;
    summary->max_limit_violation = max_violation;
    summary->preparation_time_s = std::move(prep);
    summary->feedback_time_s = std::move(feed);
    summary->final_state = sup.state();
    summary->fault_reason = sup.fault_reason();
    summary->transitions = std::move(transitions);
    summary->measurements_replaced = replaced;
    summary->qp_failures = qp_failures;
    summary->qp_dumps = std::move(dumps);
  }
  return out;
}

}  // namespace

const char* ToString(FaultKind kind) {
  switch (kind) {
    case FaultKind::kNanMeasurement: return "nan_measurement";
    case FaultKind::kMeasurementJump: return "measurement_jump";
    case FaultKind::kQpFailure: return "qp_failure";
    case FaultKind::kStaleReference: return "stale_reference";
    case FaultKind::kNonFiniteSolution: return "non_finite_solution";
  }
  return "unknown";
}

FaultInjection ParseFaultInjection(const std::string& text, double sample_time) {
  const auto bad = [&](const std::string& why) {
    return InputError("--fault='" + text + "': " + why +
                      " (expected KIND@TIME[:COUNT], KIND one of nan_measurement, measurement_jump, "
                      "qp_failure, stale_reference, non_finite_solution)");
  };
  const size_t at = text.find('@');
  if (at == std::string::npos) throw bad("no '@'");
  const std::string kind = text.substr(0, at);
  FaultInjection f;
  bool known = false;
  for (FaultKind k : {FaultKind::kNanMeasurement, FaultKind::kMeasurementJump, FaultKind::kQpFailure,
                      FaultKind::kStaleReference, FaultKind::kNonFiniteSolution}) {
    if (kind == ToString(k)) {
      f.kind = k;
      known = true;
    }
  }
  if (!known) throw bad("unknown kind '" + kind + "'");
  const std::string rest = text.substr(at + 1);
  const size_t colon = rest.find(':');
  const std::string time_text = rest.substr(0, colon);
  char* end = nullptr;
  const double time = std::strtod(time_text.c_str(), &end);
  if (time_text.empty() || *end != '\0' || !std::isfinite(time) || time < 0.0 || time > 1e7) {
    throw bad("TIME must be a number of seconds >= 0");
  }
  f.step = static_cast<int>(std::ceil(time / sample_time - 1e-9));
  if (colon != std::string::npos) {
    const std::string count_text = rest.substr(colon + 1);
    const long count = std::strtol(count_text.c_str(), &end, 10);
    if (count_text.empty() || *end != '\0' || count < 1 || count > 100000000) {
      throw bad("COUNT must be an integer >= 1");
    }
    f.count = static_cast<int>(count);
  }
  return f;
}

void WriteRunWithSupervisor(const Trajectory& run, const SupervisorTrace& trace, double sample_time,
                            const std::string& path) {
  const auto names = [](int count, auto to_string_of) {
    std::string all;
    for (int i = 0; i < count; ++i) all += std::string(i ? "," : "") + to_string_of(i);
    return all;
  };
  const std::string state_names =
      names(kNumSupervisorStates, [](int i) { return ToString(static_cast<SupervisorState>(i)); });
  const std::string reason_names =
      names(kNumTransitionReasons, [](int i) { return ToString(static_cast<TransitionReason>(i)); });
  const std::string fault_names = names(6, [](int i) {
    return i == 0 ? "none" : ToString(static_cast<FaultKind>(i));
  });
  const std::string rti_names = names(5, [](int i) { return ToString(static_cast<RtiStatus>(i)); });
  WriteTrajectory(run, path, [&](H5::H5File& file) {
    h5::WriteVector(file, "supervisor/state", trace.state);
    h5::WriteVector(file, "supervisor/measurement_replaced", trace.measurement_replaced);
    h5::WriteVector(file, "supervisor/fault_injected", trace.fault_injected);
    h5::WriteVector(file, "supervisor/reference_age", trace.reference_age);
    h5::WriteVector(file, "supervisor/rti_status", trace.rti_status);
    Eigen::MatrixXd transitions(trace.transitions.size(), 4);
    for (size_t k = 0; k < trace.transitions.size(); ++k) {
      const SupervisorTransition& t = trace.transitions[k];
      transitions.row(k) << t.time, static_cast<double>(t.from), static_cast<double>(t.to),
          static_cast<double>(t.reason);
    }
    h5::WriteMatrix(file, "supervisor/transitions", transitions);
    Eigen::MatrixXd faults(trace.faults.size(), 3);
    for (size_t k = 0; k < trace.faults.size(); ++k) {
      faults.row(k) << static_cast<double>(trace.faults[k].kind), trace.faults[k].step * sample_time,
          static_cast<double>(trace.faults[k].count);
    }
    h5::WriteMatrix(file, "supervisor/faults", faults);
    H5::Group group = file.openGroup("supervisor");
    h5::WriteAttribute(group, "state_names", state_names);
    h5::WriteAttribute(group, "reason_names", reason_names);
    h5::WriteAttribute(group, "fault_names", fault_names);
    h5::WriteAttribute(group, "rti_status_names", rti_names);
  });
}

void CheckWarmStart(const CmsParameters& params, const Recording& reference, const Trajectory& ws) {
  const int n = static_cast<int>(reference.time.size());
  if (ws.time.size() < 2 || ws.q.rows() != ws.time.size() || ws.v.rows() != ws.time.size() ||
      ws.u.rows() != ws.time.size() || ws.q.cols() != kNumAxes || ws.v.cols() != kNumAxes ||
      ws.u.cols() != kNumAxes) {
    throw InputError("warm start needs at least 2 rows of /q, /v, /u (8 columns each), has " +
                     std::to_string(ws.time.size()));
  }
  if (!ws.q.allFinite() || !ws.v.allFinite() || !ws.u.allFinite()) {
    throw InputError("warm start has a non-finite value in /q, /v or /u");
  }
  VecX x0;
  x0 << ws.q.row(0).transpose(), ws.v.row(0).transpose();
  if (!SafetyFilter(params).IsRecoverable(x0)) {
    throw InputError("warm start's first state is outside the axis limits (or cannot stop within them)");
  }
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

template <typename Model>
PlanStart<Model> PlanAsWorkingTrajectory(const Trajectory& plan, const CmsParameters& params) {
  using State = typename Model::State;
  const int N = params.horizon;
  const int m = params.stage_steps;
  PlanStart<Model> start;
  start.x.assign(N + 1, State::Zero());
  start.u.assign(N, VecU::Zero());
  const int rows = static_cast<int>(plan.time.size());
  for (int k = 0; k <= N; ++k) {
    // Stage k of the online grid starts stage_offset(k) / m stages of the plan in.
    const int offset = params.stage_offset(k);
    start.x[k].template head<kNx>() = OfflineStateAt(plan, static_cast<double>(offset) / m);
    if (k < N) start.u[k] = plan.u.row(std::min(offset / m, rows - 1)).transpose();
  }
  return start;
}
template PlanStart<PlainStageModel> PlanAsWorkingTrajectory<PlainStageModel>(const Trajectory&,
                                                                             const CmsParameters&);
template PlanStart<AugmentedStageModel> PlanAsWorkingTrajectory<AugmentedStageModel>(const Trajectory&,
                                                                                     const CmsParameters&);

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
                         const ClosedLoopOptions& options, ClosedLoopSummary* summary,
                         SupervisorTrace* trace) {
  const int n = static_cast<int>(reference.time.size());
  if (std::abs(reference.sample_time - params.sample_time) > 1e-9) {
    throw InputError("reference sample time " + std::to_string(reference.sample_time) +
                     " s is not the controller's t_s = " + std::to_string(params.sample_time) + " s");
  }
  if (n < params.stage_steps + 1) {
    throw InputError("reference has " + std::to_string(n) + " samples, fewer than one stage");
  }
  if (!reference.specific_force.allFinite() || !reference.angular_velocity.allFinite()) {
    throw InputError("reference has a non-finite value");
  }
  if (!(options.cycle_period_s >= 0.0 && std::isfinite(options.cycle_period_s))) {
    throw InputError("cycle period " + std::to_string(options.cycle_period_s) + " s: must be finite and >= 0");
  }
  if (options.warm_start != nullptr) CheckWarmStart(params, reference, *options.warm_start);
  if (options.model == ControllerModel::kSm) {
    return Run<PlainStageModel>(params, reference, options, summary, trace);
  }
  return Run<AugmentedStageModel>(params, reference, options, summary, trace);
}

void ApplyPreset(const std::string& name, CmsParameters* params, ClosedLoopOptions* options) {
  options->cycle.rti = options->rti;
  options->cycle.kalman = options->kalman;
  ApplyPreset(name, params, &options->cycle);
  options->rti = options->cycle.rti;
  options->kalman = options->cycle.kalman;
}

}  // namespace cms
