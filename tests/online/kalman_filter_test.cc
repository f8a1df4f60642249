// AxisKalmanFilter: convergence from a wrong initial state on a simulated noisy axis trajectory,
// estimation of the unmeasured velocities (axes 1..6) from positions, a symmetric positive-definite
// covariance, config keys, and no allocation in Predict/Update.
#include "online/kalman_filter.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "core/axis_dynamics.h"
#include "core/config.h"
#include "core/parameters.h"
#include "online/plant.h"
#ifndef CMS_NO_ALLOCATION_COUNTER
#include "tests/common/allocation_counter.h"
#endif

namespace cms {
namespace {

// Steps after which the estimate must have converged: 50 t_s = 0.6 s. With the default (wide) prior
// the position error is removed by the first update and the velocity error within a few steps.
constexpr int kConvergenceSteps = 50;
// Steps of the run, and the steps after convergence over which the errors are checked.
constexpr int kTotalSteps = 1000;
// Position error after convergence: 5 sigma of the encoder noise (1e-4), the filter only smooths it.
constexpr double kPositionTolerance = 5e-4;
// Measured velocities (axes 0, 7): 5 sigma of the velocity sensor noise (1e-3).
constexpr double kMeasuredVelocityTolerance = 5e-3;
// Unmeasured velocities (axes 1..6), inferred from the positions: a finite difference of two
// positions would have sigma sqrt(2) 1e-4 / 0.012 = 0.012 rad/s; the filter averages over many
// steps. Bound: 0.01 rad/s, also checked against 5 sigma of the filter's own covariance below.
constexpr double kUnmeasuredVelocityTolerance = 1e-2;
// Filter consistency: every error within this many standard deviations of P.
constexpr double kSigmaBound = 5.0;
// Symmetry of P to round-off, relative to its largest entry.
constexpr double kSymmetryTolerance = 1e-12;

// A smooth, persistently exciting acceleration inside Table II's limits (different per axis).
VecU Acceleration(const CmsParameters& params, int k) {
  const double t = k * params.sample_time;
  VecU u;
  for (int i = 0; i < kNumAxes; ++i) {
    u(i) = 0.3 * params.limits.u_max(i) * std::sin(2.0 * M_PI * (0.3 + 0.1 * i) * t + i);
  }
  return u;
}

struct Simulation {
  double max_position_error = 0.0;
  double max_measured_velocity_error = 0.0;
  double max_unmeasured_velocity_error = 0.0;
  double max_normalised_error = 0.0;  // max |e_i| / sqrt(P_ii)
  double max_asymmetry = 0.0;
  double min_eigenvalue = 1e300;
};

// Runs the filter against the true model (5) with seeded sensor noise; records errors after
// kConvergenceSteps and covariance properties at every step.
Simulation Simulate(const KalmanOptions& options, const VecX& initial_error, uint32_t seed) {
  const CmsParameters params = DefaultParameters();
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  VecX x_true = params.x_neutral();
  AxisKalmanFilter filter(params, options);
  filter.Reset(x_true + initial_error);
  Simulation s;
  for (int k = 0; k < kTotalSteps; ++k) {
    VecAxes q_measured;
    for (int i = 0; i < kNumAxes; ++i) q_measured(i) = x_true(i) + 1e-4 * normal(rng);
    const Eigen::Vector2d v_measured(x_true(kNumAxes) + 1e-3 * normal(rng),
                                     x_true(kNumAxes + 7) + 1e-3 * normal(rng));
    filter.Update(q_measured, v_measured);

    const AxisKalmanFilter::Covariance& P = filter.covariance();
    s.max_asymmetry =
        std::max(s.max_asymmetry, (P - P.transpose()).cwiseAbs().maxCoeff() / P.cwiseAbs().maxCoeff());
    const Eigen::SelfAdjointEigenSolver<AxisKalmanFilter::Covariance> eig(P);
    s.min_eigenvalue = std::min(s.min_eigenvalue, eig.eigenvalues().minCoeff());
    if (k >= kConvergenceSteps) {
      const VecX e = filter.state() - x_true;
      s.max_position_error = std::max(s.max_position_error, e.head<kNumAxes>().cwiseAbs().maxCoeff());
      s.max_measured_velocity_error =
          std::max({s.max_measured_velocity_error, std::abs(e(kNumAxes)), std::abs(e(kNumAxes + 7))});
      s.max_unmeasured_velocity_error =
          std::max(s.max_unmeasured_velocity_error, e.segment<6>(kNumAxes + 1).cwiseAbs().maxCoeff());
      s.max_normalised_error =
          std::max(s.max_normalised_error, (e.array() / P.diagonal().array().sqrt()).abs().maxCoeff());
    }
    const VecU u = Acceleration(params, k);
    filter.Predict(u);
    VecX x_next;
    AxisStage(params.sample_time, 1, x_true.data(), u.data(), x_next.data());
    x_true = x_next;
  }
  return s;
}

VecX WrongInitialState() {
  VecX e;
  for (int i = 0; i < kNumAxes; ++i) {
    e(i) = (i % 2 == 0 ? 0.1 : -0.1);             // 0.1 m / 0.1 rad
    e(kNumAxes + i) = (i % 3 == 0 ? -0.2 : 0.2);  // 0.2 m/s / 0.2 rad/s
  }
  return e;
}

TEST(AxisKalmanFilter, ConvergesFromAWrongInitialState) {
  const Simulation s = Simulate(KalmanOptions(), WrongInitialState(), 7);
  EXPECT_LT(s.max_position_error, kPositionTolerance);
  EXPECT_LT(s.max_measured_velocity_error, kMeasuredVelocityTolerance);
  EXPECT_LT(s.max_normalised_error, kSigmaBound);
}

TEST(AxisKalmanFilter, EstimatesUnmeasuredVelocitiesFromPositions) {
  const Simulation s = Simulate(KalmanOptions(), WrongInitialState(), 11);
  EXPECT_LT(s.max_unmeasured_velocity_error, kUnmeasuredVelocityTolerance);
  // And the initial 0.2 rad/s error really was removed (not merely hidden by a wide tolerance).
  EXPECT_LT(s.max_unmeasured_velocity_error, 0.2 / 10);
}

TEST(AxisKalmanFilter, WithoutUpdatesTheVelocityErrorPersists) {
  // Sanity check of the test itself: prediction alone cannot remove the initial error.
  const CmsParameters params = DefaultParameters();
  AxisKalmanFilter filter(params, KalmanOptions());
  const VecX x0 = params.x_neutral();
  filter.Reset(x0 + WrongInitialState());
  VecX x_true = x0;
  for (int k = 0; k < kConvergenceSteps; ++k) filter.Predict(VecU::Zero());
  EXPECT_NEAR((filter.state() - x_true)(kNumAxes + 1), 0.2, 1e-12);
}

TEST(AxisKalmanFilter, CovarianceStaysSymmetricPositiveDefinite) {
  const Simulation s = Simulate(KalmanOptions(), WrongInitialState(), 3);
  EXPECT_LT(s.max_asymmetry, kSymmetryTolerance);
  EXPECT_GT(s.min_eigenvalue, 0.0);
}

TEST(AxisKalmanFilter, PredictMatchesTheAxisModel) {
  const CmsParameters params = DefaultParameters();
  KalmanOptions options;
  AxisKalmanFilter filter(params, options);
  VecX x0;
  for (int i = 0; i < kNx; ++i) x0(i) = 0.1 * (i + 1);
  filter.Reset(x0);
  const VecU u = Acceleration(params, 5);
  filter.Predict(u);
  const VecX expected =
      StageTransitionA(params.sample_time, 1) * x0 + StageTransitionB(params.sample_time, 1) * u;
  EXPECT_LT((filter.state() - expected).cwiseAbs().maxCoeff(), 1e-15);
  // P = A P0 A^T + Q: the position variance grows by t_s^2 sigma_v0^2 + sigma_q^2.
  const double ts = params.sample_time;
  const double expected_var = options.initial_std_q * options.initial_std_q +
                              ts * ts * options.initial_std_v * options.initial_std_v +
                              options.process_noise_q(0) * options.process_noise_q(0);
  EXPECT_NEAR(filter.covariance()(0, 0), expected_var, 1e-15);
}

TEST(AxisKalmanFilter, TracksThePlantWhenPredictingWithTheCommandedAcceleration) {
  // The closed loop's usage: increments are computed from the estimate, Predict gets the commanded
  // acceleration (Delta - t_s v_est) / t_s^2, the plant (default sensor noise) follows Delta.
  const CmsParameters params = DefaultParameters();
  const double ts = params.sample_time;
  PlantSimulator plant(params, PlantOptions(), params.x_neutral());
  AxisKalmanFilter filter(params, KalmanOptions());
  filter.Reset(params.x_neutral() + WrongInitialState());
  double max_q = 0.0, max_v = 0.0;
  for (int k = 0; k < 500; ++k) {
    const PlantMeasurement m = plant.Measure();
    filter.Update(m.q, m.v_axes_0_7);
    if (k >= kConvergenceSteps) {
      const VecX e = filter.state() - plant.state();
      max_q = std::max(max_q, e.head<kNumAxes>().cwiseAbs().maxCoeff());
      max_v = std::max(max_v, e.tail<kNumAxes>().cwiseAbs().maxCoeff());
    }
    const VecU u_command = Acceleration(params, k);
    const VecAxes increment = PositionIncrement(ts, filter.state().tail<kNumAxes>(), u_command);
    plant.Step(increment);
    filter.Predict(u_command);
  }
  EXPECT_LT(max_q, kPositionTolerance);
  EXPECT_LT(max_v, kUnmeasuredVelocityTolerance);
}

TEST(AxisKalmanFilter, NoAllocationInPredictAndUpdate) {
#ifdef CMS_NO_ALLOCATION_COUNTER
  GTEST_SKIP() << "tests/common/allocation_counter.cc is not available";
#else
  const CmsParameters params = DefaultParameters();
  AxisKalmanFilter filter(params, KalmanOptions());
  filter.Reset(params.x_neutral());
  const VecAxes q = params.q_neutral;
  const Eigen::Vector2d v(0.01, -0.01);
  const VecU u = VecU::Constant(0.1);
  cms::testing::AllocationGuard guard;
  for (int k = 0; k < 10; ++k) {
    filter.Predict(u);
    filter.Update(q, v);
  }
  EXPECT_EQ(guard.allocations(), 0) << guard.Report();
#endif
}

TEST(KalmanOptions, ValidityAndConfigKeys) {
  KalmanOptions options;
  std::string why;
  EXPECT_TRUE(options.IsValid(&why)) << why;
  options.measurement_noise_v(1) = 0.0;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("measurement_noise_v"), std::string::npos);
  EXPECT_THROW(AxisKalmanFilter(DefaultParameters(), options), std::invalid_argument);

