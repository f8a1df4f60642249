#include "online/qp/solver_types.h"

#include <cmath>
#include <cstdio>

namespace cms::qp {

const char* ToString(SolverStatus status) {
  switch (status) {
    case SolverStatus::kNotSolved: return "not_solved";
    case SolverStatus::kSolved: return "solved";
    case SolverStatus::kMaxIterations: return "max_iterations";
    case SolverStatus::kMinStep: return "min_step";
    case SolverStatus::kNonFiniteData: return "non_finite_data";
    case SolverStatus::kNonFiniteIterate: return "non_finite_iterate";
    case SolverStatus::kPrimalInfeasible: return "primal_infeasible";
    case SolverStatus::kFactorizationFailed: return "factorization_failed";
  }
  return "unknown";
}

const char* ToString(WarmStart warm_start) {
  switch (warm_start) {
    case WarmStart::kCold: return "cold";
    case WarmStart::kPrimal: return "primal";
    case WarmStart::kPrimalDual: return "primal_dual";
  }
  return "unknown";
}

bool SolverOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* message) {
    if (why != nullptr) *why = message;
    return false;
  };
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!positive(tol_stationarity) || !positive(tol_equality) || !positive(tol_inequality) ||
      !positive(tol_complementarity))
    return fail("tolerances must be positive and finite");
  if (!positive(initial_barrier)) return fail("initial_barrier must be positive and finite");
  if (!positive(initial_slack)) return fail("initial_slack must be positive and finite");
  if (!positive(warm_start_min_slack) || !positive(warm_start_min_multiplier))
    return fail("warm_start_min_slack and warm_start_min_multiplier must be positive and finite");
  if (refinement_steps < 0) return fail("refinement_steps must be >= 0");
  if (!(refinement_below_mu >= 0.0) || std::isnan(refinement_below_mu))
    return fail("refinement_below_mu must be >= 0");
  if (!(fraction_to_boundary > 0.0 && fraction_to_boundary < 1.0))
    return fail("fraction_to_boundary must be in (0, 1)");
  if (!(min_step > 0.0 && min_step < 1.0)) return fail("min_step must be in (0, 1)");
  if (!positive(infeasibility_multiplier_threshold) || !positive(infeasibility_tolerance) ||
      !positive(infeasibility_margin))
    return fail("infeasibility parameters must be positive and finite");
  return true;
}

std::string SolverSummary::BriefReport() const {
  char line[256];
  std::snprintf(line, sizeof(line),
                "status=%s iterations=%d objective=%.10g res_stat=%.2e res_eq=%.2e res_ineq=%.2e "
                "mu=%.2e time_ms=%.3f",
                ToString(status), iterations, objective, res_stationarity, res_equality,
                res_inequality, mu, 1e3 * solve_time_s);
  return line;
}

std::string SolverSummary::FullReport() const {
  std::string report = BriefReport();
  report += "\n iter        mu  res_stat    res_eq  res_ineq  alpha_aff     sigma     alpha\n";
  for (const IterationStats& s : iteration_stats) {
    char line[160];
    std::snprintf(line, sizeof(line), "%5d %9.2e %9.2e %9.2e %9.2e %10.3e %9.2e %9.3e\n",
                  s.iteration, s.mu, s.res_stationarity, s.res_equality, s.res_inequality,
                  s.alpha_affine, s.sigma, s.alpha);
    report += line;
  }
  return report;
}

}  // namespace cms::qp
