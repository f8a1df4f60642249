#include "online/stage_cost.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/axis_dynamics.h"
#include "core/kinematics.h"
#include "core/vibration.h"
#include "io/errors.h"

namespace cms {
namespace {

double Square(double value) { return value * value; }

}  // namespace

double StageCost(const CmsParameters& params, const VecY& y, const VecY& y_reference, const VecX& x,
                 const VecX& x_reference, const VecU& u) {
  // ||e||^2_{diag(w)^2} = sum (w_i e_i)^2  (eq. 12, docs/model.md). Plain loops: GCC 12 warns falsely
  // (-Wuninitialized in its AVX-512 intrinsics) on Eigen's vectorised reduction of these sizes.
  double output = 0.0, state = 0.0, input = 0.0;
  for (int i = 0; i < kNy; ++i) output += Square(params.w_y(i) * (y(i) - y_reference(i)));
  for (int i = 0; i < kNumAxes; ++i) {
    state += Square(params.w_q(i) * (x(i) - x_reference(i))) +
             Square(params.w_v(i) * (x(kNumAxes + i) - x_reference(kNumAxes + i)));
    input += Square(params.w_u(i) * u(i));
  }
  return output + state + input;
}

const char* ToString(OutputSource source) {
  return source == OutputSource::kModel ? "y_model" : "y_measured";
}

double MeanStageCost(const CmsParameters& params, const Trajectory& t, const VecX& x_reference,
                     OutputSource source, double t_begin, double t_end) {
  const Eigen::MatrixXd& outputs = source == OutputSource::kModel ? t.y_model : t.y_measured;
  if (outputs.rows() != t.time.size() || outputs.cols() != kNy) {
    throw InputError(std::string("trajectory has no /") + ToString(source) + " of " +
                     std::to_string(t.time.size()) + " x " + std::to_string(kNy));
  }
  double sum = 0.0;
  int count = 0;
  for (Eigen::Index i = 0; i < t.time.size(); ++i) {
    if (t.time(i) < t_begin || t.time(i) > t_end) continue;
    VecX x;
    x.head<kNumAxes>() = t.q.row(i).transpose();
    x.tail<kNumAxes>() = t.v.row(i).transpose();
    const VecU u = t.u.row(i).transpose();
    const VecY y = outputs.row(i).transpose();
    const VecY y_reference = t.y_reference.row(i).transpose();
    sum += StageCost(params, y, y_reference, x, x_reference, u);
    ++count;
  }
  if (count == 0) throw InputError("no trajectory row in the time window");
  return sum / count;
}

double MeanOutputCost(const CmsParameters& params, const Trajectory& t, OutputSource source,
                      double t_begin, double t_end) {
  const Eigen::MatrixXd& outputs = source == OutputSource::kModel ? t.y_model : t.y_measured;
  if (outputs.rows() != t.time.size() || outputs.cols() != kNy || t.y_reference.rows() != t.time.size()) {
    throw InputError(std::string("trajectory has no /") + ToString(source) + " of " +
                     std::to_string(t.time.size()) + " x " + std::to_string(kNy));
  }
  double sum = 0.0;
  int count = 0;
  for (Eigen::Index i = 0; i < t.time.size(); ++i) {
    if (t.time(i) < t_begin || t.time(i) > t_end) continue;
    for (int j = 0; j < kNy; ++j) sum += Square(params.w_y(j) * (outputs(i, j) - t.y_reference(i, j)));
    ++count;
  }
  if (count == 0) throw InputError("no trajectory row in the time window");
  return sum / count;
}

double MeanStateInputCost(const CmsParameters& params, const Trajectory& t, const VecX& x_reference,
                          double t_begin, double t_end) {
  double sum = 0.0;
  int count = 0;
  const VecY y = VecY::Zero();  // y = y_hat: the output term is zero
  for (Eigen::Index i = 0; i < t.time.size(); ++i) {
    if (t.time(i) < t_begin || t.time(i) > t_end) continue;
    VecX x;
    x.head<kNumAxes>() = t.q.row(i).transpose();
    x.tail<kNumAxes>() = t.v.row(i).transpose();
    sum += StageCost(params, y, y, x, x_reference, t.u.row(i).transpose());
    ++count;
  }
  if (count == 0) throw InputError("no trajectory row in the time window");
  return sum / count;
}

Trajectory ImuAlignedWithReference(const Trajectory& run, const std::array<int, kNy>& delay) {
  int max_delay = 0;
  for (const int d : delay) {
    if (d < 0) {
      throw InputError("ImuAlignedWithReference: a delay is negative (" + std::to_string(d) + " samples)");
    }
    max_delay = std::max(max_delay, d);
  }
  if (run.y_measured.rows() != run.time.size() || run.y_reference.rows() != run.time.size()) {
    throw InputError(
        "ImuAlignedWithReference: the run needs /y_measured and /y_reference, one row per /time");
  }
  const Eigen::Index n = run.time.size() - max_delay;
  if (n < 1) {
    throw InputError("ImuAlignedWithReference: the run (" + std::to_string(run.time.size()) +
                     " rows) is not longer than the plant's largest delay (" + std::to_string(max_delay) +
                     " samples)");
  }
  Trajectory out;
  out.time = run.time.head(n);
  out.y_reference = run.y_reference.topRows(n);
  out.y_measured.resize(n, kNy);
  for (int c = 0; c < kNy; ++c) out.y_measured.col(c) = run.y_measured.col(c).segment(delay[c], n);
  return out;
}

double CommandChatter(const Trajectory& t, int* axis) {
  const Eigen::Index n = t.u.rows();
  double worst = 0.0;
  int worst_axis = 0;
  for (Eigen::Index j = 0; j < t.u.cols(); ++j) {
    double sum = 0.0;
    for (Eigen::Index i = 1; i + 1 < n; ++i) sum += Square((t.u(i + 1, j) - 2.0 * t.u(i, j) + t.u(i - 1, j)) / 4.0);
    const double rms = n > 2 ? std::sqrt(sum / static_cast<double>(n - 2)) : 0.0;
    if (rms > worst) {
      worst = rms;
      worst_axis = static_cast<int>(j);
    }
  }
  if (axis != nullptr) *axis = worst_axis;
  return worst;
}

Trajectory SamplePlanAtSampleTime(const CmsParameters& params, const Trajectory& plan,
                                  const Eigen::MatrixXd& y_reference_at_ts) {
  const double ts = params.sample_time;
  const int m = static_cast<int>(std::lround(plan.stage_time / ts));
  if (m < 1 || std::abs(m * ts - plan.stage_time) > 1e-9) {
    throw InputError("plan stage_time " + std::to_string(plan.stage_time) +
                     " s is not a multiple of t_s = " + std::to_string(ts) + " s");
  }
  const int K = static_cast<int>(plan.time.size()) - 1;
  const int n = K * m + 1;
  if (y_reference_at_ts.rows() < n || y_reference_at_ts.cols() != kNy) {
    throw InputError("reference at t_s has " + std::to_string(y_reference_at_ts.rows()) +
                     " rows, the plan needs " + std::to_string(n));
  }
  const bool augmented = plan.model == "AM";
  const AugmentedModel am(params, 1);
  Trajectory out = plan;
  out.time.resize(n);
  out.q.resize(n, kNumAxes);
  out.v.resize(n, kNumAxes);
  out.u.resize(n, kNumAxes);
  out.y_model.resize(n, kNy);
  out.y_reference = y_reference_at_ts.topRows(n);
  out.y_measured.resize(0, kNy);
  out.timing_preparation.resize(0);
  out.timing_feedback.resize(0);
  VecXAug x = VecXAug::Zero();
  x.head<kNumAxes>() = plan.q.row(0).transpose();
  x.segment<kNumAxes>(kNumAxes) = plan.v.row(0).transpose();
  for (int i = 0; i < n; ++i) {
    const VecU u = i < K * m ? VecU(plan.u.row(i / m).transpose()) : VecU::Zero();
    out.time[i] = plan.time[0] + i * ts;
    out.q.row(i) = x.head<kNumAxes>().transpose();
    out.v.row(i) = x.segment<kNumAxes>(kNumAxes).transpose();
    out.u.row(i) = u.transpose();
    if (augmented) {
      VecY y;
      am.Output(x.data(), u.data(), y.data());
      out.y_model.row(i) = y.transpose();
      VecXAug next;
      am.Transition(x.data(), u.data(), next.data());
      x = next;
    } else {
      const VecX xs = x.head<kNx>();
      out.y_model.row(i) = InertialOutput(params, xs, u).transpose();
      x.head<kNx>() = StageTransitionA(ts, 1) * xs + StageTransitionB(ts, 1) * u;
    }
  }
  return out;
}

}  // namespace cms
