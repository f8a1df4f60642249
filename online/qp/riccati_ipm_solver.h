// Primal-dual interior-point solver (Mehrotra predictor-corrector) for the OCP QP of ocp_qp.h, with
// each Newton system factorised by a backward Riccati recursion: O(N (nx + nu)^3) per iteration, linear
// in the horizon. This replaces HPMPC, which the paper used for the feedback phase (Sec. III-D).
//
// Real time: every buffer is sized from N in the constructor; Solve() never allocates (checked by
// tests/qp/riccati_ipm_solver_test.cc under an allocation guard).
//
// Structure: stages whose dynamics have the axis form of paper eq. (6),
//     A = [[I, a I, 0], [0, I, 0], [A_w]],   B = [[c I], [d I], [B_w]]     (I of size nu, nx >= 2 nu),
// where the rows A_w, B_w below the 2 nu axis rows are dense (the vibration model for nx = 22), use
// kernels that replace the products with A and B by block additions. Detected per stage and per Solve();
// any other stage uses dense kernels, so dense A_k, B_k stay correct.
//
// Initial value embedding: components of x_0 with equal bounds are eliminated (held at the bound, no
// multipliers); if all of them are, the recursion never forms P_0.
//
// Newton system (one iteration; D = lam_l / t_l + lam_u / t_u on the bounded components):
//   min 1/2 dz' (H + D) dz + g' dz   s.t.  dx_{k+1} = A_k dx_k + B_k du_k + e_k,
// g = r_stat + (rc_l + lam_l res_l) / t_l - (rc_u + lam_u res_u) / t_u, e_k = dynamics residual,
// solved by  Rbar_k = R_k + D_u + B'PB = L L',  Ls = L^{-1} (S_k + B'PA),  P_k = Q_k + D_x + A'PA - Ls'Ls,
// with L^{-1} formed explicitly (nu = 8: small matrix products instead of triangular solves).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "online/qp/ocp_qp.h"
#include "online/qp/solver_types.h"

namespace cms::qp {

namespace internal {

// Bounds of one stage's x or u and their interior-point variables. Infinite bounds are masked
// (has_* = 0, slack 1, multiplier 0) so that every operation is a branch-free fixed-size array
// expression.
template <int n>
struct BoundBlock {
  using Vec = Eigen::Array<double, n, 1>;
  Vec lower, upper;          // Finite bound values, 0 where masked.
  Vec has_lower, has_upper;  // 1 where the bound is finite (and the component not eliminated).
  Vec t_l, t_u;              // Slacks z - lower, upper - z (> 0).
  Vec lam_l, lam_u;          // Multipliers (> 0).
  Vec inv_t_l, inv_t_u;
  Vec inv_lam_l, inv_lam_u;
  Vec res_l, res_u;          // Primal residuals z - lower - t_l, upper - z - t_u.
  Vec rc_l, rc_u;            // Complementarity right-hand side of the current phase.
  Vec dt_l, dt_u, dlam_l, dlam_u;
  Vec diag;                  // Barrier Hessian lam_l / t_l + lam_u / t_u.

  // Loads bounds; components with eliminate = 1 get no bounds. Returns false if lower > upper.
  template <typename V>
  bool Load(const V& lo, const V& up, const Vec& eliminate) {
    const auto l = lo.array();
    const auto u = up.array();
    if ((l > u).any()) return false;
    has_lower = ((l > -kInfinity).template cast<double>()) * (1.0 - eliminate);
    has_upper = ((u < kInfinity).template cast<double>()) * (1.0 - eliminate);
    lower = (has_lower > 0.0).select(l, 0.0);
    upper = (has_upper > 0.0).select(u, 0.0);
    return true;
  }

  int Count() const { return static_cast<int>(has_lower.sum() + has_upper.sum()); }

  // Projects z into the box shrunk by min(margin, width / 4), a point strictly inside where possible.
  template <typename V>
  void ProjectInside(double margin, V* z) const {
    const Vec width = (has_lower * has_upper > 0.0).select(upper - lower, kInfinity);
    const Vec shrink = (0.25 * width).min(margin);
    Vec zz = z->array();
    zz = (has_lower > 0.0).select(zz.max(lower + shrink), zz);
    zz = (has_upper > 0.0).select(zz.min(upper - shrink), zz);
    z->array() = zz;
  }

  // Slacks from z, at least min_slack; multipliers barrier / slack (cold) or given (warm).
  template <typename V>
  void InitSlacks(const V& z, double min_slack) {
    t_l = (has_lower > 0.0).select((z.array() - lower).max(min_slack), 1.0);
    t_u = (has_upper > 0.0).select((upper - z.array()).max(min_slack), 1.0);
  }
  void InitMultipliersFromBarrier(double barrier) {
    lam_l = has_lower * barrier / t_l;
    lam_u = has_upper * barrier / t_u;
  }
  template <typename V>
  void InitMultipliers(const V& l, const V& u, double min_multiplier) {
    lam_l = has_lower * l.array().max(min_multiplier);
    lam_u = has_upper * u.array().max(min_multiplier);
  }

  template <typename V>
  void Residuals(const V& z) {
    res_l = has_lower * (z.array() - lower - t_l);
    res_u = has_upper * (upper - z.array() - t_u);
  }
  double Complementarity() const { return (t_l * lam_l).sum() + (t_u * lam_u).sum(); }
  double MaxAbsResidual() const { return std::max(res_l.abs().maxCoeff(), res_u.abs().maxCoeff()); }
  double MaxMultiplier() const { return std::max(lam_l.maxCoeff(), lam_u.maxCoeff()); }
  bool Finite() const { return t_l.allFinite() && t_u.allFinite() && lam_l.allFinite() && lam_u.allFinite(); }

