#include "online/rti_controller.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace cms {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

RtiOptions::RtiOptions() {
  // An RTI step needs a good Newton direction, not 1e-8 accuracy: SI-scaled residuals of 1e-7
  // are far below what the plant resolves, and cost few iterations.
  qp.tol_stationarity = 1e-7;
  qp.tol_equality = 1e-7;
  qp.tol_inequality = 1e-7;
  qp.tol_complementarity = 1e-7;
  qp.max_iterations = 40;
  // Warm start from the previous step's plan (docs/online.md, "QP warm start"): the increments start
  // at zero. Taking the multipliers too (kPrimalDual) saves more iterations on average (AM: 6.0 against
  // 6.8 and 7.6 cold) but lengthens the tail (feedback p99 2.6-2.7 ms against 1.9-2.4 ms), and the
  // tail is the answer latency.
  qp.warm_start = qp::WarmStart::kPrimal;
}

bool RtiOptions::IsValid(std::string* why) const {
  if (!qp.IsValid(why)) return false;
  if (!(accept_max_iterations_residual >= 0.0)) {
    if (why) *why = "accept_max_iterations_residual must be >= 0";
    return false;
  }
  if (!state_tracking_w_q.allFinite() || !state_tracking_w_v.allFinite() ||
      (state_tracking_w_q.array() < 0).any() || (state_tracking_w_v.array() < 0).any()) {
    if (why) *why = "state_tracking_w_q and state_tracking_w_v must be finite and >= 0";
    return false;
  }
  if (!command_resolution.allFinite() || (command_resolution.array() < 0).any()) {
    if (why) *why = "command_resolution must be finite and >= 0";
    return false;
  }
  if (max_sqp_iterations < 1 || !(preparation_budget_s >= 0.0) || !std::isfinite(preparation_budget_s)) {
    if (why) *why = "max_sqp_iterations must be >= 1 and preparation_budget_s finite and >= 0";
    return false;
  }
  if (first_plan_max_iterations < 1 || !(first_plan_input_step >= 0.0) || !std::isfinite(first_plan_input_step) ||
      !std::isfinite(first_plan_objective_stall)) {
    if (why) {
      *why = "first_plan_max_iterations must be >= 1, first_plan_input_step finite and >= 0 and "
             "first_plan_objective_stall finite";
    }
    return false;
  }
  if (!(injected_iteration_delay_s >= 0.0 && injected_iteration_delay_s <= 1.0)) {
    if (why) *why = "injected_iteration_delay_s must be in [0, 1] s";
    return false;
  }
  if (!(brake_deceleration_fraction > 0.0 && brake_deceleration_fraction <= 1.0)) {
    if (why) *why = "brake_deceleration_fraction must be in (0, 1]";
    return false;
  }
  return true;
}

const char* ToString(FeedbackPhase phase) {
  switch (phase) {
    case FeedbackPhase::kQp: return "qp";
    case FeedbackPhase::kPredictor: return "predictor";
  }
  return "unknown";
}

const char* ToString(RtiStatus status) {
  switch (status) {
    case RtiStatus::kNotStarted: return "not_started";
    case RtiStatus::kOk: return "ok";
    case RtiStatus::kFallback: return "fallback";
    case RtiStatus::kNonFiniteInput: return "non_finite_input";
    case RtiStatus::kBraking: return "braking";
  }
  return "unknown";
}

std::string RtiSummary::BriefReport() const {
  std::ostringstream out;
  out << "steps=" << steps << " fallbacks=" << fallbacks << " non_finite_inputs=" << non_finite_inputs
      << " braking_steps=" << braking_steps << " limited_commands=" << limited_commands
      << " mean_qp_iterations="
      << (steps > 0 ? static_cast<double>(qp_iteration_total) / steps : 0.0);
  return out.str();
}

