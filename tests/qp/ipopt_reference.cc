#include "tests/qp/ipopt_reference.h"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <cmath>

namespace cms::qp::testing {
namespace {

// Ipopt's convention for "no bound".
constexpr double kIpoptInfinity = 1e20;

double ToIpopt(double bound) {
  if (bound == kInfinity) return kIpoptInfinity;
  if (bound == -kInfinity) return -kIpoptInfinity;
  return bound;
}

class QpTnlp : public Ipopt::TNLP {
 public:
  explicit QpTnlp(const SparseQp& qp, IpoptResult* result) : qp_(qp), result_(result) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = qp_.num_variables;
    m = qp_.num_constraints;
    nnz_jac = static_cast<Ipopt::Index>(qp_.jacobian.size());
    nnz_h = static_cast<Ipopt::Index>(qp_.hessian.size());
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override {
    for (int i = 0; i < n; ++i) {
      x_l[i] = ToIpopt(qp_.lower[i]);
      x_u[i] = ToIpopt(qp_.upper[i]);
    }
    for (int i = 0; i < m; ++i) g_l[i] = g_u[i] = qp_.rhs[i];
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number*, Ipopt::Number*, Ipopt::Index, bool init_lambda,
                          Ipopt::Number*) override {
    for (int i = 0; i < n; ++i) {
      // Inside the bounds; Ipopt pushes it further into the interior.
      double v = 0.0;
      if (std::isfinite(qp_.lower[i]) && v < qp_.lower[i]) v = qp_.lower[i];
      if (std::isfinite(qp_.upper[i]) && v > qp_.upper[i]) v = qp_.upper[i];
      x[i] = v;
    }
    return init_x && !init_z && !init_lambda;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    Eigen::Map<const Eigen::VectorXd> z(x, n);
    f = qp_.gradient.dot(z) + 0.5 * Quadratic(z);
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    Eigen::Map<const Eigen::VectorXd> z(x, n);
    Eigen::Map<Eigen::VectorXd> g(grad, n);
    g = qp_.gradient;
    for (const auto& t : qp_.hessian) {
      g[t.row()] += t.value() * z[t.col()];
      if (t.row() != t.col()) g[t.col()] += t.value() * z[t.row()];
    }
    return true;
  }
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m,
              Ipopt::Number* g) override {
    for (int i = 0; i < m; ++i) g[i] = 0.0;
    for (const auto& t : qp_.jacobian) g[t.row()] += t.value() * x[t.col()];
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index* rows, Ipopt::Index* cols, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (std::size_t i = 0; i < qp_.jacobian.size(); ++i) {
        rows[i] = qp_.jacobian[i].row();
        cols[i] = qp_.jacobian[i].col();
      }
    } else {
      for (std::size_t i = 0; i < qp_.jacobian.size(); ++i) values[i] = qp_.jacobian[i].value();
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* rows, Ipopt::Index* cols,
              Ipopt::Number* values) override {
    if (values == nullptr) {
      for (std::size_t i = 0; i < qp_.hessian.size(); ++i) {
        rows[i] = qp_.hessian[i].row();
        cols[i] = qp_.hessian[i].col();
      }
    } else {
      for (std::size_t i = 0; i < qp_.hessian.size(); ++i)
        values[i] = obj_factor * qp_.hessian[i].value();
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number obj_value,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    result_->z = Eigen::Map<const Eigen::VectorXd>(x, n);
    result_->objective = obj_value;
  }

 private:
  double Quadratic(const Eigen::VectorXd& z) const {
    double v = 0.0;
    for (const auto& t : qp_.hessian)
      v += (t.row() == t.col() ? 1.0 : 2.0) * t.value() * z[t.row()] * z[t.col()];
    return v;
  }

  const SparseQp& qp_;
  IpoptResult* result_;
};

}  // namespace

IpoptResult SolveWithIpopt(const SparseQp& qp, double tol) {
  IpoptResult result;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", tol);
  app->Options()->SetNumericValue("constr_viol_tol", tol);
  app->Options()->SetNumericValue("compl_inf_tol", tol);
  app->Options()->SetNumericValue("dual_inf_tol", tol);
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetIntegerValue("max_iter", 1000);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  app->Options()->SetStringValue("hessian_constant", "yes");
  app->Options()->SetStringValue("jac_c_constant", "yes");
  app->Options()->SetStringValue("jac_d_constant", "yes");
  app->Options()->SetStringValue("fixed_variable_treatment", "make_parameter");
  if (app->Initialize() != Ipopt::Solve_Succeeded) return result;
  Ipopt::SmartPtr<Ipopt::TNLP> nlp = new QpTnlp(qp, &result);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(nlp);
  result.ipopt_status = static_cast<int>(status);
  result.solved = status == Ipopt::Solve_Succeeded;
  if (IsValid(app->Statistics())) result.iterations = app->Statistics()->IterationCount();
  return result;
}

}  // namespace cms::qp::testing