  // The inverses of the slacks and multipliers from one division per bound, 1 / (t lam). Masked
  // components (t = 1, lam = 0) get 1 / t = 0 and 1 / lam = 1, harmless: their steps are zero.
  void Barrier() {
    const Vec inv_l = 1.0 / (has_lower > 0.0).select(t_l * lam_l, 1.0);
    const Vec inv_u = 1.0 / (has_upper > 0.0).select(t_u * lam_u, 1.0);
    inv_t_l = lam_l * inv_l;
    inv_t_u = lam_u * inv_u;
    inv_lam_l = t_l * inv_l;
    inv_lam_u = t_u * inv_u;
    diag = lam_l * inv_t_l + lam_u * inv_t_u;
  }
  void PredictorRhs() {
    rc_l = t_l * lam_l;
    rc_u = t_u * lam_u;
  }
  // Mehrotra's corrector: adds the second-order term of the predictor step and the centring target.
  void CorrectorRhs(double sigma_mu) {
    rc_l = t_l * lam_l + dt_l * dlam_l - has_lower * sigma_mu;
    rc_u = t_u * lam_u + dt_u * dlam_u - has_upper * sigma_mu;
  }
  // The bounds' contribution to the reduced gradient g.
  Vec Gradient() const {
    return (rc_l + lam_l * res_l) * inv_t_l - (rc_u + lam_u * res_u) * inv_t_u;
  }
  template <typename V>
  void RecoverSteps(const V& dz) {
    dt_l = has_lower * (res_l + dz.array());
    dt_u = has_upper * (res_u - dz.array());
    dlam_l = -(rc_l + lam_l * dt_l) * inv_t_l;
    dlam_u = -(rc_u + lam_u * dt_u) * inv_t_u;
  }
  // The largest relative decrease -dv / v over the slacks and multipliers v (<= 0 if none
  // decreases): the step length to the boundary is its inverse. Products with the inverses of
  // Barrier() instead of divisions; masked components have zero steps and contribute 0.
  double MaxDecreaseRate() const {
    return std::max(std::max((-dt_l * inv_t_l).maxCoeff(), (-dt_u * inv_t_u).maxCoeff()),
                    std::max((-dlam_l * inv_lam_l).maxCoeff(), (-dlam_u * inv_lam_u).maxCoeff()));
  }
  // Adds the bound steps that a correction dz of the primal step implies (zero slack and
  // complementarity right-hand sides; see RiccatiIpmSolver::RefineStep).
  template <typename V>
  void AddCorrection(const V& dz) {
    const Vec c = dz.array();
    dt_l += has_lower * c;
    dt_u -= has_upper * c;
    dlam_l -= lam_l * c * inv_t_l;
    dlam_u += lam_u * c * inv_t_u;
  }
  double ComplementarityAfter(double alpha) const {
    return ((t_l + alpha * dt_l) * (lam_l + alpha * dlam_l)).sum() +
           ((t_u + alpha * dt_u) * (lam_u + alpha * dlam_u)).sum();
  }
  void Step(double alpha) {
    t_l += alpha * dt_l;
    t_u += alpha * dt_u;
    lam_l += alpha * dlam_l;
    lam_u += alpha * dlam_u;
  }
};

// Lower Cholesky factor L of the symmetric positive definite a (lower triangle read) and its inverse
// L^{-1}; false if a pivot is not positive. Fixed-size loops that the compiler unrolls: Eigen's LLT and
// triangular solves dispatch to run-time-sized blocked code, which dominates at n = 8.
template <int n>
bool CholeskyInverse(const Eigen::Matrix<double, n, n>& a, Eigen::Matrix<double, n, n>* l_inv) {
  Eigen::Matrix<double, n, n> l;
  double inv_diag[n];
  for (int j = 0; j < n; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= l(j, k) * l(j, k);
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    const double ljj = std::sqrt(d);
    inv_diag[j] = 1.0 / ljj;
    l(j, j) = ljj;
    for (int i = j + 1; i < n; ++i) {
      double v = a(i, j);
      for (int k = 0; k < j; ++k) v -= l(i, k) * l(j, k);
      l(i, j) = v * inv_diag[j];
    }
  }
  // Forward substitution L X = I, column by column.
  l_inv->setZero();
  for (int j = 0; j < n; ++j) {
    (*l_inv)(j, j) = inv_diag[j];
    for (int i = j + 1; i < n; ++i) {
      double v = 0.0;
      for (int k = j; k < i; ++k) v -= l(i, k) * (*l_inv)(k, j);
      (*l_inv)(i, j) = v * inv_diag[i];
    }
  }
  return true;
}

// The axis form of a stage's dynamics (see the file comment); on = false means dense.
struct AxisDynamics {
  bool on = false;
  double a = 0.0, c = 0.0, d = 0.0;
};

}  // namespace internal

template <int NX, int NU>
class RiccatiIpmSolver {
 public:
  using Qp = OcpQp<NX, NU>;
  using Solution = OcpQpSolution<NX, NU>;
  using StateVector = typename Qp::StateVector;
  using InputVector = typename Qp::InputVector;
  using StateMatrix = typename Qp::StateMatrix;
  using InputMatrix = typename Qp::InputMatrix;
  using CrossMatrix = typename Qp::CrossMatrix;
  using InputGain = typename Qp::InputGain;

  // Sizes every buffer for horizon N. Throws std::invalid_argument for N < 1 or invalid options.
  explicit RiccatiIpmSolver(int horizon, const SolverOptions& options = SolverOptions())
      : N_(horizon) {
    if (horizon < 1) throw std::invalid_argument("RiccatiIpmSolver: horizon N must be >= 1");
    SetOptions(options);
    xb_.resize(N_ + 1);
    ub_.resize(N_);
    x_.resize(N_ + 1);
    u_.resize(N_);
    pi_.resize(N_);
    rx_.resize(N_ + 1);
    ru_.resize(N_);
    e_.resize(N_);
    gx_.resize(N_ + 1);
    gu_.resize(N_);
    dx_.resize(N_ + 1);
    cx_.resize(N_ + 1);
    cu_.resize(N_);
    cpi_.resize(N_);
    du_.resize(N_);
    dpi_.resize(N_);
    P_.assign(N_ + 1, PaddedMatrix::Zero());
    p_.resize(N_ + 1);
    Pe_.resize(N_);
    LsT_.assign(N_, PaddedGain::Zero());
    ST_.assign(N_, PaddedGain::Zero());
    Aw_.assign(N_, Eigen::Matrix<double, NWS, NX>::Zero());
    Bw_.assign(N_, Eigen::Matrix<double, NWS, NU>::Zero());
    AwT_.assign(N_, Eigen::Matrix<double, NXP, NWS>::Zero());
    BwT_.assign(N_, Eigen::Matrix<double, NU, NWS>::Zero());
    w_.resize(N_);
    Linv_.resize(N_);
    axis_.resize(N_);
  }

  // Replaces the options (throws std::invalid_argument if invalid). Reserves the iteration statistics,
  // so it may allocate; call it outside the real-time loop.
  void SetOptions(const SolverOptions& options) {
    std::string why;
    if (!options.IsValid(&why)) throw std::invalid_argument("RiccatiIpmSolver: " + why);
    options_ = options;
    summary_.iteration_stats.clear();
    summary_.iteration_stats.reserve(options_.max_iterations + 1);
  }
  const SolverOptions& options() const { return options_; }
  int horizon() const { return N_; }
  // Exchanges everything but the horizon with `other` (its options, summary, iterate and
  // factorisation): two plans of one controller exchange their solvers with their plans
  // (docs/online.md, "Two plans"). Allocation-free; throws std::invalid_argument if the horizons differ.
  void Swap(RiccatiIpmSolver& other) {
    if (other.N_ != N_) throw std::invalid_argument("RiccatiIpmSolver::Swap: horizon mismatch");
    using std::swap;
    swap(options_, other.options_);
    swap(summary_, other.summary_);
    swap(fixed0_, other.fixed0_);
    swap(x0_all_fixed_, other.x0_all_fixed_);
    swap(num_bounds_, other.num_bounds_);
    swap(axis_, other.axis_);
    swap(xb_, other.xb_);
    swap(ub_, other.ub_);
    swap(x_, other.x_);
    swap(rx_, other.rx_);
    swap(gx_, other.gx_);
    swap(dx_, other.dx_);
    swap(pi_, other.pi_);
    swap(dpi_, other.dpi_);
    swap(e_, other.e_);
    swap(u_, other.u_);
    swap(ru_, other.ru_);
    swap(gu_, other.gu_);
    swap(du_, other.du_);
    swap(cx_, other.cx_);
    swap(cpi_, other.cpi_);
    swap(cu_, other.cu_);
    swap(res_stat_, other.res_stat_);
    swap(res_eq_, other.res_eq_);
    swap(res_ineq_, other.res_ineq_);
    swap(mu_, other.mu_);
    swap(P_, other.P_);
    swap(p_, other.p_);
    swap(Pe_, other.Pe_);
    swap(pe_valid_, other.pe_valid_);
    swap(factorized_, other.factorized_);
    swap(LsT_, other.LsT_);
    swap(w_, other.w_);
    swap(Linv_, other.Linv_);
    swap(P0_, other.P0_);
    swap(llt0_, other.llt0_);
    swap(ST_, other.ST_);
    swap(Aw_, other.Aw_);
    swap(Bw_, other.Bw_);
    swap(AwT_, other.AwT_);
    swap(BwT_, other.BwT_);
  }
  const SolverSummary& summary() const { return summary_; }