template <typename Model>
RtiController<Model>::RtiController(const CmsParameters& params, const RtiOptions& options)
    : params_(params),
      options_(options),
      model_(params, params.stage_steps),
      safety_(params, options.command_resolution),
      N_(params.horizon),
      m_(params.stage_steps),
      qp_(params.horizon),
      solution_(params.horizon),
      solver_(params.horizon, options.qp),
      iteration_delay_s_(options.injected_iteration_delay_s) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("RtiController: " + why);
  ValidateParameters(params_);
  SetTrackingMode(TrackingMode::kOutput);
  x_bar_.assign(N_ + 1, State::Zero());
  u_bar_.assign(N_, VecU::Zero());
  x_reference_.assign(N_ + 1, params_.x_neutral());
  gain_x_.assign(N_, Eigen::Matrix<double, NX, kNy>::Zero());
  gain_u_.assign(N_, Eigen::Matrix<double, kNu, kNy>::Zero());
  q_base_.assign(N_ + 1, Eigen::Matrix<double, NX, 1>::Zero());
  r_base_.assign(N_, VecU::Zero());
  predicted_reference_.assign(N_ + 1, VecY::Zero());
  // The nodes closer than one stage T: 1 .. (those with stage_offset(k) < m), index 0 unused.
  near_nodes_ = 1;
  while (near_nodes_ <= N_ && params_.stage_offset(near_nodes_) < m_) ++near_nodes_;
  bound_lower_.assign(N_ + 1, VecX::Zero());
  bound_upper_.assign(N_ + 1, VecX::Zero());
  dq_.assign(N_ + 1, Eigen::Matrix<double, NX, 1>::Zero());
  dr_.assign(N_, VecU::Zero());
  State x0 = State::Zero();
  x0.template head<kNx>() = params_.x_neutral();
  Reset(x0);
}

template <typename Model>
void RtiController<Model>::Reset(const State& x0) {
  for (auto& x : x_bar_) x = x0;
  for (auto& u : u_bar_) u.setZero();
  for (auto& x : x_reference_) x = params_.x_neutral();
  x_command_ = x0.template head<kNx>();
  prepared_ = false;
  needs_shift_ = false;
  duals_valid_ = false;
  last_ = RtiStepStats();
  summary_ = RtiSummary();
}

template <typename Model>
void RtiController<Model>::SetWorkingTrajectory(const std::vector<State>& x,
                                                const std::vector<VecU>& u) {
  if (static_cast<int>(x.size()) != N_ + 1 || static_cast<int>(u.size()) != N_) {
    throw std::invalid_argument("RtiController::SetWorkingTrajectory: needs N + 1 states and N inputs");
  }
  x_bar_ = x;
  u_bar_ = u;
  x_command_ = x[0].template head<kNx>();
  prepared_ = false;
  needs_shift_ = false;
  duals_valid_ = false;
}

template <typename Model>
void RtiController<Model>::SetCommandState(const VecX& x_command) {
  if (!x_command.allFinite()) throw std::invalid_argument("RtiController: command state not finite");
  x_command_ = x_command;
}

template <typename Model>
void RtiController<Model>::SetTrackingMode(TrackingMode mode) {
  mode_ = mode;
  if (mode == TrackingMode::kOutput) {
    w_y_ = params_.w_y;
    w_q_ = params_.w_q;
    w_v_ = params_.w_v;
    tightening_steps_ = params_.tightening_steps;
  } else {
    w_y_.setZero();
    w_q_ = options_.state_tracking_w_q;
    w_v_ = options_.state_tracking_w_v;
    tightening_steps_ = 0;
  }
  prepared_ = false;
  duals_valid_ = false;
}

template <typename Model>
bool RtiController<Model>::InputsAreFinite(const State& x0_estimate,
                                           const std::vector<VecY>& reference) const {
  if (!x0_estimate.allFinite() || !x_command_.allFinite()) return false;
  for (int k = 0; k <= N_ && k < static_cast<int>(reference.size()); ++k) {
    if (!reference[k].allFinite()) return false;
  }
  for (int k = 0; k < N_; ++k) {
    if (!x_bar_[k].allFinite() || !u_bar_[k].allFinite()) return false;
  }
  return x_bar_[N_].allFinite();
}

template <typename Model>
bool RtiController<Model>::CommandAtRest(double tolerance) const {
  return x_command_.tail<kNumAxes>().cwiseAbs().maxCoeff() <= tolerance;
}

template <typename Model>
RtiCommand RtiController<Model>::Command(const VecU& u_desired, const State& x0_estimate) {
  // eq. (4) re-expressed from the commanded state and made safe there.
  const double ts = params_.sample_time;
  VecU u_safe;
  last_.command_limited = safety_.Filter(x_command_, u_desired, &u_safe);
  if (last_.command_limited) ++summary_.limited_commands;
  const VecAxes v_cmd = x_command_.tail<kNumAxes>();
  RtiCommand command;
  command.increment = PositionIncrement(ts, v_cmd, u_safe);
  command.command_acceleration = u_safe;
  const bool estimate_finite = x0_estimate.template head<kNx>().allFinite();
  const VecAxes v0 = estimate_finite ? VecAxes(x0_estimate.template segment<kNumAxes>(kNumAxes)) : v_cmd;
  command.acceleration = (command.increment - ts * v0) / (ts * ts);
  x_command_.head<kNumAxes>() += command.increment;
  x_command_.tail<kNumAxes>() = command.increment / ts;
  return command;
}

