#include "io/signal_filter.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace cms {

FirstOrderLowPass DesignFirstOrderLowPass(double cutoff_frequency, double sample_time) {
  if (!(sample_time > 0.0) || !(cutoff_frequency > 0.0) ||
      !(cutoff_frequency < 0.5 / sample_time)) {
    throw std::invalid_argument("low-pass cut-off " + std::to_string(cutoff_frequency) +
                                " Hz must lie between 0 and the Nyquist frequency " +
                                std::to_string(0.5 / sample_time) + " Hz");
  }
  // Prewarped bilinear transform: s = (2/ts) (1 - z^-1) / (1 + z^-1), wc = (2/ts) tan(pi fc ts).
  const double k = std::tan(M_PI * cutoff_frequency * sample_time);
  FirstOrderLowPass filter;
  filter.b = k / (1.0 + k);
  filter.a = (k - 1.0) / (1.0 + k);
  return filter;
}

namespace {

// One causal pass over x in the given direction, starting in the steady state of the first input.
void Pass(const FirstOrderLowPass& f, const double* x, double* y, Eigen::Index n, Eigen::Index stride) {
  double x_prev = x[0];
  double y_prev = x[0];  // DC gain is 1, so the steady state output equals the input.
  for (Eigen::Index i = 0; i < n; ++i) {
    const double xi = x[i * stride];
    const double yi = f.b * (xi + x_prev) - f.a * y_prev;
    y[i * stride] = yi;
    x_prev = xi;
    y_prev = yi;
  }
}

}  // namespace

Eigen::MatrixXd ZeroLagLowPass(const Eigen::MatrixXd& signal, double sample_time,
                               double cutoff_frequency) {
  const FirstOrderLowPass filter = DesignFirstOrderLowPass(cutoff_frequency, sample_time);
  const Eigen::Index n = signal.rows();
  if (n < 2) return signal;
  Eigen::MatrixXd result(n, signal.cols());
  Eigen::VectorXd forward(n), backward(n);
  for (Eigen::Index c = 0; c < signal.cols(); ++c) {
    const Eigen::VectorXd column = signal.col(c);
    Pass(filter, column.data(), forward.data(), n, 1);
    // Backward pass: walk the forward output from its end.
    Pass(filter, forward.data() + (n - 1), backward.data() + (n - 1), n, -1);
    result.col(c) = backward;
  }
  return result;
}

Eigen::MatrixXd InterpolateLinear(const Eigen::VectorXd& time, const Eigen::MatrixXd& values,
                                  const Eigen::VectorXd& query) {
  const Eigen::Index n = time.size();
  if (n == 0 || values.rows() != n) {
    throw std::invalid_argument("InterpolateLinear: time and values differ in length or are empty");
  }
  Eigen::MatrixXd result(query.size(), values.cols());
  Eigen::Index j = 0;  // time(j) <= t < time(j + 1); queries are usually increasing
  for (Eigen::Index i = 0; i < query.size(); ++i) {
    const double t = query(i);
    if (t <= time(0)) {
      result.row(i) = values.row(0);
      continue;
    }
    if (t >= time(n - 1)) {
      result.row(i) = values.row(n - 1);
      continue;
    }
    if (time(j) > t) j = 0;
    while (time(j + 1) <= t) ++j;
    const double w = (t - time(j)) / (time(j + 1) - time(j));
    result.row(i) = (1.0 - w) * values.row(j) + w * values.row(j + 1);
  }
  return result;
}

Eigen::VectorXd UniformGrid(double t0, double t_end, double step) {
  if (!(step > 0.0) || !(t_end >= t0)) return Eigen::VectorXd(0);
  const auto count = static_cast<Eigen::Index>(std::floor((t_end - t0) / step + 1e-9)) + 1;
  Eigen::VectorXd grid(count);
  for (Eigen::Index i = 0; i < count; ++i) grid(i) = t0 + static_cast<double>(i) * step;
  return grid;
}

}  // namespace cms