  // Solves qp. *solution is the warm start (read if options().warm_start != kCold) and receives the
  // last iterate, whatever the status. Never allocates and never throws for any data; throws
  // std::invalid_argument only if qp or solution has a horizon other than horizon() (a programming
  // error, checked before any work).
  // Defined below the class: not inline, so that extern template suppresses it (docs/build.md).
  SolverStatus Solve(const Qp& qp, Solution* solution);

  // Tangential predictor of the last Solve() (advanced-step feedback, docs/online.md): the first-order
  // change du_0 of the solution's u_0 when the fixed initial state moves by dx0 and the linear cost
  // terms by dq_k, dr_k (nullptr: zero), from the Newton matrix of the last iterate (its barrier terms
  // smooth the active set). The x_0 part alone costs one small matrix-vector product; dq or dr add one
  // backward sweep, O(N nx^2). False (and *du0 untouched) unless the last Solve() returned kSolved or
  // kMaxIterations with every component of x_0 fixed. Allocation-free.
  bool PredictInitialInput(const Qp& qp, const StateVector& dx0, const std::vector<StateVector>* dq,
                           const std::vector<InputVector>* dr, InputVector* du0) {
    if (!factorized_ || !x0_all_fixed_ || du0 == nullptr) return false;
    InputVector w0 = InputVector::Zero();
    if (dq != nullptr || dr != nullptr) {
      StateVector p = dq != nullptr ? (*dq)[N_] : StateVector::Zero();
      for (int k = N_ - 1; k >= 0; --k) {
        InputVector rbar = MulBT(qp, k, p);
        if (dr != nullptr) rbar += (*dr)[k];
        w_[k].noalias() = Linv_[k].lazyProduct(rbar);
        if (k == 0) break;
        StateVector next = MulAT(qp, k, p);
        if (dq != nullptr) next += (*dq)[k];
        next.noalias() -= LsT_[k].template topRows<NX>().lazyProduct(w_[k]);
        p = next;
      }
      w0 = w_[0];
    }
    w0.noalias() += LsT_[0].template topRows<NX>().transpose().lazyProduct(dx0);
    du0->noalias() = -(Linv_[0].transpose().lazyProduct(w0));
    return true;
  }

 private:
  static constexpr int NA = NU;           // Axes in the structured form.
  // Lowest centring target sigma mu, relative to Options::tol_complementarity.
  static constexpr double kTargetFloorFraction = 0.1;
  // Iterative refinement stops once the step's stationarity residual is below this fraction of
  // Options::tol_stationarity.
  static constexpr double kRefinementFraction = 0.1;
  static constexpr int NW = NX - 2 * NU;  // Dense rows below the axis rows (vibration states).
  static constexpr bool kStructurable = NX >= 2 * NU;
  static constexpr int NWS = NW > 0 ? NW : 1;  // Storage size of the dense-row blocks.
  // Padded state size for the Riccati matrices: a multiple of 8 doubles (one AVX-512 register).
  static constexpr int NXP = (NX % 8 == 0 || NX < 8) ? NX : (NX + 7) / 8 * 8;
  using PaddedMatrix = Eigen::Matrix<double, NXP, NXP>;
  using PaddedGain = Eigen::Matrix<double, NXP, NU>;
  using XBlock = internal::BoundBlock<NX>;
  using UBlock = internal::BoundBlock<NU>;
  using StateArray = Eigen::Array<double, NX, 1>;

  SolverStatus Run(const Qp& qp, Solution* solution) {
    if (!DataFinite(qp)) {
      CopyOut(solution, /*iterate_valid=*/false);
      return SolverStatus::kNonFiniteData;
    }
    if (!LoadBounds(qp)) {
      CopyOut(solution, false);
      return SolverStatus::kPrimalInfeasible;
    }
    DetectStructure(qp);
    InitialPoint(qp, *solution);

    SolverStatus status = SolverStatus::kMaxIterations;
    for (int it = 0;; ++it) {
      ComputeResiduals(qp);
      IterationStats stats;
      stats.iteration = it;
      stats.mu = mu_;
      stats.res_stationarity = res_stat_;
      stats.res_equality = res_eq_;
      stats.res_inequality = res_ineq_;
      if (!(std::isfinite(mu_) && std::isfinite(res_stat_) && std::isfinite(res_eq_) &&
            std::isfinite(res_ineq_))) {
        status = SolverStatus::kNonFiniteIterate;
        break;
      }
      if (res_stat_ <= options_.tol_stationarity && res_eq_ <= options_.tol_equality &&
          res_ineq_ <= options_.tol_inequality && mu_ <= options_.tol_complementarity) {
        status = SolverStatus::kSolved;
        break;
      }
      if (it >= options_.max_iterations) {
        status = Certificate(qp) ? SolverStatus::kPrimalInfeasible : SolverStatus::kMaxIterations;
        break;
      }
      if (MaxMultiplier() > options_.infeasibility_multiplier_threshold && Certificate(qp)) {
        status = SolverStatus::kPrimalInfeasible;
        break;
      }

      for (auto& b : xb_) b.Barrier();
      for (auto& b : ub_) b.Barrier();
      // The fast recursion forms P_k = Q + D + A'PA - Ls'Ls by cancellation, which at tiny mu (barrier
      // terms beyond 1e15) can lose positive definiteness; the stable form then takes over.
      bool stable = options_.stable_factorization;
      bool factorized = !stable && Factorize(qp);
      if (!factorized) {
        stable = true;
        factorized = FactorizeStable(qp);
        ++summary_.stable_factorizations;
      }
      if (!factorized) {
        status = SolverStatus::kFactorizationFailed;
        break;
      }
      factorized_ = true;
      // Predictor (affine scaling) step.
      for (auto& b : xb_) b.PredictorRhs();
      for (auto& b : ub_) b.PredictorRhs();
      SolveNewton(qp, /*with_multiplier_step=*/false);  // Only its bound steps are used.
      const double alpha_aff = MaxStep(1.0);
      double mu_aff = 0.0;
      for (const auto& b : xb_) mu_aff += b.ComplementarityAfter(alpha_aff);
      for (const auto& b : ub_) mu_aff += b.ComplementarityAfter(alpha_aff);
      mu_aff /= std::max(num_bounds_, 1);
      const double ratio = mu_ > 0.0 ? std::clamp(mu_aff / mu_, 0.0, 1.0) : 0.0;
      const double sigma = ratio * ratio * ratio;
      // Corrector step with the same factorisation. The centring target stays above a fraction of
      // the complementarity tolerance: going further buys no accuracy and makes the barrier terms
      // lam / t of active bounds (about lam^2 / mu) so large that the factorisation breaks down.
      const double target = std::max(sigma * mu_, kTargetFloorFraction * options_.tol_complementarity);
      for (auto& b : xb_) b.CorrectorRhs(target);
      for (auto& b : ub_) b.CorrectorRhs(target);
      SolveNewton(qp, true);
      if (mu_ < options_.refinement_below_mu && !RefineStep(qp) && !stable) {
        // Refinement did not converge: the fast factorisation is too far off. Redo the corrector
        // with the stable one (same right-hand side).
        ++summary_.stable_factorizations;
        if (!FactorizeStable(qp)) {
          status = SolverStatus::kFactorizationFailed;
          break;
        }
        SolveNewton(qp, true);
        RefineStep(qp);
      }
      const double alpha = std::min(1.0, options_.fraction_to_boundary * MaxStep(1.0 / options_.fraction_to_boundary));
      stats.alpha_affine = alpha_aff;
      stats.sigma = sigma;
      stats.alpha = alpha;
      Record(stats);
      if (!(alpha >= options_.min_step)) {  // Also catches NaN.
        status = Certificate(qp) ? SolverStatus::kPrimalInfeasible : SolverStatus::kMinStep;
        break;
      }
      TakeStep(alpha);
      summary_.iterations = it + 1;
    }
    if (status != SolverStatus::kMinStep) {
      IterationStats last;
      last.iteration = summary_.iterations;
      last.mu = mu_;
      last.res_stationarity = res_stat_;
      last.res_equality = res_eq_;
      last.res_inequality = res_ineq_;
      Record(last);
    }
    if (status == SolverStatus::kSolved && !factorized_) {
      // Solved at the initial point: factorise there, for PredictInitialInput().
      for (auto& b : xb_) b.Barrier();
      for (auto& b : ub_) b.Barrier();
      factorized_ = (!options_.stable_factorization && Factorize(qp)) || FactorizeStable(qp);
    }
    factorized_ = factorized_ &&
                  (status == SolverStatus::kSolved || status == SolverStatus::kMaxIterations);
    summary_.res_stationarity = res_stat_;
    summary_.res_equality = res_eq_;
    summary_.res_inequality = res_ineq_;
    summary_.mu = mu_;
    CopyOut(solution, true);
    return status;
  }