template <typename Model>
RtiCommand RtiController<Model>::Brake(const State& x0_estimate) {
  const auto start = Clock::now();
  const double ts = params_.sample_time;
  const VecAxes v_cmd = x_command_.tail<kNumAxes>();
  const VecAxes a_brake = options_.brake_deceleration_fraction * params_.limits.u_max;
  const VecU u_desired = (-v_cmd / ts).cwiseMax(-a_brake).cwiseMin(a_brake);
  const RtiCommand command = Command(u_desired, x0_estimate);
  // The plan is the braking state: at the commanded state, at rest from the next sample on.
  State x_rest = x_bar_[0].allFinite() ? x_bar_[0] : State::Zero();
  x_rest.template head<kNx>() = x_command_;
  x_rest.template segment<kNumAxes>(kNumAxes).setZero();
  for (auto& x : x_bar_) x = x_rest;
  for (auto& u : u_bar_) u.setZero();
  prepared_ = false;
  needs_shift_ = false;
  duals_valid_ = false;
  last_.status = RtiStatus::kBraking;
  last_.qp_status = qp::SolverStatus::kNotSolved;
  last_.qp_iterations = 0;
  ++summary_.braking_steps;
  ++summary_.steps;
  last_.feedback_time_s = Seconds(start);
  return command;
}

template <typename Model>
void RtiController<Model>::ShiftWorkingTrajectory() {
  ShiftPlan(&x_bar_, &u_bar_);
}

template <typename Model>
void RtiController<Model>::ShiftPlan(std::vector<State>* x, std::vector<VecU>* u) const {
  std::vector<State>& xs = *x;
  std::vector<VecU>& us = *u;
  for (int k = 0; k < N_; ++k) xs[k] = model_.StepOneSample(xs[k], us[k]);
  xs[N_] = model_.StepOneSample(xs[N_], VecU::Zero());
  for (int k = 0; k + 1 < N_; ++k) {
    const double w_next = 1.0 / params_.steps_of_stage(k);
    us[k] = (1.0 - w_next) * us[k] + w_next * us[k + 1];
  }
}

template <typename Model>
void RtiController<Model>::PlanToPrepare(std::vector<State>* x, std::vector<VecU>* u) const {
  if (static_cast<int>(x->size()) != N_ + 1 || static_cast<int>(u->size()) != N_) {
    throw std::invalid_argument("RtiController::PlanToPrepare: needs N + 1 states and N inputs");
  }
  std::copy(x_bar_.begin(), x_bar_.end(), x->begin());
  std::copy(u_bar_.begin(), u_bar_.end(), u->begin());
  if (needs_shift_) ShiftPlan(x, u);
}

