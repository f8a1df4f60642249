// Options, status and summary of the structured QP solver (riccati_ipm_solver.h). Kept apart from the
// templated solver so that callers can log and configure without instantiating it (Ceres style:
// Options with in-class defaults and IsValid, a Summary that starts as "not solved", a one-line report).
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace cms::qp {

enum class SolverStatus {
  kNotSolved,         // Solve() not called yet.
  kSolved,            // All residuals and the complementarity below their tolerances.
  kMaxIterations,     // Options::max_iterations reached; the last iterate is returned.
  kMinStep,           // The step length fell below Options::min_step (stalled); last iterate returned.
  kNonFiniteData,     // NaN/inf in the QP data (bounds may be +-inf, not NaN; lower != +inf).
  kNonFiniteIterate,  // An iterate or residual became NaN/inf (numerical breakdown).
  kPrimalInfeasible,  // A Farkas certificate was found (or some lower bound exceeds its upper).
  // R + D + B'PB (or the reduced Hessian of a free x_0) was not numerically positive definite: the QP
  // is not strictly convex in u, or rounding broke down (barrier terms far beyond the tolerances).
  kFactorizationFailed,
};

// Stable lower-case names, e.g. "solved", "primal_infeasible"; used in logs and HDF5 attributes.
const char* ToString(SolverStatus status);
inline std::string to_string(SolverStatus status) { return ToString(status); }

// What to take from the OcpQpSolution passed to Solve() as the initial point.
enum class WarmStart {
  kCold,         // Ignore it: forward simulation with u = 0, pushed into the bounds.
  kPrimal,       // Take x and u (e.g. the previous solution after ShiftOneStage()).
  kPrimalDual,   // Take x, u, pi and the bound multipliers.
};
const char* ToString(WarmStart warm_start);

struct SolverOptions {
  int max_iterations = 50;
  // Convergence: infinity norms, absolute (the controller's QPs are scaled in SI units).
  double tol_stationarity = 1e-8;     // Gradient of the Lagrangian.
  double tol_equality = 1e-8;         // Dynamics x_{k+1} - A x_k - B u_k - b_k.
  double tol_inequality = 1e-8;       // Bound residuals (slack consistency).
  double tol_complementarity = 1e-8;  // Average complementarity mu = s'lam / m.
  // Initial point: slacks at least this far from their bounds (where the box is wide enough) and
  // multipliers lam = initial_barrier / slack, so that the initial mu is about initial_barrier.
  double initial_barrier = 1.0;
  double initial_slack = 1.0;
  // Warm start: the guess is pushed this far into the bounds (where the box is wide enough) and its
  // multipliers (kPrimalDual) raised to at least the second value, so that the iterate is strictly
  // interior (a warm start on the boundary stalls an interior-point method). kPrimal takes multipliers
  // initial_barrier / slack.
  double warm_start_min_slack = 1e-2;
  double warm_start_min_multiplier = 1e-2;
  WarmStart warm_start = WarmStart::kCold;
  // Iterative refinement: once mu < refinement_below_mu, each step gets up to this many correction
  // sweeps with the same factorisation, until its stationarity residual is below tol_stationarity / 10;
  // if that fails, the step is recomputed with the stable factorisation. At small mu the barrier terms
  // lam / t (about lam^2 / mu) amplify the factorisation's rounding error into the step's stationarity
  // rows; without refinement the stationarity residual grows as mu falls (docs/qp.md).
  int refinement_steps = 2;
  double refinement_below_mu = 1e-6;
  // Factorise every iteration in the stable (Joseph) form (about twice the flops), not only where
  // the fast recursion breaks down.
  bool stable_factorization = false;
  double fraction_to_boundary = 0.995;  // tau in alpha = min(1, tau * alpha_max).
  double min_step = 1e-10;
  // Use the identity blocks of the axis dynamics A = [[I, a I, 0], [0, I, 0], [dense]],
  // B = [[c I], [d I], [dense]] (paper eq. 6) where a stage has them; other stages use dense kernels.
  bool exploit_structure = true;
  // Primal infeasibility: checked when the largest multiplier exceeds this ...
  double infeasibility_multiplier_threshold = 1e6;
  // ... by the Farkas certificate |E'pi - lam_l + lam_u| <= tol * scale and b'pi + l'lam_l - u'lam_u >=
  // infeasibility_margin * scale, where scale is the largest multiplier.
  double infeasibility_tolerance = 1e-9;
  double infeasibility_margin = 1e-6;
  // Keep per-iteration statistics in the summary (no allocation: the storage is reserved up front).
  bool record_iterations = true;

  // True if every option is in range; otherwise false and, if why != nullptr, the reason.
  bool IsValid(std::string* why) const;
};

struct IterationStats {
  int iteration = 0;
  double mu = 0.0;                // Average complementarity before the step.
  double res_stationarity = 0.0;  // Infinity norms before the step.
  double res_equality = 0.0;
  double res_inequality = 0.0;
  double alpha_affine = 0.0;      // Predictor step length.
  double sigma = 0.0;             // Centering parameter (mu_aff / mu)^3.
  double alpha = 0.0;             // Step length taken.
};

struct SolverSummary {
  SolverStatus status = SolverStatus::kNotSolved;
  int iterations = 0;
  double objective = std::numeric_limits<double>::quiet_NaN();
  double res_stationarity = std::numeric_limits<double>::quiet_NaN();
  double res_equality = std::numeric_limits<double>::quiet_NaN();
  double res_inequality = std::numeric_limits<double>::quiet_NaN();
  double mu = std::numeric_limits<double>::quiet_NaN();
  double solve_time_s = 0.0;
  int num_bounds = 0;             // Finite bounds treated by the interior-point method.
  int num_structured_stages = 0;  // Stages whose dynamics used the axis-structure kernels.
  bool x0_eliminated = false;     // Every component of x_0 fixed by equal bounds.
  // Iterations whose fast Riccati recursion lost positive definiteness and were factorised in the
  // stable form instead (tiny mu; see RiccatiIpmSolver::FactorizeStable).
  int stable_factorizations = 0;
  std::vector<IterationStats> iteration_stats;  // Capacity reserved at setup.

  // "status=solved iterations=11 objective=... res=(...) mu=... time_ms=..."
  std::string BriefReport() const;
  // BriefReport plus one line per iteration.
  std::string FullReport() const;
};

}  // namespace cms::qp