  void Record(const IterationStats& stats) {
    if (options_.record_iterations &&
        summary_.iteration_stats.size() < summary_.iteration_stats.capacity())
      summary_.iteration_stats.push_back(stats);
  }

  // ---- Setup of one solve -------------------------------------------------------------------------

  template <typename V>
  static bool BoundsValid(const V& lo, const V& up) {
    return !lo.hasNaN() && !up.hasNaN() && !(lo.array() == kInfinity).any() &&
           !(up.array() == -kInfinity).any();
  }

  static bool DataFinite(const Qp& qp) {
    for (int k = 0; k <= qp.N; ++k) {
      if (!qp.Q[k].allFinite() || !qp.q[k].allFinite() || !BoundsValid(qp.x_lower[k], qp.x_upper[k]))
        return false;
      if (k == qp.N) break;
      if (!qp.S[k].allFinite() || !qp.R[k].allFinite() || !qp.r[k].allFinite() ||
          !qp.A[k].allFinite() || !qp.B[k].allFinite() || !qp.b[k].allFinite() ||
          !BoundsValid(qp.u_lower[k], qp.u_upper[k]))
        return false;
    }
    return true;
  }

  bool LoadBounds(const Qp& qp) {
    fixed0_ = (qp.x_lower[0].array() == qp.x_upper[0].array()).template cast<double>();
    x0_all_fixed_ = (fixed0_ > 0.0).all();
    summary_.x0_eliminated = x0_all_fixed_;
    const StateArray none = StateArray::Zero();
    const typename UBlock::Vec none_u = UBlock::Vec::Zero();
    num_bounds_ = 0;
    for (int k = 0; k <= N_; ++k) {
      if (!xb_[k].Load(qp.x_lower[k], qp.x_upper[k], k == 0 ? fixed0_ : none)) return false;
      num_bounds_ += xb_[k].Count();
      if (k == N_) break;
      if (!ub_[k].Load(qp.u_lower[k], qp.u_upper[k], none_u)) return false;
      num_bounds_ += ub_[k].Count();
    }
    summary_.num_bounds = num_bounds_;
    return true;
  }

  void DetectStructure(const Qp& qp) {
    int count = 0;
    for (int k = 0; k < N_; ++k) {
      axis_[k] = internal::AxisDynamics();
      if constexpr (kStructurable) {
        if (options_.exploit_structure) axis_[k] = Detect(qp.A[k], qp.B[k]);
      }
      count += axis_[k].on ? 1 : 0;
      ST_[k].template topRows<NX>() = qp.S[k].transpose();
      if constexpr (NW > 0) {
        if (axis_[k].on) {
          Aw_[k] = qp.A[k].template bottomRows<NW>();
          Bw_[k] = qp.B[k].template bottomRows<NW>();
          AwT_[k].template topRows<NX>() = Aw_[k].transpose();
          BwT_[k] = Bw_[k].transpose();
        }
      }
    }
    summary_.num_structured_stages = count;
  }

  static internal::AxisDynamics Detect(const StateMatrix& A, const InputGain& B) {
    internal::AxisDynamics s;
    using AxisMatrix = Eigen::Matrix<double, NA, NA>;
    const double a = A(0, NA), c = B(0, 0), d = B(NA, 0);
    const AxisMatrix I = AxisMatrix::Identity();
    const auto top = A.template topRows<2 * NA>();
    bool ok = top.template block<NA, NA>(0, 0) == I && top.template block<NA, NA>(0, NA) == a * I &&
              top.template block<NA, NA>(NA, 0).isZero(0.0) &&
              top.template block<NA, NA>(NA, NA) == I &&
              B.template topRows<NA>() == c * I && B.template middleRows<NA>(NA) == d * I;
    if constexpr (NW > 0) ok = ok && top.template rightCols<NW>().isZero(0.0);
    if (ok) {
      s.on = true;
      s.a = a;
      s.c = c;
      s.d = d;
    }
    return s;
  }

  void InitialPoint(const Qp& qp, const Solution& warm) {
    const WarmStart mode = options_.warm_start;
    const double margin = mode == WarmStart::kCold ? options_.initial_slack : options_.warm_start_min_slack;
    const double min_slack = 1e-2 * margin;
    for (int k = 0; k <= N_; ++k) {
      StateVector& x = x_[k];
      if (mode == WarmStart::kCold) {
        x = k == 0 ? StateVector::Zero() : StateVector(MulA(qp, k - 1, x_[k - 1]) + MulB(qp, k - 1, u_[k - 1]) + qp.b[k - 1]);
      } else {
        x = warm.x[k];
      }
      if (k == 0) x = (fixed0_ > 0.0).select(qp.x_lower[0].array(), x.array()).matrix();
      xb_[k].ProjectInside(margin, &x);
      xb_[k].InitSlacks(x, min_slack);
      if (mode == WarmStart::kPrimalDual)
        xb_[k].InitMultipliers(warm.lam_x_lower[k], warm.lam_x_upper[k], options_.warm_start_min_multiplier);
      else
        xb_[k].InitMultipliersFromBarrier(options_.initial_barrier);
      if (k == N_) break;
      InputVector& u = u_[k];
      u = mode == WarmStart::kCold ? InputVector::Zero() : warm.u[k];
      ub_[k].ProjectInside(margin, &u);
      ub_[k].InitSlacks(u, min_slack);
      if (mode == WarmStart::kPrimalDual)
        ub_[k].InitMultipliers(warm.lam_u_lower[k], warm.lam_u_upper[k], options_.warm_start_min_multiplier);
      else
        ub_[k].InitMultipliersFromBarrier(options_.initial_barrier);
      pi_[k] = mode == WarmStart::kPrimalDual ? warm.pi[k] : StateVector::Zero();
    }
  }