template <typename Model>
void RtiController<Model>::Prepare() {
  const auto start = Clock::now();
  predicted_ = false;
  if (needs_shift_) {
    ShiftWorkingTrajectory();
    needs_shift_ = false;
  }
  const AxisLimits& lim = params_.limits;
  // eq. (11): (1/N) sum_k l_k + l_N; on a grid with fine stages each stage counts by its length, so
  // that the sum stays the time average (1/N on the uniform grid).
  const double horizon_samples = params_.stage_offset(N_);
  const VecY wy2 = w_y_.cwiseAbs2();
  VecX wx2;
  wx2 << w_q_.cwiseAbs2(), w_v_.cwiseAbs2();
  VecX wxN2;
  wxN2 << params_.w_q_terminal.cwiseAbs2(), params_.w_v_terminal.cwiseAbs2();
  const VecU wu2 = params_.w_u.cwiseAbs2();
  const double beta = params_.levenberg_marquardt;
  // eq. (14): x_min,k = x_min + alpha min(k, N_tight) / (2 N_tight) (x_max - x_min), likewise x_max.
  VecX x_min, x_max;
  x_min << lim.q_min, -lim.v_max;
  x_max << lim.q_max, lim.v_max;
  // N_tight counts stages of m t_s: on a grid with fine stages the tightening follows the time.
  const int n_tight = tightening_steps_;
  const auto tightening = [&](int k) {
    const double stages = static_cast<double>(params_.stage_offset(k)) / m_;
    return n_tight > 0 ? params_.tightening_alpha * std::min(stages, static_cast<double>(n_tight)) /
                             (2.0 * n_tight)
                       : 0.0;
  };

  for (int k = 0; k < N_; ++k) {
    const State& x = x_bar_[k];
    const VecU& u = u_bar_[k];
    const int steps = params_.steps_of_stage(k);
    const double s = steps / horizon_samples;
    model_.Linearize(x, u, steps, &lin_);
    const Eigen::Matrix<double, kNy, NX> WC_x = wy2.asDiagonal() * lin_.C_x;
    const Eigen::Matrix<double, kNy, kNu> WC_u = wy2.asDiagonal() * lin_.C_u;
    auto& Q = qp_.Q[k];
    Q.noalias() = (2.0 * s) * lin_.C_x.transpose() * WC_x;
    Q.template topLeftCorner<kNx, kNx>().diagonal() += (2.0 * s) * wx2;
    qp_.S[k].noalias() = (2.0 * s) * lin_.C_u.transpose() * WC_x;
    auto& R = qp_.R[k];
    R.noalias() = (2.0 * s) * lin_.C_u.transpose() * WC_u;
    // The Levenberg-Marquardt term sits inside the 1/N of eq. (11), (1/N) sum_k (l_k + beta ||du_k||^2):
    // outside it, beta = 1 outweighs the tracking term ~20 times and the controller lags
    // (docs/online.md has the measurements).
    R.diagonal() += (2.0 * s) * (wu2 + VecU::Constant(beta));
    // Gradients at the working point, without the reference (added in Feedback).
    q_base_[k].noalias() = (2.0 * s) * WC_x.transpose() * lin_.y;
    q_base_[k].template head<kNx>() +=
        (2.0 * s) * wx2.cwiseProduct(x.template head<kNx>() - x_reference_[k]);
    r_base_[k].noalias() = (2.0 * s) * (WC_u.transpose() * lin_.y + wu2.cwiseProduct(u));
    gain_x_[k].noalias() = (-2.0 * s) * WC_x.transpose();
    gain_u_[k].noalias() = (-2.0 * s) * WC_u.transpose();
    // Dynamics in increments: dx_{k+1} = A dx_k + B du_k + (F(x_bar_k, u_bar_k) - x_bar_{k+1}).
    qp_.A[k] = lin_.A;
    qp_.B[k] = lin_.B;
    qp_.b[k] = lin_.x_next - x_bar_[k + 1];
    qp_.u_lower[k] = -lim.u_max - u;
    qp_.u_upper[k] = lim.u_max - u;
    if (k > 0) {
      const double t = tightening(k);
      qp_.x_lower[k].template head<kNx>() = x_min + t * (x_max - x_min) - x.template head<kNx>();
      qp_.x_upper[k].template head<kNx>() = x_max - t * (x_max - x_min) - x.template head<kNx>();
      bound_lower_[k] = qp_.x_lower[k].template head<kNx>();
      bound_upper_[k] = qp_.x_upper[k].template head<kNx>();
    }
  }
  // Terminal stage: l_N = ||x_N - x_hat_N||^2_{W_xN} (eq. 13), |v_N| <= v_max,N.
  {
    const State& x = x_bar_[N_];
    qp_.Q[N_].setZero();
    qp_.Q[N_].template topLeftCorner<kNx, kNx>().diagonal() = 2.0 * wxN2;
    q_base_[N_].setZero();
    q_base_[N_].template head<kNx>() = 2.0 * wxN2.cwiseProduct(x.template head<kNx>() - x_reference_[N_]);
    const double t = tightening(N_);
    VecX lo = x_min + t * (x_max - x_min);
    VecX hi = x_max - t * (x_max - x_min);
    lo.tail<kNumAxes>() = lo.tail<kNumAxes>().cwiseMax(-lim.v_max_terminal);
    hi.tail<kNumAxes>() = hi.tail<kNumAxes>().cwiseMin(lim.v_max_terminal);
    qp_.x_lower[N_].template head<kNx>() = lo - x.template head<kNx>();
    qp_.x_upper[N_].template head<kNx>() = hi - x.template head<kNx>();
    bound_lower_[N_] = qp_.x_lower[N_].template head<kNx>();
    bound_upper_[N_] = qp_.x_upper[N_].template head<kNx>();
  }
  qp_.q[N_] = q_base_[N_];
  prepared_ = true;
  last_.preparation_time_s = Seconds(start);
}

