#include "offline/offline_solver.h"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "io/errors.h"
#include "offline/offline_problem.h"

namespace cms {

std::string ToString(OfflineModel model) { return model == OfflineModel::kAm ? "AM" : "SM"; }

bool ParseOfflineModel(const std::string& text, OfflineModel* model) {
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
  if (lower == "sm") {
    *model = OfflineModel::kSm;
  } else if (lower == "am") {
    *model = OfflineModel::kAm;
  } else {
    return false;
  }
  return true;
}

std::string ToString(OfflineStatus status) {
  switch (status) {
    case OfflineStatus::kNotSolved:
      return "not_solved";
    case OfflineStatus::kSolved:
      return "solved";
    case OfflineStatus::kAcceptable:
      return "acceptable";
    case OfflineStatus::kMaxIterations:
      return "max_iterations";
    case OfflineStatus::kMaxWallTime:
      return "max_wall_time";
    case OfflineStatus::kInfeasible:
      return "infeasible";
    case OfflineStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

std::string ToString(OfflineHessian hessian) {
  switch (hessian) {
    case OfflineHessian::kGaussNewton:
      return "gauss-newton";
    case OfflineHessian::kExact:
      return "exact";
    case OfflineHessian::kLbfgs:
      return "lbfgs";
    case OfflineHessian::kHybrid:
      return "hybrid";
  }
  return "unknown";
}

bool ParseOfflineHessian(const std::string& text, OfflineHessian* hessian) {
  for (OfflineHessian h : {OfflineHessian::kGaussNewton, OfflineHessian::kExact,
                           OfflineHessian::kLbfgs, OfflineHessian::kHybrid}) {
    if (text == ToString(h)) {
      *hessian = h;
      return true;
    }
  }
  return false;
}

namespace {

constexpr const char* kChannelNames[6] = {"f_x", "f_y", "f_z", "omega_x", "omega_y", "omega_z"};

std::string Format(const char* fmt, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), fmt, value);
  return buffer;
}

}  // namespace

std::string OfflineSummary::BriefReport() const {
  std::ostringstream out;
  out << "status " << ToString(status) << " (Ipopt: " << ipopt_status << "), " << iterations
      << " iterations, objective " << Format("%.6g", objective) << ", wall time "
      << Format("%.3f", wall_time) << " s (model evaluations " << Format("%.3f", evaluation_time)
      << " s), " << num_stages << " stages, " << num_variables << " variables";
  return out.str();
}

std::string OfflineSummary::FullReport() const {
  std::ostringstream out;
  out << BriefReport() << "\n";
  out << "max dynamics violation " << Format("%.3g", max_dynamics_violation) << "\n";
  if (exact_hessian_from >= 0) {
    out << "exact Hessian from iteration " << exact_hessian_from << " (Gauss-Newton stalled)\n";
  }
  out << "channel    RMS error\n";
  for (int c = 0; c < 6; ++c) {
    char line[64];
    std::snprintf(line, sizeof(line), "%-9s  %.6f %s\n", kChannelNames[c], rms_error[c],
                  c < 3 ? "m/s^2" : "rad/s");
    out << line;
  }
  return out.str();
}

bool OfflineOptions::Validate(std::string* error) const {
  const auto fail = [&](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (stage_steps < 0) return fail("stage_steps must be >= 1 (or 0 for the parameters' value)");
  if (!(tol > 0.0) || !std::isfinite(tol)) return fail("tol must be positive and finite");
  if (max_iter < 0) return fail("max_iter must be >= 0");
  if (!(max_wall_time >= 0.0) || !std::isfinite(max_wall_time)) {
    return fail("max_wall_time must be >= 0 and finite (0: no limit)");
  }
  if (!(progress_interval >= 0.0)) return fail("progress_interval must be >= 0");
  if (!(hybrid_switch_mu > 0.0)) return fail("hybrid_switch_mu must be positive");
  if (hybrid_stall_iterations < 0) return fail("hybrid_stall_iterations must be >= 0");
  if (!(hybrid_stall_ratio > 0.0) || !std::isfinite(hybrid_stall_ratio)) {
    return fail("hybrid_stall_ratio must be positive and finite");
  }
  if (initial_state && !initial_state->allFinite()) return fail("initial_state is not finite");
  if (derivative_test != "none" && derivative_test != "first-order" &&
      derivative_test != "second-order") {
    return fail("derivative_test must be none, first-order or second-order");
  }
  if (derivative_test == "second-order" && hessian != OfflineHessian::kExact) {
    return fail("derivative_test second-order needs the exact Hessian");
  }
  return true;
}

std::vector<VecY> StageReference(const CmsParameters& params, const Recording& recording, int m,
                                 Eigen::VectorXd* stage_times) {
  const Eigen::Index n = recording.time.size();
  if (n < 1 || recording.specific_force.rows() != n || recording.angular_velocity.rows() != n ||
      recording.specific_force.cols() != 3 || recording.angular_velocity.cols() != 3) {
    throw InputError("the reference has inconsistent sizes (time " + std::to_string(n) + ")");
  }
  const double ts = params.sample_time;
  const double ratio = recording.sample_time / ts;
  const long p = std::lround(ratio);
  // Sample times are read from files with ~15 digits; 1e-9 relative is far above that noise.
  constexpr double kMultipleTolerance = 1e-9;
  if (!std::isfinite(ratio) || p < 1 || std::abs(ratio - p) > kMultipleTolerance * ratio) {
    throw InputError("the reference sample time " + Format("%.9g", recording.sample_time) +
                     " s is not an integer multiple of ts = " + Format("%.9g", ts) + " s");
  }
  // Everything in units of ts: the recording spans (n-1) p, a stage m.
  const long span = static_cast<long>(n - 1) * p;
  const long K = span / m;
  if (K < 1) {
    throw InputError("the reference is too short for one stage: it spans " +
                     Format("%.6g", span * ts) + " s (" + std::to_string(n) +
                     " samples), one stage is T = " + Format("%.6g", m * ts) + " s");
  }
  std::vector<VecY> ref(K + 1);
  if (stage_times != nullptr) stage_times->resize(K + 1);
  for (long k = 0; k <= K; ++k) {
    const long s = k * m;
    const long i = s / p;
    const double frac = static_cast<double>(s % p) / p;
    VecY y;
    y << recording.specific_force.row(i).transpose(), recording.angular_velocity.row(i).transpose();
    if (frac > 0.0) {
      VecY y1;
      y1 << recording.specific_force.row(i + 1).transpose(),
          recording.angular_velocity.row(i + 1).transpose();
      y = (1.0 - frac) * y + frac * y1;
    }
    ref[k] = y;
    if (stage_times != nullptr) (*stage_times)[k] = recording.time[0] + k * m * ts;
  }
  return ref;
}

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

std::string IpoptStatusName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "Unknown_Ipopt_Status_" + std::to_string(static_cast<int>(s));
}

OfflineStatus ToOfflineStatus(Ipopt::ApplicationReturnStatus s, bool wall_time_stop) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return OfflineStatus::kSolved;
    case Ipopt::Solved_To_Acceptable_Level:
      return OfflineStatus::kAcceptable;
    case Ipopt::Infeasible_Problem_Detected:
      return OfflineStatus::kInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
      return OfflineStatus::kMaxIterations;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return OfflineStatus::kMaxWallTime;
    case Ipopt::User_Requested_Stop:
      return wall_time_stop ? OfflineStatus::kMaxWallTime : OfflineStatus::kFailed;
    default:
      return OfflineStatus::kFailed;
  }
}