  // ---- Dynamics products, structured where the stage allows --------------------------------------

  StateVector MulA(const Qp& qp, int k, const StateVector& x) const {
    if constexpr (kStructurable) {
      const internal::AxisDynamics& s = axis_[k];
      if (s.on) {
        StateVector y;
        y.template head<NA>() = x.template head<NA>() + s.a * x.template segment<NA>(NA);
        y.template segment<NA>(NA) = x.template segment<NA>(NA);
        if constexpr (NW > 0) y.template tail<NW>().noalias() = Aw_[k].lazyProduct(x);
        return y;
      }
    }
    return qp.A[k].lazyProduct(x);
  }
  StateVector MulB(const Qp& qp, int k, const InputVector& u) const {
    if constexpr (kStructurable) {
      const internal::AxisDynamics& s = axis_[k];
      if (s.on) {
        StateVector y;
        y.template head<NA>() = s.c * u;
        y.template segment<NA>(NA) = s.d * u;
        if constexpr (NW > 0) y.template tail<NW>().noalias() = Bw_[k].lazyProduct(u);
        return y;
      }
    }
    return qp.B[k].lazyProduct(u);
  }
  StateVector MulAT(const Qp& qp, int k, const StateVector& v) const {
    if constexpr (kStructurable) {
      const internal::AxisDynamics& s = axis_[k];
      if (s.on) {
        StateVector y;
        if constexpr (NW > 0)
          y.noalias() = AwT_[k].template topRows<NX>().lazyProduct(v.template tail<NW>());
        else
          y.setZero();
        y.template head<NA>() += v.template head<NA>();
        y.template segment<NA>(NA) += s.a * v.template head<NA>() + v.template segment<NA>(NA);
        return y;
      }
    }
    return qp.A[k].transpose().lazyProduct(v);
  }
  InputVector MulBT(const Qp& qp, int k, const StateVector& v) const {
    if constexpr (kStructurable) {
      const internal::AxisDynamics& s = axis_[k];
      if (s.on) {
        InputVector y = s.c * v.template head<NA>() + s.d * v.template segment<NA>(NA);
        if constexpr (NW > 0)
          y.noalias() += BwT_[k].lazyProduct(v.template tail<NW>());
        return y;
      }
    }
    return qp.B[k].transpose().lazyProduct(v);
  }

  // ---- Residuals, certificate ----------------------------------------------------------------------

  void ComputeResiduals(const Qp& qp) {
    double stat = 0.0, eq = 0.0, ineq = 0.0, comp = 0.0;
    for (int k = 0; k <= N_; ++k) {
      StateVector& rx = rx_[k];
      rx.noalias() = qp.Q[k].lazyProduct(x_[k]);
      rx += qp.q[k];
      if (k < N_) {
        rx.noalias() += ST_[k].template topRows<NX>().lazyProduct(u_[k]);
        rx += MulAT(qp, k, pi_[k]);
      }
      if (k > 0) rx -= pi_[k - 1];
      rx.array() += xb_[k].lam_u - xb_[k].lam_l;
      if (k == 0) rx.array() *= 1.0 - fixed0_;  // Eliminated components have no stationarity.
      stat = MaxNan(stat, InfNorm(rx));
      xb_[k].Residuals(x_[k]);
      ineq = std::max(ineq, xb_[k].MaxAbsResidual());
      comp += xb_[k].Complementarity();
      if (k == N_) break;
      InputVector& ru = ru_[k];
      ru.noalias() = qp.S[k].lazyProduct(x_[k]);
      ru.noalias() += qp.R[k].lazyProduct(u_[k]);
      ru += qp.r[k] + MulBT(qp, k, pi_[k]);
      ru.array() += ub_[k].lam_u - ub_[k].lam_l;
      stat = MaxNan(stat, InfNorm(ru));
      e_[k] = MulA(qp, k, x_[k]) + MulB(qp, k, u_[k]) + qp.b[k] - x_[k + 1];
      eq = MaxNan(eq, InfNorm(e_[k]));
      ub_[k].Residuals(u_[k]);
      ineq = std::max(ineq, ub_[k].MaxAbsResidual());
      comp += ub_[k].Complementarity();
    }
    res_stat_ = stat;
    res_eq_ = eq;
    res_ineq_ = ineq;
    mu_ = num_bounds_ > 0 ? comp / num_bounds_ : 0.0;
    // A NaN in x, u or pi reaches rx, ru or e (every product term is formed, 0 * NaN = NaN) and
    // the norms above propagate it; NaN or inf in t or lam reaches comp.
    if (!std::isfinite(comp)) mu_ = std::numeric_limits<double>::quiet_NaN();
  }

  // Infinity norm and maximum that propagate NaN (lpNorm and std::max may drop it).
  template <typename V>
  static double InfNorm(const V& v) {
    return v.cwiseAbs().template maxCoeff<Eigen::PropagateNaN>();
  }
  static double MaxNan(double a, double b) { return (b > a || b != b) ? b : a; }

  double MaxMultiplier() const {
    double m = 0.0;
    for (int k = 0; k <= N_; ++k) {
      m = std::max(m, xb_[k].MaxMultiplier());
      if (k == N_) break;
      m = std::max(m, ub_[k].MaxMultiplier());
      m = std::max(m, pi_[k].template lpNorm<Eigen::Infinity>());
    }
    return m;
  }

  // Farkas certificate of primal infeasibility from the current duals y = (pi, lam): the dual
  // direction satisfies E'pi - lam_l + lam_u ~ 0 (relative to its size) and
  // b'pi + lower'lam_l - upper'lam_u > 0, which no feasible (x, u) allows (see docs/qp.md).
  bool Certificate(const Qp& qp) const {
    const double scale = MaxMultiplier();
    if (!(scale > 0.0) || !std::isfinite(scale)) return false;
    double h_max = 0.0, value = 0.0;
    for (int k = 0; k <= N_; ++k) {
      const XBlock& xb = xb_[k];
      StateVector h = (xb.lam_u - xb.lam_l).matrix();
      if (k < N_) h += MulAT(qp, k, pi_[k]);
      if (k > 0) h -= pi_[k - 1];
      if (k == 0) {
        // An eliminated component is an equality x_0 = x0bar with a free multiplier that absorbs h.
        value += (fixed0_ * qp.x_lower[0].array() * h.array()).sum();
        h.array() *= 1.0 - fixed0_;
      }
      h_max = std::max(h_max, h.template lpNorm<Eigen::Infinity>());
      value += (xb.lower * xb.lam_l).sum() - (xb.upper * xb.lam_u).sum();
      if (k == N_) break;
      const UBlock& ubk = ub_[k];
      InputVector hu = MulBT(qp, k, pi_[k]) + (ubk.lam_u - ubk.lam_l).matrix();
      h_max = std::max(h_max, hu.template lpNorm<Eigen::Infinity>());
      value += (ubk.lower * ubk.lam_l).sum() - (ubk.upper * ubk.lam_u).sum() + qp.b[k].dot(pi_[k]);
    }
    return h_max <= options_.infeasibility_tolerance * scale &&
           value >= options_.infeasibility_margin * scale;
  }