template <typename Model>
bool RtiController<Model>::SolveQp(const State& x0, const std::vector<VecY>& reference) {
  for (int k = 0; k < N_; ++k) {
    qp_.q[k].noalias() = q_base_[k] + gain_x_[k] * reference[k];
    qp_.r[k].noalias() = r_base_[k] + gain_u_[k] * reference[k];
  }
  qp_.FixInitialState(x0 - x_bar_[0]);  // initial value embedding
  RelaxBoundsForReach(x0);
  if (options_.qp.warm_start != qp::WarmStart::kCold) {
    // The previous solution is already in the working trajectory: the increments start at zero, and
    // (kPrimalDual) the multipliers are the previous step's, unless the plan was replaced since (a
    // reset, a new working trajectory, braking, another tracking mode, a refused solve): then they
    // start at zero, which the solver raises to warm_start_min_multiplier.
    for (auto& x : solution_.x) x.setZero();
    for (auto& u : solution_.u) u.setZero();
    if (!duals_valid_) {
      for (auto& v : solution_.pi) v.setZero();
      for (auto& v : solution_.lam_x_lower) v.setZero();
      for (auto& v : solution_.lam_x_upper) v.setZero();
      for (auto& v : solution_.lam_u_lower) v.setZero();
      for (auto& v : solution_.lam_u_upper) v.setZero();
    }
  }
  const qp::SolverStatus qp_status = solver_.Solve(qp_, &solution_);
  const qp::SolverSummary& qs = solver_.summary();
  bool accept = qp_status == qp::SolverStatus::kSolved ||
                (qp_status == qp::SolverStatus::kMaxIterations &&
                 std::max({qs.res_stationarity, qs.res_equality, qs.res_inequality, qs.mu}) <=
                     options_.accept_max_iterations_residual);
  if (fault_ == InjectedFault::kQpFailure) accept = false;
  if (fault_ == InjectedFault::kNonFiniteSolution) {
    solution_.u[0][0] = std::numeric_limits<double>::quiet_NaN();
  }
  fault_ = InjectedFault::kNone;
  bool finite = true;
  for (int k = 0; k < N_ && finite; ++k) finite = solution_.x[k].allFinite() && solution_.u[k].allFinite();
  finite = finite && solution_.x[N_].allFinite();
  last_.qp_status = qp_status;
  last_.qp_iterations = qs.iterations;
  last_.qp_objective = qs.objective;
  duals_valid_ = accept && finite;
  return accept && finite;
}