// Ipopt's view of an OfflineProblem. Every evaluation re-linearizes the problem only when Ipopt
// passes a new point (new_x), so the jet Jacobians are computed once per iterate.
class OfflineTnlp : public Ipopt::TNLP {
 public:
  OfflineTnlp(OfflineProblem* problem, HessianMode mode, Eigen::VectorXd start,
              const OfflineSolution* multipliers, const OfflineOptions& options,
              Clock::time_point t0)
      : problem_(problem),
        mode_(mode),
        start_(std::move(start)),
        multipliers_(multipliers),
        options_(options),
        t0_(t0),
        solution_(start_) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = problem_->num_variables();
    m = problem_->num_constraints();
    nnz_jac_g = problem_->jacobian_nonzeros();
    nnz_h_lag = problem_->hessian_nonzeros();
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override {
    problem_->Bounds(x_l, x_u);
    std::fill(g_l, g_l + m, 0.0);
    std::fill(g_u, g_u + m, 0.0);
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override {
    if (init_x) std::copy(start_.data(), start_.data() + n, x);
    if (init_z || init_lambda) {
      if (multipliers_ == nullptr) return false;
      if (init_z) {
        std::copy(multipliers_->z_lower.data(), multipliers_->z_lower.data() + n, z_L);
        std::copy(multipliers_->z_upper.data(), multipliers_->z_upper.data() + n, z_U);
      }
      if (init_lambda)
        std::copy(multipliers_->lambda.data(), multipliers_->lambda.data() + m, lambda);
    }
    return true;
  }

  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
              Ipopt::Number& obj_value) override {
    Update(x, new_x);
    obj_value = problem_->Objective();
    return std::isfinite(obj_value);
  }

  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
                   Ipopt::Number* grad_f) override {
    Update(x, new_x);
    problem_->Gradient(grad_f);
    return true;
  }

  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
              Ipopt::Number* g) override {
    Update(x, new_x);
    problem_->Constraints(x, g);
    return true;
  }

  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
                  Ipopt::Index nele_jac, Ipopt::Index* iRow, Ipopt::Index* jCol,
                  Ipopt::Number* values) override {
    if (values == nullptr) {
      problem_->JacobianStructure(iRow, jCol);
    } else {
      Update(x, new_x);
      problem_->JacobianValues(values);
    }
    return true;
  }

  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess,
              Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      problem_->HessianStructure(iRow, jCol);
    } else {
      Update(x, new_x);
      const Clock::time_point t = Clock::now();
      problem_->HessianValues(mode_, obj_factor, lambda, values);
      evaluation_time_ += Seconds(t);
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    solution_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    z_lower_ = Eigen::Map<const Eigen::VectorXd>(z_L, n);
    z_upper_ = Eigen::Map<const Eigen::VectorXd>(z_U, n);
    lambda_ = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    finalized_ = true;
    if (options_.progress && have_progress_) options_.progress(last_progress_);  // the last line
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu,
                             Ipopt::Number d_norm, Ipopt::Number regularization_size,
                             Ipopt::Number alpha_du, Ipopt::Number alpha_pr, Ipopt::Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    iterations_ = iter;
    if (options_.hessian == OfflineHessian::kHybrid && mode_ == HessianMode::kGaussNewton &&
        mode == Ipopt::RegularMode && GaussNewtonStalled(mu, inf_du)) {
      mode_ = HessianMode::kExact;
      exact_hessian_from_ = iter;
    }
    const double elapsed = Seconds(t0_);
    last_progress_ = {static_cast<int>(iter), obj_value, inf_pr, inf_du, mu, elapsed};
    have_progress_ = true;
    if (options_.progress && (iter == 0 || elapsed - last_report_ >= options_.progress_interval)) {
      options_.progress(last_progress_);
      last_report_ = elapsed;
      have_progress_ = false;  // already shown
    }
    if (options_.max_wall_time > 0.0 && elapsed > options_.max_wall_time) {
      wall_time_stop_ = true;
      return false;
    }
    return true;
  }

  const Eigen::VectorXd& solution() const { return solution_; }
  int exact_hessian_from() const { return exact_hessian_from_; }
  bool finalized() const { return finalized_; }
  int iterations() const { return iterations_; }
  int evaluations() const { return evaluations_; }
  double evaluation_time() const { return evaluation_time_; }
  bool wall_time_stop() const { return wall_time_stop_; }
  const Eigen::VectorXd& z_lower() const { return z_lower_; }
  const Eigen::VectorXd& z_upper() const { return z_upper_; }
  const Eigen::VectorXd& lambda() const { return lambda_; }

 private:
  // The hybrid switch (OfflineOptions::hybrid_stall_iterations): true once mu is at most
  // hybrid_switch_mu and the smallest inf_du of the last W iterations there is above
  // hybrid_stall_ratio times the smallest before them. The best values, not the last ones, so that
  // Gauss-Newton's zig-zag (a halved step, a second-order correction) neither triggers nor hides
  // a stall.
  bool GaussNewtonStalled(double mu, double inf_du) {
    if (mu > options_.hybrid_switch_mu) {
      floor_inf_du_.clear();  // the adaptive strategy raised mu again: start over
      return false;
    }
    const int window = options_.hybrid_stall_iterations;
    if (window == 0) return true;
    floor_inf_du_.push_back(inf_du);
    const int n = static_cast<int>(floor_inf_du_.size());
    if (n <= window) return false;
    const auto split = floor_inf_du_.end() - window;
    const double best_before = *std::min_element(floor_inf_du_.begin(), split);
    const double best_recent = *std::min_element(split, floor_inf_du_.end());
    return best_recent > options_.hybrid_stall_ratio * best_before;
  }

  void Update(const Ipopt::Number* x, bool new_x) {
    if (new_x || !linearized_) {
      const Clock::time_point t = Clock::now();
      problem_->Linearize(x);
      evaluation_time_ += Seconds(t);
      linearized_ = true;
      ++evaluations_;
    }
  }

  OfflineProblem* problem_;
  HessianMode mode_;
  Eigen::VectorXd start_;
  const OfflineSolution* multipliers_;
  const OfflineOptions& options_;
  Clock::time_point t0_;
  bool linearized_ = false;
  int evaluations_ = 0;
  double evaluation_time_ = 0.0;
  int iterations_ = 0;
  bool finalized_ = false;
  bool wall_time_stop_ = false;
  bool have_progress_ = false;
  OfflineProgress last_progress_;
  double last_report_ = 0.0;
  int exact_hessian_from_ = -1;
  std::vector<double> floor_inf_du_;  // inf_du of the iterations with mu <= hybrid_switch_mu
  Eigen::VectorXd solution_, z_lower_, z_upper_, lambda_;
};

}  // namespace