  // ---- Riccati factorisation and solve ----------------------------------------------------------

  // Factorises the Newton matrix for the current barrier diagonals. False if not positive definite.
  // Works in the padded size NXP (a multiple of the SIMD width) with zero padding, and keeps the
  // left operands of the products column-major with NXP rows (A_w', S', Ls'), so that Eigen's
  // fixed-size kernels vectorise fully (22 rows would get 2-wide packets).
  bool Factorize(const Qp& qp) {
    pe_valid_ = false;
    P_[N_].template topLeftCorner<NX, NX>() = qp.Q[N_];
    P_[N_].diagonal().template head<NX>() += xb_[N_].diag.matrix();
    for (int k = N_ - 1; k >= 0; --k) {
      const PaddedMatrix& P = P_[k + 1];
      const StateMatrix& A = qp.A[k];
      const InputGain& B = qp.B[k];
      // The small products are evaluated into locals (Mul()) and stored once: written straight into
      // members or the heap, Eigen's lazy products reload their operands after every store, as they
      // might alias (1.5x slower for a 24x6x24 product in isolation). M = P A (24 x 22 on the
      // structured stages, 66 vector registers of data where there are 32) is the exception: as a
      // local, the factorisation is about 15 % slower than with M in the member M_ (nx = 22).
      auto M = M_.template leftCols<NX>();
      PaddedGain SbarT;
      InputMatrix Rbar;
      bool structured = false;
      if constexpr (kStructurable) {
        const internal::AxisDynamics& s = axis_[k];
        if (s.on) {
          // M = P A: columns of P combined by the identity blocks, plus the dense rows A_w.
          if constexpr (NW > 0)
            M.noalias() = P.template middleCols<NW>(2 * NA).lazyProduct(Aw_[k]);
          else
            M.setZero();
          M.template leftCols<NA>() += P.template leftCols<NA>();
          M.template middleCols<NA>(NA) += s.a * P.template leftCols<NA>() + P.template middleCols<NA>(NA);
          // G = A' M is formed below, in the lower panels of P_k only.
          // PB = P B, Rbar = B' P B, SbarT = S' + A' P B.
          PaddedGain PB = s.c * P.template leftCols<NA>() + s.d * P.template middleCols<NA>(NA);
          if constexpr (NW > 0) PB += Mul(P.template middleCols<NW>(2 * NA), Bw_[k]);
          Rbar = s.c * PB.template topRows<NA>() + s.d * PB.template middleRows<NA>(NA);
          SbarT = ST_[k];
          if constexpr (NW > 0) {
            Rbar += Mul(BwT_[k], PB.template middleRows<NW>(2 * NA));
            SbarT += Mul(AwT_[k], PB.template middleRows<NW>(2 * NA));
          }
          SbarT.template topRows<NA>() += PB.template topRows<NA>();
          SbarT.template middleRows<NA>(NA) += s.a * PB.template topRows<NA>() + PB.template middleRows<NA>(NA);
          structured = true;
        }
      }
      if (!structured) {
        M_.template leftCols<NX>().noalias() = P.template leftCols<NX>().lazyProduct(A);
        G_.template topLeftCorner<NX, NX>().noalias() = A.transpose().lazyProduct(M_.template topLeftCorner<NX, NX>());
        if constexpr (NXP > NX) {
          G_.template bottomRows<NXP - NX>().setZero();
          G_.template rightCols<NXP - NX>().setZero();
        }
        PB_.noalias() = P.template leftCols<NX>().lazyProduct(B);
        Rbar.noalias() = B.transpose().lazyProduct(PB_.template topRows<NX>());
        SbarT = ST_[k];
        SbarT.template topRows<NX>().noalias() += A.transpose().lazyProduct(PB_.template topRows<NX>());
      }
      Rbar += qp.R[k];
      Rbar.diagonal() += ub_[k].diag.matrix();
      InputMatrix Linv;
      if (!internal::CholeskyInverse<NU>(Rbar, &Linv)) return false;
      Linv_[k] = Linv;
      const PaddedGain LsT = Mul(SbarT, Linv.transpose());
      LsT_[k] = LsT;
      if (k > 0 || !x0_all_fixed_) {
        // P_k = Q + D + G - Ls'Ls. The symmetric products are formed in the lower panels only
        // (panel j: tile rows j.. of tile column j) and the upper tiles are then mirrored.
        PaddedMatrix& Pk = P_[k];
        ForEachPanel([&](auto panel) {
          constexpr int j0 = decltype(panel)::value * kTile, rows = NXP - j0;
          Eigen::Matrix<double, rows, kTile> Pj =
              -Mul(LsT.template bottomRows<rows>(), LsT.template middleRows<kTile>(j0).transpose());
          if (structured) {
            if constexpr (NW > 0)
              Pj += Mul(AwT_[k].template bottomRows<rows>(), M.template block<NW, kTile>(2 * NA, j0));
          } else {
            Pj += G_.template block<rows, kTile>(j0, j0);
          }
          Pk.template block<rows, kTile>(j0, j0) = Pj;
        });
        if constexpr (kStructurable) {
          if (structured) {
            // The identity blocks of A' (rows of the upper tiles are overwritten by the mirror).
            const double a = axis_[k].a;
            Pk.template topLeftCorner<NA, NX>() += M.template topRows<NA>();
            Pk.template block<NA, NX>(NA, 0) += a * M.template topRows<NA>() + M.template middleRows<NA>(NA);
          }
        }
        MirrorLowerTiles(&Pk);
        Pk.template topLeftCorner<NX, NX>() += qp.Q[k];
        Pk.diagonal().template head<NX>() += xb_[k].diag.matrix();
      }
    }
    return FactorizeInitialState();
  }

  // Tiles of the symmetric products in Factorize(): one SIMD register of doubles where the padded size
  // allows, else the whole matrix.
  static constexpr int kTile = NXP % 8 == 0 ? 8 : NXP;
  static constexpr int kTiles = NXP / kTile;
  template <typename F>
  static void ForEachPanel(F&& f) {
    ForEachPanel(f, std::make_integer_sequence<int, kTiles>());
  }
  template <typename F, int... J>
  static void ForEachPanel(F& f, std::integer_sequence<int, J...>) {
    (f(std::integral_constant<int, J>()), ...);
  }
  // A fixed-size product evaluated into a local temporary (see Factorize()).
  template <typename L, typename R>
  static Eigen::Matrix<double, L::RowsAtCompileTime, R::ColsAtCompileTime> Mul(const L& l, const R& r) {
    return l.lazyProduct(r);
  }
  // Copies the lower tiles of *P onto the upper ones.
  static void MirrorLowerTiles(PaddedMatrix* P) {
    for (int j = 0; j < kTiles; ++j)
      for (int i = j + 1; i < kTiles; ++i)
        P->template block<kTile, kTile>(j * kTile, i * kTile) =
            P->template block<kTile, kTile>(i * kTile, j * kTile).transpose();
  }