template <typename Model>
void RtiController<Model>::RelaxBoundsForReach(const State& x0) {
  // Prepare()'s bounds, then two relaxations where x0 leaves them out of reach, so that the QP stays
  // feasible whatever the estimate (docs/online.md, "The stage grid"). The safety filter, not these
  // bounds, keeps the command within the limits.
  // 1. The nodes closer than one stage T = m t_s (the fine stages' nodes): from x0 at a limit and
  //    moving out of it, a bound 12 ms ahead can be out of reach with |u| <= u_max (at the cabin rail's
  //    end 0.6 mm/s outward suffice). Such a bound is moved to what half the acceleration limit surely
  //    reaches from x0 (the QP keeps an interior); a bound within reach is kept.
  // 2. Every node: full braking from x0 on the stage grid (u = -v / (m_k t_s) clamped to u_max, rest
  //    reached at a node) must be within the limits. It is not when x0 lies beyond the axis' stopping
  //    curve: the safety filter lets the commanded state brake onto a limit exactly, and the estimate
  //    can be micrometres past it, or a stage of m_k samples with one u stops later than the samples'
  //    own braking. Where the path leaves a limit, the node's bound is moved to the path, so that
  //    without tightening (alpha = 0) the QP has at least that solution.
  const AxisLimits& lim = params_.limits;
  const double ts = params_.sample_time;
  for (int k = 1; k <= N_; ++k) {
    qp_.x_lower[k].template head<kNx>() = bound_lower_[k];
    qp_.x_upper[k].template head<kNx>() = bound_upper_[k];
  }
  for (int k = 1; k < near_nodes_; ++k) {
    auto lower = qp_.x_lower[k].template head<kNx>();
    auto upper = qp_.x_upper[k].template head<kNx>();
    const double tau = params_.stage_offset(k) * ts;
    const VecX& xb = x_bar_[k].template head<kNx>();
    for (int a = 0; a < kNumAxes; ++a) {
      const double q0 = x0[a], v0 = x0[kNumAxes + a], half = 0.5 * lim.u_max[a];
      const double q_high = q0 + v0 * tau + 0.5 * half * tau * tau;  // the most it surely reaches
      const double q_low = q0 + v0 * tau - 0.5 * half * tau * tau;
      lower[a] = std::min(lower[a], q_high - xb[a]);
      upper[a] = std::max(upper[a], q_low - xb[a]);
      const int v = kNumAxes + a;
      lower[v] = std::min(lower[v], v0 + half * tau - xb[v]);
      upper[v] = std::max(upper[v], v0 - half * tau - xb[v]);
    }
  }
  for (int a = 0; a < kNumAxes; ++a) {
    const int iv = kNumAxes + a;
    const double u_max = lim.u_max[a];
    double q = x0[a], v = x0[iv];
    for (int k = 0; k < N_; ++k) {
      // One stage of eq. (5) with a constant u: q += m t_s v + t_s^2 u m (m + 1) / 2, v += m t_s u.
      const double m = params_.steps_of_stage(k);
      const double u = std::clamp(-v / (m * ts), -u_max, u_max);
      q += m * ts * v + ts * ts * u * m * (m + 1.0) / 2.0;
      v += m * ts * u;
      // Only where the path leaves the limits themselves: inside them, a bound tightened by eq. (14)
      // can still be met by a plan that moves back inwards after the stop, and stays as it is.
      const double v_max = k + 1 == N_ ? std::min(lim.v_max[a], lim.v_max_terminal[a]) : lim.v_max[a];
      auto lower = qp_.x_lower[k + 1].template head<kNx>();
      auto upper = qp_.x_upper[k + 1].template head<kNx>();
      const VecX& xb = x_bar_[k + 1].template head<kNx>();
      if (q < lim.q_min[a]) lower[a] = std::min(lower[a], q - xb[a]);
      if (q > lim.q_max[a]) upper[a] = std::max(upper[a], q - xb[a]);
      if (v < -v_max) lower[iv] = std::min(lower[iv], v - xb[iv]);
      if (v > v_max) upper[iv] = std::max(upper[iv], v - xb[iv]);
    }
  }
}

template <typename Model>
void RtiController<Model>::WaitInjectedDelay(Clock::time_point since) const {
  while (Seconds(since) < iteration_delay_s_) {
  }
}

template <typename Model>
void RtiController<Model>::Prepare(const VecX& x0_axes_predicted, const std::vector<VecY>& reference) {
  PrepareIterations(x0_axes_predicted, reference, options_.max_sqp_iterations, options_.preparation_budget_s,
                    /*input_step=*/-1.0, /*objective_stall=*/-1.0);
}

template <typename Model>
int RtiController<Model>::PrepareConverged(const VecX& x0_axes_predicted, const std::vector<VecY>& reference) {
  int last_qp_iterations = 0;
  const int iterations =
      PrepareIterations(x0_axes_predicted, reference, options_.first_plan_max_iterations,
                        std::numeric_limits<double>::infinity(), options_.first_plan_input_step,
                        options_.first_plan_objective_stall, &last_qp_iterations);
  if (iterations > 0) {
    // Counted apart: the steps' mean QP iterations stay those of the cycles.
    summary_.first_plan_sqp_iterations += iterations;
    summary_.first_plan_qp_iterations += last_.qp_iterations;
    last_.qp_iterations = last_qp_iterations;
  }
  return iterations;
}

template <typename Model>
double RtiController<Model>::LargestInputStep() const {
  double largest = 0.0;
  for (int k = 0; k < N_; ++k) largest = std::max(largest, solution_.u[k].cwiseAbs().maxCoeff());
  return largest;
}