OfflineSolution SolveOffline(const CmsParameters& params, const Recording& recording,
                             const OfflineOptions& options, const OfflineSolution* warm_start) {
  const Clock::time_point t0 = Clock::now();
  std::string why;
  if (!options.Validate(&why)) throw InputError("invalid offline options: " + why);
  const int m = options.stage_steps > 0 ? options.stage_steps : params.stage_steps;
  Eigen::VectorXd stage_times;
  const std::vector<VecY> reference = StageReference(params, recording, m, &stage_times);
  const VecX x_initial = options.initial_state ? *options.initial_state : params.x_neutral();
  std::unique_ptr<OfflineProblem> problem =
      MakeOfflineProblem(params, options.model, m, reference, x_initial);
  const int K = problem->num_stages();
  const double stage_time = m * params.sample_time;

  Eigen::VectorXd start = problem->RestingGuess();
  const OfflineSolution* multipliers = nullptr;
  if (warm_start != nullptr) {
    if (warm_start->model != options.model) {
      throw InputError("the warm start is a " + ToString(warm_start->model) +
                       " solution, the problem uses " + ToString(options.model));
    }
    if (warm_start->q.rows() != K + 1) {
      throw InputError("the warm start has " + std::to_string(warm_start->q.rows()) +
                       " stages, the problem has " + std::to_string(K + 1) +
                       " (reference length or stage_steps differ)");
    }
    constexpr double kStageTimeTolerance = 1e-9;  // [s], far below any meaningful difference
    if (std::abs(warm_start->stage_time - stage_time) > kStageTimeTolerance) {
      throw InputError("the warm start has stage time " + Format("%.9g", warm_start->stage_time) +
                       " s, the problem " + Format("%.9g", stage_time) + " s");
    }
    start = problem->PackTrajectory(warm_start->q, warm_start->v, warm_start->u);
    if (warm_start->z_lower.size() == problem->num_variables() &&
        warm_start->z_upper.size() == problem->num_variables() &&
        warm_start->lambda.size() == problem->num_constraints()) {
      multipliers = warm_start;
    }
  }

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::SmartPtr<Ipopt::OptionsList> ipopt = app->Options();
  ipopt->SetIntegerValue("print_level", options.print_level);
  ipopt->SetStringValue("sb", "yes");  // no banner
  ipopt->SetStringValue("linear_solver", "mumps");
  ipopt->SetStringValue("mu_strategy", "adaptive");
  // MUMPS by default reserves 1000 % of its estimated workspace each factorization; the system time
  // of that allocation was a third of the solve (60 s recording). Ipopt raises it again on need.
  ipopt->SetIntegerValue("mumps_mem_percent", 10);
  // Ipopt refines every solve at least once by default. MUMPS's first solve already meets Ipopt's
  // residual test here (ratio ~1e-15 against residual_ratio_max 1e-10), and Ipopt still refines
  // whenever it does not: refinement on demand only saves a back-solve per right-hand side (3-4 an
  // iteration; 12 % of the crossfaded 332 s SM solve with the same 36 iterations). The rounding
  // differences can change a long Gauss-Newton tail (butt-joined 332 s: 131 instead of 111; docs/offline.md).
  ipopt->SetIntegerValue("min_refinement_steps", 0);
  ipopt->SetNumericValue("tol", options.tol);
  ipopt->SetIntegerValue("max_iter", options.max_iter);
  // The cost carries 1/K (eq. 11), so its gradient entries are O(1/K): scaling by K makes them O(1)
  // whatever the recording's length. Without it Ipopt failed (restoration) on a 1 rad/s yaw
  // triangle at tol 1e-6 (docs/offline.md).
  ipopt->SetNumericValue("obj_scaling_factor", static_cast<double>(K));
  if (options.model == OfflineModel::kSm) ipopt->SetStringValue("jac_c_constant", "yes");
  if (options.hessian == OfflineHessian::kLbfgs) {
    ipopt->SetStringValue("hessian_approximation", "limited-memory");
  }
  // Exact bounds: with Ipopt's default relaxation (1e-8) the final projection onto the original
  // bounds broke the dynamics by up to 1e-6 (AM, 60 s recording); without it, same iterations.
  ipopt->SetNumericValue("bound_relax_factor", 0.0);
  if (warm_start != nullptr) {
    // Start on the given iterate: a tiny barrier parameter held fixed (monotone), little push from
    // the bounds, and bound multipliers from mu (the file has none). From an optimal primal point
    // this converges in a few iterations (docs/offline.md).
    ipopt->SetStringValue("mu_strategy", "monotone");
    ipopt->SetNumericValue("mu_init", 1e-9);
    ipopt->SetNumericValue("bound_push", 1e-9);
    ipopt->SetNumericValue("bound_frac", 1e-9);
    ipopt->SetStringValue("bound_mult_init_method", "mu-based");
    if (multipliers != nullptr) {
      ipopt->SetStringValue("warm_start_init_point", "yes");
      ipopt->SetNumericValue("warm_start_bound_push", 1e-9);
      ipopt->SetNumericValue("warm_start_bound_frac", 1e-9);
      ipopt->SetNumericValue("warm_start_mult_bound_push", 1e-9);
    }
  }
  if (options.derivative_test != "none") {
    ipopt->SetStringValue("derivative_test", options.derivative_test);
    // Ipopt differences forward with this step: its error h f'' / 2 stays below the checker's 1e-4
    // (relative) for iterates of realistic size; see tests/offline/offline_solver_test.cc.
    ipopt->SetNumericValue("derivative_test_perturbation", 1e-8);
    ipopt->SetNumericValue("point_perturbation_radius", 0.0);
  }
  for (const auto& [name, value] : options.ipopt_options) {
    // The registered type of the option decides how to read the value.
    const Ipopt::SmartPtr<const Ipopt::RegisteredOption> option =
        app->RegOptions()->GetOption(name);
    if (!Ipopt::IsValid(option)) throw InputError("unknown Ipopt option " + name);
    char* end = nullptr;
    bool ok = false;
    if (option->Type() == Ipopt::OT_Integer) {
      const long v = std::strtol(value.c_str(), &end, 10);
      ok = !value.empty() && *end == '\0' &&
           ipopt->SetIntegerValue(name, static_cast<Ipopt::Index>(v));
    } else if (option->Type() == Ipopt::OT_Number) {
      const double v = std::strtod(value.c_str(), &end);
      ok = !value.empty() && *end == '\0' && ipopt->SetNumericValue(name, v);
    } else {
      ok = ipopt->SetStringValue(name, value);
    }
    if (!ok) throw InputError("invalid Ipopt option " + name + " = " + value);
  }

  OfflineSolution out;
  out.model = options.model;
  out.stage_time = stage_time;
  out.stage_steps = m;
  out.sample_time = params.sample_time;
  OfflineSummary& summary = out.summary;
  summary.num_stages = K;
  summary.num_variables = problem->num_variables();
  summary.num_constraints = problem->num_constraints();

  const HessianMode mode =
      options.hessian == OfflineHessian::kExact ? HessianMode::kExact : HessianMode::kGaussNewton;
  Ipopt::SmartPtr<OfflineTnlp> tnlp =
      new OfflineTnlp(problem.get(), mode, start, multipliers, options, t0);
  Ipopt::ApplicationReturnStatus status = app->Initialize("");
  const Clock::time_point t_solve = Clock::now();
  if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(tnlp);
  summary.solver_time = Seconds(t_solve);
  summary.ipopt_status = IpoptStatusName(status);
  summary.status = ToOfflineStatus(status, tnlp->wall_time_stop());
  summary.iterations = tnlp->iterations();
  summary.function_evaluations = tnlp->evaluations();
  summary.evaluation_time = tnlp->evaluation_time();
  summary.exact_hessian_from = tnlp->exact_hessian_from();

  // The trajectory at the final iterate (or the start if Ipopt stopped before one).
  const Eigen::VectorXd& z = tnlp->solution();
  problem->Linearize(z.data());
  summary.objective = problem->Objective();
  summary.max_dynamics_violation = problem->MaxDynamicsViolation(z.data());
  const int nx = problem->state_size();
  out.time = stage_times;
  out.q.resize(K + 1, kNumAxes);
  out.v.resize(K + 1, kNumAxes);
  out.u.setZero(K + 1, kNu);
  out.w.setZero(K + 1, kNw);
  out.y_reference.resize(K + 1, kNy);
  out.y_model.resize(K + 1, kNy);
  Eigen::Matrix<double, 6, 1> sum_squares = Eigen::Matrix<double, 6, 1>::Zero();
  for (int k = 0; k <= K; ++k) {
    const int x = problem->XOffset(k);
    out.q.row(k) = z.segment<kNumAxes>(x).transpose();
    out.v.row(k) = z.segment<kNumAxes>(x + kNumAxes).transpose();
    if (nx == kNxAug) out.w.row(k) = z.segment<kNw>(x + kNx).transpose();
    if (k < K) out.u.row(k) = z.segment<kNu>(problem->UOffset(k)).transpose();
    out.y_reference.row(k) = reference[k].transpose();
    const VecY y = problem->StageOutput(k);
    out.y_model.row(k) = y.transpose();
    if (k < K) sum_squares += (y - reference[k]).cwiseAbs2();
  }
  summary.rms_error = (sum_squares / K).cwiseSqrt();
  out.z = z;
  if (tnlp->finalized()) {
    out.z_lower = tnlp->z_lower();
    out.z_upper = tnlp->z_upper();
    out.lambda = tnlp->lambda();
  }
  summary.wall_time = Seconds(t0);
  return out;
}

}  // namespace cms
