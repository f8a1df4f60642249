// The reference low-pass (paper Sec. IV): zero lag, |H|^2 = 1/2 at 5 Hz, no start-up transient.
#include "io/signal_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace cms {
namespace {

constexpr double kTs = 0.012;
// The prewarped bilinear design is exact at the cut-off; what remains is the finite fit window and
// the edge handling, far below this.
constexpr double kMagnitudeTolerance = 1e-3;

// Amplitude of the f [Hz] component of x, by least squares over a whole number of periods.
double Amplitude(const Eigen::VectorXd& x, double f, double ts, Eigen::Index begin, Eigen::Index count) {
  double c = 0.0, s = 0.0;
  for (Eigen::Index i = begin; i < begin + count; ++i) {
    c += x(i) * std::cos(2 * M_PI * f * i * ts);
    s += x(i) * std::sin(2 * M_PI * f * i * ts);
  }
  return 2.0 * std::hypot(c, s) / static_cast<double>(count);
}

TEST(ZeroLagLowPass, MagnitudeIsOneHalfAtFiveHertz) {
  // 5 Hz at ts = 12 ms: a period is 16.67 samples, 3 periods are exactly 50 samples.
  const Eigen::Index n = 2000;
  Eigen::MatrixXd x(n, 1);
  for (Eigen::Index i = 0; i < n; ++i) x(i, 0) = std::sin(2 * M_PI * 5.0 * i * kTs);
  const Eigen::VectorXd y = ZeroLagLowPass(x, kTs, 5.0).col(0);
  EXPECT_NEAR(Amplitude(y, 5.0, kTs, 500, 1000), 0.5, kMagnitudeTolerance);
  // A first-order filter applied twice: |H(f)|^2 = 1 / (1 + (tan(pi f ts) / tan(pi fc ts))^2).
  for (Eigen::Index i = 0; i < n; ++i) x(i, 0) = std::sin(2 * M_PI * 1.25 * i * kTs);
  const double k_ratio = std::tan(M_PI * 1.25 * kTs) / std::tan(M_PI * 5.0 * kTs);
  EXPECT_NEAR(Amplitude(ZeroLagLowPass(x, kTs, 5.0).col(0), 1.25, kTs, 400, 1200),
              1.0 / (1.0 + k_ratio * k_ratio), kMagnitudeTolerance);
}

TEST(ZeroLagLowPass, CrossCorrelationPeaksAtLagZero) {
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Index n = 4000;
  Eigen::MatrixXd x(n, 1);
  for (Eigen::Index i = 0; i < n; ++i) x(i, 0) = noise(random);
  const Eigen::VectorXd y = ZeroLagLowPass(x, kTs, 5.0).col(0);
  const auto correlation = [&](int lag) {
    double sum = 0.0;
    for (Eigen::Index i = 50; i < n - 50; ++i) sum += x(i, 0) * y(i + lag);
    return sum;
  };
  const double at_zero = correlation(0);
  for (int lag = -20; lag <= 20; ++lag) {
    if (lag != 0) {
      EXPECT_LT(correlation(lag), at_zero) << "lag " << lag;
    }
  }
  // Symmetric impulse response: a zero-phase filter has equal correlation at +lag and -lag.
  EXPECT_NEAR(correlation(3), correlation(-3), 0.05 * at_zero);
}

TEST(ZeroLagLowPass, PulseIsNotDelayed) {
  // The centroid of a filtered pulse stays at the centroid of the pulse.
  const Eigen::Index n = 1000;
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(n, 1);
  x.block(400, 0, 101, 1).setOnes();  // centre at sample 450
  const Eigen::VectorXd y = ZeroLagLowPass(x, kTs).col(0);
  double moment = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) moment += i * y(i);
  EXPECT_NEAR(moment / y.sum(), 450.0, 1e-6);
  // The area is preserved (DC gain 1).
  EXPECT_NEAR(y.sum(), 101.0, 1e-9);
}

TEST(ZeroLagLowPass, ConstantSignalHasNoTransient) {
  const Eigen::MatrixXd x = Eigen::MatrixXd::Constant(300, 3, -9.81);
  EXPECT_LT((ZeroLagLowPass(x, kTs) - x).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ZeroLagLowPass, RejectsCutoffAboveNyquist) {
  EXPECT_THROW(DesignFirstOrderLowPass(50.0, kTs), std::invalid_argument);
  EXPECT_THROW(DesignFirstOrderLowPass(0.0, kTs), std::invalid_argument);
}

TEST(InterpolateLinear, InterpolatesAndClampsAtTheEnds) {
  Eigen::VectorXd t(3);
  t << 0.0, 1.0, 3.0;
  Eigen::MatrixXd v(3, 1);
  v << 0.0, 2.0, 6.0;
  Eigen::VectorXd q(5);
  q << -1.0, 0.5, 1.0, 2.0, 5.0;
  Eigen::VectorXd expected(5);
  expected << 0.0, 1.0, 2.0, 4.0, 6.0;
  EXPECT_LT((InterpolateLinear(t, v, q).col(0) - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(UniformGrid(0.0, 0.05, 0.012).size(), 5);
}

}  // namespace
}  // namespace cms