template <typename Model>
int RtiController<Model>::PrepareIterations(const VecX& x0_axes_predicted, const std::vector<VecY>& reference,
                                            int max_iterations, double budget_s, double input_step,
                                            double objective_stall, int* last_qp_iterations) {
  const auto start = Clock::now();
  Prepare();
  predictor_usable_ = true;
  if (options_.feedback_phase != FeedbackPhase::kPredictor) return 0;
  const State x0 = Model::FromAxisState(x0_axes_predicted, x_bar_[0]);
  if (static_cast<int>(reference.size()) < N_ + 1 || !InputsAreFinite(x0, reference)) return 0;
  const auto iteration_start = Clock::now();
  predicted_accepted_ = SolveQp(x0, reference);
  WaitInjectedDelay(iteration_start);
  int iterations = 1;
  int qp_iterations = last_.qp_iterations;
  if (last_qp_iterations != nullptr) *last_qp_iterations = last_.qp_iterations;
  double last_iteration_s = Seconds(iteration_start);
  // J_{i-2}, J_{i-1}, J_i: the objective after the last three steps (objective_stall >= 0 only).
  const double kNone = std::numeric_limits<double>::quiet_NaN();
  double j_before_last = kNone, j_last = kNone;
  double j = objective_stall >= 0.0 ? Objective(reference, predicted_accepted_) : kNone;
  const auto stalled = [&] {
    return objective_stall >= 0.0 && std::abs(j - j_before_last) <= objective_stall * std::abs(j_before_last) &&
           j <= j_last;
  };
  while (predicted_accepted_ && iterations < max_iterations && Seconds(start) + last_iteration_s <= budget_s &&
         !(input_step >= 0.0 && LargestInputStep() <= input_step) && !stalled()) {
    // A further Gauss-Newton iteration for the same predicted state: take the step, linearise there,
    // solve again. Its increments are relative to the new working trajectory.
    const auto next_start = Clock::now();
    for (int k = 0; k <= N_; ++k) x_bar_[k] += solution_.x[k];
    for (int k = 0; k < N_; ++k) u_bar_[k] += solution_.u[k];
    Prepare();
    predicted_accepted_ = SolveQp(x0, reference);
    qp_iterations += last_.qp_iterations;
    if (last_qp_iterations != nullptr) *last_qp_iterations = last_.qp_iterations;
    if (!predicted_accepted_) {
      // The plan keeps the accepted steps; this one is dropped.
      for (auto& x : solution_.x) x.setZero();
      for (auto& u : solution_.u) u.setZero();
      predicted_accepted_ = true;
      predictor_usable_ = false;
    }
    WaitInjectedDelay(next_start);
    last_iteration_s = Seconds(next_start);
    ++iterations;
    if (objective_stall >= 0.0) {
      j_before_last = j_last;
      j_last = j;
      j = Objective(reference, predicted_accepted_);
    }
  }
  last_.qp_iterations = qp_iterations;
  last_.sqp_iterations = iterations;
  x0_predicted_ = x0;
  for (int k = 0; k <= N_; ++k) predicted_reference_[k] = reference[k];
  predicted_ = true;
  last_.preparation_time_s = Seconds(start);
  return iterations;
}

template <typename Model>
RtiCommand RtiController<Model>::Feedback(const State& x0_estimate,
                                          const std::vector<VecY>& reference) {
  if (static_cast<int>(reference.size()) < N_ + 1) {
    throw std::invalid_argument("RtiController::Feedback: the reference has " +
                                std::to_string(reference.size()) + " values; it needs N + 1 = " +
                                std::to_string(N_ + 1) + " (one per stage time)");
  }
  if (!InputsAreFinite(x0_estimate, reference)) {
    // The controller guard: never a NaN inside the solver.
    RtiCommand command = Brake(x0_estimate);
    last_.status = RtiStatus::kNonFiniteInput;
    ++summary_.non_finite_inputs;
    return command;
  }
  const auto start = Clock::now();
  VecU du0 = VecU::Zero();
  bool accepted = false;
  last_.predicted = false;
  if (prepared_ && predicted_) {
    // Advanced step: the QP was solved for x0_predicted_ and predicted_reference_; correct its first
    // input to first order for what has changed since.
    accepted = predicted_accepted_;
    if (accepted) {
      bool reference_changed = false;
      for (int k = 0; k < N_; ++k) {
        const VecY d = reference[k] - predicted_reference_[k];
        reference_changed = reference_changed || !d.isZero(0.0);
        dq_[k].noalias() = gain_x_[k] * d;
        dr_[k].noalias() = gain_u_[k] * d;
      }
      dq_[N_].setZero();  // l_N has no reference term (eq. 13)
      const bool ok = predictor_usable_ && solver_.PredictInitialInput(
          qp_, x0_estimate - x0_predicted_, reference_changed ? &dq_ : nullptr,
          reference_changed ? &dr_ : nullptr, &du0);
      if (!ok || !du0.allFinite()) du0.setZero();
    }
    last_.predicted = true;
  } else {
    if (!prepared_) Prepare();
    accepted = SolveQp(x0_estimate, reference);
    last_.sqp_iterations = 1;
  }
  const RtiCommand command = Apply(accepted, x0_estimate, du0);
  last_.feedback_time_s = Seconds(start);
  return command;
}