  // The same factorisation in the stable (Joseph) form, with dense kernels: with the gain
  // K = Rbar^{-1} Sbar and A_cl = A - B K,
  //   P_k = Q + D_x - S'K - K'S + K'(R + D_u)K + A_cl' P_{k+1} A_cl,
  // a sum of positive semi-definite terms instead of a difference, so rounding cannot make P_k
  // indefinite. About twice the flops of Factorize(); used only where that one broke down.
  bool FactorizeStable(const Qp& qp) {
    pe_valid_ = false;
    P_[N_].setZero();
    P_[N_].template topLeftCorner<NX, NX>() = qp.Q[N_];
    P_[N_].diagonal().template head<NX>() += xb_[N_].diag.matrix();
    for (int k = N_ - 1; k >= 0; --k) {
      const auto P = P_[k + 1].template topLeftCorner<NX, NX>();
      const StateMatrix& A = qp.A[k];
      const InputGain& B = qp.B[k];
      const InputGain PB = P * B;
      InputMatrix R = qp.R[k];
      R.diagonal() += ub_[k].diag.matrix();
      InputMatrix Rbar = R;
      Rbar.noalias() += B.transpose() * PB;
      CrossMatrix Sbar = qp.S[k];
      Sbar.noalias() += PB.transpose() * A;
      if (!internal::CholeskyInverse<NU>(Rbar, &Linv_[k])) return false;
      const CrossMatrix Ls = Linv_[k] * Sbar;
      LsT_[k].setZero();
      LsT_[k].template topRows<NX>() = Ls.transpose();
      if (k > 0 || !x0_all_fixed_) {
        const CrossMatrix K = Linv_[k].transpose() * Ls;
        StateMatrix Acl = A;
        Acl.noalias() -= B * K;
        const StateMatrix PAcl = P * Acl;
        const CrossMatrix RK = R * K;
        StateMatrix Pk = qp.Q[k];
        Pk.diagonal() += xb_[k].diag.matrix();
        Pk.noalias() -= qp.S[k].transpose() * K;
        Pk.noalias() -= K.transpose() * qp.S[k];
        Pk.noalias() += K.transpose() * RK;
        Pk.noalias() += Acl.transpose() * PAcl;
        P_[k].setZero();
        P_[k].template topLeftCorner<NX, NX>() = 0.5 * (Pk + Pk.transpose());
      }
    }
    return FactorizeInitialState();
  }

  // Cholesky factor of the reduced system of the free components of x_0 (fixed rows and columns
  // replaced by identity); true if there are none.
  bool FactorizeInitialState() {
    if (x0_all_fixed_) return true;
    P0_ = P_[0].template topLeftCorner<NX, NX>();
    for (int i = 0; i < NX; ++i) {
      if (fixed0_(i) > 0.0) {
        P0_.row(i).setZero();
        P0_.col(i).setZero();
        P0_(i, i) = 1.0;
      }
    }
    llt0_.compute(P0_);
    return llt0_.info() == Eigen::Success;
  }

  // Solves the Newton system for the current right-hand side (reduced gradient from the bounds'
  // rc_*), then recovers the bound steps.
  void SolveNewton(const Qp& qp, bool with_multiplier_step) {
    for (int k = 0; k <= N_; ++k) {
      gx_[k] = rx_[k] + xb_[k].Gradient().matrix();
      if (k < N_) gu_[k] = ru_[k] + ub_[k].Gradient().matrix();
    }
    Sweep(qp, /*with_dynamics_residual=*/true, &dx_, &du_, with_multiplier_step ? &dpi_ : nullptr);
    for (int k = 0; k <= N_; ++k) {
      xb_[k].RecoverSteps(dx_[k]);
      if (k < N_) ub_[k].RecoverSteps(du_[k]);
    }
  }

  // Iterative refinement of the step (dx, du, dpi, dt, dlam) with the same factorisation. By
  // construction the step meets the linearised dynamics, slack and complementarity equations to
  // rounding; only the stationarity rows carry the factorisation's error, which the barrier terms
  // D = lam / t of active bounds (1e10 and more at small mu) make large. So each correction solves
  // the Newton system for the stationarity residual of the step alone. Up to
  // Options::refinement_steps corrections, until that residual is below a fraction of
  // tol_stationarity; false if it is not.
  bool RefineStep(const Qp& qp) {
    const double target = kRefinementFraction * options_.tol_stationarity;
    for (int r = 0;; ++r) {
      const double residual = StepStationarityResidual(qp);
      if (residual <= target) return true;
      if (r == options_.refinement_steps || !std::isfinite(residual)) return false;
      Sweep(qp, /*with_dynamics_residual=*/false, &cx_, &cu_, &cpi_);
      for (int k = 0; k <= N_; ++k) {
        dx_[k] += cx_[k];
        xb_[k].AddCorrection(cx_[k]);
        if (k == N_) break;
        du_[k] += cu_[k];
        dpi_[k] += cpi_[k];
        ub_[k].AddCorrection(cu_[k]);
      }
    }
  }

  // The stationarity rows of the linearised KKT system at the current step, into gx_, gu_ (the
  // right-hand side of a correction); returns their infinity norm.
  double StepStationarityResidual(const Qp& qp) {
    double norm = 0.0;
    for (int k = 0; k <= N_; ++k) {
      StateVector& g = gx_[k];
      g.noalias() = qp.Q[k].lazyProduct(dx_[k]);
      g += rx_[k];
      if (k < N_) {
        g.noalias() += ST_[k].template topRows<NX>().lazyProduct(du_[k]);
        g += MulAT(qp, k, dpi_[k]);
      }
      if (k > 0) g -= dpi_[k - 1];
      g.array() += xb_[k].dlam_u - xb_[k].dlam_l;
      if (k == 0) g.array() *= 1.0 - fixed0_;
      norm = std::max(norm, g.template lpNorm<Eigen::Infinity>());
      if (k == N_) break;
      InputVector& h = gu_[k];
      h.noalias() = qp.S[k].lazyProduct(dx_[k]);
      h.noalias() += qp.R[k].lazyProduct(du_[k]);
      h += ru_[k] + MulBT(qp, k, dpi_[k]);
      h.array() += ub_[k].dlam_u - ub_[k].dlam_l;
      norm = std::max(norm, h.template lpNorm<Eigen::Infinity>());
    }
    return norm;
  }