  ConfigFile config = ConfigFile::Parse(
      "kalman.process_noise_q = 1,2,3,4,5,6,7,8\n"
      "kalman.measurement_noise_v = 0.5, 0.25\n"
      "kalman.initial_std_v = 3\n",
      "<test>");
  KalmanOptions read;
  ApplyKalmanConfig(config, &read);
  config.CheckAllUsed();
  EXPECT_EQ(read.process_noise_q(7), 8.0);
  EXPECT_EQ(read.measurement_noise_v(1), 0.25);
  EXPECT_EQ(read.initial_std_v, 3.0);
  EXPECT_EQ(read.initial_std_q, KalmanOptions().initial_std_q);  // untouched

  const auto expect_error = [](const std::string& text, const std::string& key) {
    ConfigFile bad = ConfigFile::Parse(text, "<bad>");
    KalmanOptions o;
    try {
      ApplyKalmanConfig(bad, &o);
      ADD_FAILURE() << "no error for " << text;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_error("kalman.measurement_noise_q = 1,1,1,1,1,1,1,0\n", "kalman.measurement_noise_q");
  expect_error("kalman.process_noise_v = 1,1,1\n", "kalman.process_noise_v");
  expect_error("kalman.initial_std_q = -1\n", "kalman.initial_std_q");
}

}  // namespace
}  // namespace cms