template <typename Model>
RtiCommand RtiController<Model>::Apply(bool accepted, const State& x0_estimate, const VecU& du0) {
  if (accepted) {
    for (int k = 0; k <= N_; ++k) x_bar_[k] += solution_.x[k];
    for (int k = 0; k < N_; ++k) u_bar_[k] += solution_.u[k];
    u_bar_[0] += du0;
    last_.status = RtiStatus::kOk;
  } else {
    // Follow the previous plan (shifted in Prepare), from the state we are really in.
    ++summary_.fallbacks;
    last_.status = RtiStatus::kFallback;
  }
  x_bar_[0] = x0_estimate;
  // eq. (4) from the estimate, re-expressed from the commanded state and made safe there.
  const double ts = params_.sample_time;
  const VecAxes v0 = x0_estimate.template segment<kNumAxes>(kNumAxes);
  const VecAxes v_cmd = x_command_.tail<kNumAxes>();
  const RtiCommand command = Command(u_bar_[0] + (v0 - v_cmd) / ts, x0_estimate);
  u_bar_[0] = command.acceleration;
  ++summary_.steps;
  summary_.qp_iteration_total += last_.qp_iterations;
  prepared_ = false;
  predicted_ = false;
  needs_shift_ = true;
  return command;
}

template <typename Model>
void RtiController<Model>::SwapPlanWith(RtiController& other) {
  using std::swap;
  swap(x_bar_, other.x_bar_);
  swap(u_bar_, other.u_bar_);
  swap(gain_x_, other.gain_x_);
  swap(gain_u_, other.gain_u_);
  swap(q_base_, other.q_base_);
  swap(r_base_, other.r_base_);
  swap(qp_, other.qp_);
  swap(solution_, other.solution_);
  solver_.Swap(other.solver_);
  swap(prepared_, other.prepared_);
  swap(needs_shift_, other.needs_shift_);
  swap(duals_valid_, other.duals_valid_);
  swap(predicted_, other.predicted_);
  swap(predicted_accepted_, other.predicted_accepted_);
  swap(predictor_usable_, other.predictor_usable_);
  swap(x0_predicted_, other.x0_predicted_);
  swap(predicted_reference_, other.predicted_reference_);
  swap(bound_lower_, other.bound_lower_);
  swap(bound_upper_, other.bound_upper_);
  // What describes the prepared QP.
  swap(last_.qp_status, other.last_.qp_status);
  swap(last_.qp_iterations, other.last_.qp_iterations);
  swap(last_.qp_objective, other.last_.qp_objective);
  swap(last_.sqp_iterations, other.last_.sqp_iterations);
}

template <typename Model>
double RtiController<Model>::PlanObjective(const std::vector<VecY>& reference) const {
  return Objective(reference, prepared_step_accepted());
}

template <typename Model>
double RtiController<Model>::Objective(const std::vector<VecY>& reference, bool step) const {
  const double horizon_samples = params_.stage_offset(N_);
  const VecY wy2 = w_y_.cwiseAbs2();
  VecX wx2;
  wx2 << w_q_.cwiseAbs2(), w_v_.cwiseAbs2();
  const VecU wu2 = params_.w_u.cwiseAbs2();
  double objective = 0.0;
  for (int k = 0; k < N_; ++k) {
    State x = x_bar_[k];
    VecU u = u_bar_[k];
    if (step) {
      x += solution_.x[k];
      u += solution_.u[k];
    }
    const VecY e = model_.Output(x, u) - reference[k];
    const VecX dx = x.template head<kNx>() - x_reference_[k];
    objective += params_.steps_of_stage(k) / horizon_samples *
                 (e.cwiseAbs2().dot(wy2) + dx.cwiseAbs2().dot(wx2) + u.cwiseAbs2().dot(wu2));
  }
  VecX wxN2;
  wxN2 << params_.w_q_terminal.cwiseAbs2(), params_.w_v_terminal.cwiseAbs2();
  State x = x_bar_[N_];
  if (step) x += solution_.x[N_];
  const VecX dx = x.template head<kNx>() - x_reference_[N_];
  return objective + dx.cwiseAbs2().dot(wxN2);  // l_N (eq. 13)
}

template class RtiController<PlainStageModel>;
template class RtiController<AugmentedStageModel>;

}  // namespace cms