  // Backward and forward sweep of the factorised Newton system: the step (dx, du, dpi) for the
  // stationarity right-hand sides gx_, gu_ and, if with_dynamics_residual, the dynamics residuals e_
  // (else zero). dpi == nullptr: no multiplier step (the predictor needs only dx, du). The products
  // P_{k+1} e_k are formed once per factorisation and kept for the next sweep.
  void Sweep(const Qp& qp, bool with_dynamics_residual, std::vector<StateVector>* dx,
             std::vector<InputVector>* du, std::vector<StateVector>* dpi) {
    p_[N_] = gx_[N_];
    for (int k = N_ - 1; k >= 0; --k) {
      StateVector pe = p_[k + 1];
      if (with_dynamics_residual) {
        if (!pe_valid_) Pe_[k].noalias() = P_[k + 1].template topLeftCorner<NX, NX>().lazyProduct(e_[k]);
        pe += Pe_[k];
      }
      const InputVector rbar = gu_[k] + MulBT(qp, k, pe);
      w_[k].noalias() = Linv_[k].lazyProduct(rbar);
      if (k > 0 || !x0_all_fixed_) {
        p_[k] = gx_[k] + MulAT(qp, k, pe);
        p_[k].noalias() -= LsT_[k].template topRows<NX>().lazyProduct(w_[k]);
      }
    }
    if (with_dynamics_residual) pe_valid_ = true;
    if (x0_all_fixed_) {
      (*dx)[0].setZero();
    } else {
      StateVector rhs = -p_[0];
      rhs.array() *= 1.0 - fixed0_;
      llt0_.solveInPlace(rhs);
      (*dx)[0] = rhs;
    }
    for (int k = 0; k < N_; ++k) {
      InputVector v = w_[k];
      v.noalias() += LsT_[k].template topRows<NX>().transpose().lazyProduct((*dx)[k]);
      (*du)[k].noalias() = -(Linv_[k].transpose().lazyProduct(v));
      (*dx)[k + 1] = MulA(qp, k, (*dx)[k]) + MulB(qp, k, (*du)[k]);
      if (with_dynamics_residual) (*dx)[k + 1] += e_[k];
      if (dpi != nullptr) {
        (*dpi)[k] = p_[k + 1];
        (*dpi)[k].noalias() += P_[k + 1].template topLeftCorner<NX, NX>().lazyProduct((*dx)[k + 1]);
      }
    }
  }

  // Largest alpha <= alpha_max keeping slacks and multipliers nonnegative (up to rounding).
  double MaxStep(double alpha_max) const {
    double rate = 0.0;
    for (const auto& b : xb_) rate = std::max(rate, b.MaxDecreaseRate());
    for (const auto& b : ub_) rate = std::max(rate, b.MaxDecreaseRate());
    return rate * alpha_max > 1.0 ? 1.0 / rate : alpha_max;
  }

  void TakeStep(double alpha) {
    for (int k = 0; k <= N_; ++k) {
      x_[k] += alpha * dx_[k];
      xb_[k].Step(alpha);
      if (k == N_) break;
      u_[k] += alpha * du_[k];
      pi_[k] += alpha * dpi_[k];
      ub_[k].Step(alpha);
    }
  }

  void CopyOut(Solution* s, bool iterate_valid) const {
    if (!iterate_valid) return;
    for (int k = 0; k <= N_; ++k) {
      s->x[k] = x_[k];
      s->lam_x_lower[k] = xb_[k].lam_l.matrix();
      s->lam_x_upper[k] = xb_[k].lam_u.matrix();
      if (k == N_) break;
      s->u[k] = u_[k];
      s->pi[k] = pi_[k];
      s->lam_u_lower[k] = ub_[k].lam_l.matrix();
      s->lam_u_upper[k] = ub_[k].lam_u.matrix();
    }
  }

  const int N_;
  SolverOptions options_;
  SolverSummary summary_;

  // Problem-dependent setup of the current solve.
  StateArray fixed0_ = StateArray::Zero();  // 1 for eliminated components of x_0.
  bool x0_all_fixed_ = false;
  int num_bounds_ = 0;
  std::vector<internal::AxisDynamics> axis_;

  // Iterate and residuals.
  std::vector<XBlock> xb_;
  std::vector<UBlock> ub_;
  std::vector<StateVector> x_, rx_, gx_, dx_, pi_, dpi_, e_;
  std::vector<InputVector> u_, ru_, gu_, du_;
  std::vector<StateVector> cx_, cpi_;  // Correction of the step in RefineStep.
  std::vector<InputVector> cu_;
  double res_stat_ = 0.0, res_eq_ = 0.0, res_ineq_ = 0.0, mu_ = 0.0;

  // Riccati factorisation (padded to NXP, padding zero): P_k, p_k, L^{-1} of Rbar_k = L L',
  // LsT_k = Sbar_k' L^{-T}, w_k = L^{-1} rbar_k.
  std::vector<PaddedMatrix> P_;
  std::vector<StateVector> p_;
  std::vector<StateVector> Pe_;  // P_{k+1} e_k of the current factorisation (valid if pe_valid_).
  bool pe_valid_ = false;
  bool factorized_ = false;  // the last Solve() left a factorisation of its last iterate
  std::vector<PaddedGain> LsT_;
  std::vector<InputVector> w_;
  std::vector<InputMatrix> Linv_;
  StateMatrix P0_;
  Eigen::LLT<StateMatrix> llt0_;
  // Per-solve copies: S_k' and, on structured stages, the dense rows A_w, B_w and their transposes
  // (compact, so that the structured kernels never touch the rest of A_k and B_k).
  std::vector<PaddedGain> ST_;
  std::vector<Eigen::Matrix<double, NWS, NX>> Aw_;
  std::vector<Eigen::Matrix<double, NWS, NU>> Bw_;
  std::vector<Eigen::Matrix<double, NXP, NWS>> AwT_;
  std::vector<Eigen::Matrix<double, NU, NWS>> BwT_;
  // Scratch of one stage.
  PaddedMatrix M_ = PaddedMatrix::Zero(), G_ = PaddedMatrix::Zero();
  PaddedGain PB_ = PaddedGain::Zero();
};

}  // namespace cms::qp

// Solve() is defined outside the class so that it is not an inline function: GCC instantiates every
// inline member of an extern template in each translation unit that calls it (to inline it), and
// Solve() reaches all of the solver. Out of class, a translation unit that includes this header for
// an instantiated size compiles none of the solver (docs/build.md).
namespace cms::qp {

template <int NX, int NU>
SolverStatus RiccatiIpmSolver<NX, NU>::Solve(const Qp& qp, Solution* solution) {
  const auto start = std::chrono::steady_clock::now();
  if (qp.N != N_ || solution == nullptr || solution->N != N_ ||
      solution->x.size() != static_cast<std::size_t>(N_ + 1))
    throw std::invalid_argument("RiccatiIpmSolver::Solve: horizon mismatch");
  qp.CheckSizes();
  summary_.status = SolverStatus::kNotSolved;
  summary_.iterations = 0;
  summary_.stable_factorizations = 0;
  summary_.iteration_stats.clear();
  summary_.objective = summary_.res_stationarity = summary_.res_equality =
      summary_.res_inequality = summary_.mu = std::numeric_limits<double>::quiet_NaN();
  factorized_ = false;
  const SolverStatus status = Run(qp, solution);
  summary_.status = status;
  summary_.objective = Objective(qp, *solution);
  summary_.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return status;
}

// The controller's sizes (n_x = 16 plain, 22 augmented; n_u = 8) are compiled once, in
// online/qp/riccati_ipm_solver_{16,22}x8.cc, and linked from cms_qp (docs/build.md).
extern template class RiccatiIpmSolver<16, 8>;
extern template class RiccatiIpmSolver<22, 8>;

}  // namespace cms::qp
