// Closed-loop simulation: the online controller against the offline optimum on the ideal plant, AM
// against SM on the vibrating plant, injected faults, limits in every run, and the cms_online CLI.
#include "online/closed_loop.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "io/errors.h"
#include "io/imu_import.h"
#include "io/synthetic.h"
#include "offline/offline_solver.h"
#include "offline/offline_trajectory.h"
#include "online/presets.h"
#include "online/stage_cost.h"
#include "tests/common/recording_util.h"
#include "tests/common/run_command.h"

namespace cms {
namespace {

using cms::testing::BatterySignal;
using cms::testing::FirstSeconds;

// The plant follows the commands exactly; the limits hold to rounding.
constexpr double kLimitTolerance = 1e-9;


double Rms(const Eigen::MatrixXd& y, const Eigen::MatrixXd& ref, int column, int shift) {
  double sum = 0.0;
  const int n = static_cast<int>(y.rows()) - shift;
  for (int i = 0; i < n; ++i) sum += std::pow(y(i + shift, column) - ref(i, column), 2);
  return std::sqrt(sum / n);
}

PlantOptions Noiseless(PlantKind kind) {
  PlantOptions o;
  o.kind = kind;
  o.imu_force_noise = o.imu_rate_noise = o.position_noise = o.velocity_noise = 0.0;
  return o;
}

TEST(ClosedLoop, PaperSetupOnTheIdealPlantIsWithinTwentyPercentOfTheOfflineOptimumOnItsGrid) {
  // The paper's controller (--preset=paper: 60 uniform stages of 48 ms) against the optimum on the same
  // 48 ms grid.
  CmsParameters p = DefaultParameters();
  ClosedLoopOptions options;
  ApplyPreset("paper", &p, &options);
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 15.0);
  const OfflineSolution offline = SolveOffline(p, reference, OfflineOptions());
  ASSERT_TRUE(Converged(offline.summary.status)) << offline.summary.BriefReport();
  options.plant = Noiseless(PlantKind::kIdeal);  // plant = controller model
  ClosedLoopSummary summary;
  const Trajectory run = RunClosedLoop(p, reference, options, &summary);
  EXPECT_LE(summary.max_limit_violation, kLimitTolerance);
  EXPECT_EQ(summary.rti.fallbacks, 0);
  // Both on the t_s grid: the run's rows, and the offline plan as the motion it makes at t_s.
  const Trajectory offline_at_ts = SamplePlanAtSampleTime(p, ToTrajectory(offline), run.y_reference);
  const double online_cost = MeanStageCost(p, run, p.x_neutral());
  const double offline_cost = MeanStageCost(p, offline_at_ts, p.x_neutral());
  RecordProperty("online_cost", std::to_string(online_cost));
  RecordProperty("offline_cost", std::to_string(offline_cost));
  EXPECT_LE(online_cost, 1.2 * offline_cost) << "online " << online_cost << " offline " << offline_cost;
  // The optimum is a lower bound, up to its terminal cost and the 1/K weighting of its stages.
  EXPECT_GE(online_cost, 0.95 * offline_cost) << "online " << online_cost << " offline " << offline_cost;
}

// The gap to the best achievable motion (docs/gap.md) as cms_gap_study measures it: the tracking part of
// eq. (12) of the run's IMU (noise-free; the position sensors keep their noise) over that of the optimum
// on the 12 ms grid, solved on the reference with its last sample held for 10 s and compared over the
// reference's own samples. Runs each preset on the ideal plant with SM; checks the limits and the
// fallbacks of every run.
constexpr double kDefaultGapBound = 1.10;  // the default's target on every reference of the gap study

class BestAchievable {
 public:
  explicit BestAchievable(const Recording& reference) : p_(DefaultParameters()), reference_(reference) {
    OfflineOptions offline_options;
    offline_options.stage_steps = 1;
    CmsParameters offline_params = p_;
    offline_params.stage_steps = 1;
    const Recording held = HoldLastSample(reference_, 10.0);
    const OfflineSolution best = SolveOffline(offline_params, held, offline_options);
    converged_ = Converged(best.summary.status);
    EXPECT_TRUE(converged_) << best.summary.BriefReport();
    Eigen::MatrixXd y_held(held.size(), kNy);
    y_held << held.specific_force, held.angular_velocity;
    const Trajectory best_at_ts = SamplePlanAtSampleTime(p_, ToTrajectory(best), y_held);
    optimum_ = MeanOutputCost(p_, best_at_ts, OutputSource::kModel, -std::numeric_limits<double>::infinity(),
                              reference_.time(reference_.size() - 1));
  }
  bool converged() const { return converged_; }
  // The preset's gap (with `first_plan_max_iterations` if > 0); *run gets its closed-loop run.
  double Gap(const std::string& preset, Trajectory* run = nullptr, int first_plan_max_iterations = 0) const {
    CmsParameters pp = p_;
    ClosedLoopOptions options;
    ApplyPreset(preset, &pp, &options);
    if (first_plan_max_iterations > 0) options.rti.first_plan_max_iterations = first_plan_max_iterations;
    options.cycle.alternative.parallel = false;  // as cms_gap_study: independent of the machine's load
    options.plant.kind = PlantKind::kIdeal;
    options.plant.imu_force_noise = options.plant.imu_rate_noise = 0.0;
    ClosedLoopSummary summary;
    const Trajectory r = RunClosedLoop(pp, reference_, options, &summary);
    EXPECT_LE(summary.max_limit_violation, kLimitTolerance) << preset;
    EXPECT_EQ(summary.rti.fallbacks, 0) << preset;
    if (run != nullptr) *run = r;
    return MeanOutputCost(pp, r, OutputSource::kMeasured) / optimum_;
  }

 private:
  CmsParameters p_;
  Recording reference_;
  bool converged_ = false;
  double optimum_ = 0.0;
};

// The reference: the battery's f_x doublet (4 m/s^2, 1 s; 9 s in all), where the default measures 0.996
// and the paper's setup 1.56.
TEST(ClosedLoop, DefaultIsWithinTenPercentOfTheBestAchievableMotionOnAnFxDoublet) {
  const BestAchievable best(BatterySignal("f_x_doublet_A4_D1.h5", DefaultParameters().sample_time));
  ASSERT_TRUE(best.converged());
  const double default_gap = best.Gap("default"), paper_gap = best.Gap("paper");
  RecordProperty("default_gap", std::to_string(default_gap));
  RecordProperty("paper_gap", std::to_string(paper_gap));
  EXPECT_LE(default_gap, kDefaultGapBound);
  // The paper's setup is far from it on this signal: the bound tells the setups apart.
  EXPECT_GT(paper_gap, 1.3);
  std::printf("gap: default %.4f, paper %.4f\n", default_gap, paper_gap);
}

// The battery's f_x pulse (4 m/s^2, 3 s; 11 s in all) needs the robot prepared seconds ahead: the
// default's two plans on 8.64 s measure 1.004 of the best achievable motion, one plan on 4.8 s
// (--preset=one_plan48) 1.110 (docs/gap.md, "One plan on every reference").
TEST(ClosedLoop, DefaultsLongHorizonFollowsTheFxPulseWhereOnePlanOnFourPointEightSecondsDoesNot) {
  constexpr double kOnePlanExcess = 0.05;  // one plan's gap is at least this much above the default's
  const BestAchievable best(BatterySignal("f_x_pulse_A4_D3.h5", DefaultParameters().sample_time));
  ASSERT_TRUE(best.converged());
  const double default_gap = best.Gap("default"), one_plan_gap = best.Gap("one_plan48");
  RecordProperty("default_gap", std::to_string(default_gap));
  RecordProperty("one_plan48_gap", std::to_string(one_plan_gap));
  EXPECT_LE(default_gap, kDefaultGapBound);
  EXPECT_GT(one_plan_gap, default_gap + kOnePlanExcess);
  std::printf("f_x pulse: gap default %.4f, one_plan48 %.4f\n", default_gap, one_plan_gap);
}

// The battery's yaw triangle of 0.5 rad/s, 1 s (the signal from 2.5 s, 10 s in all): the optimum starts
// moving towards it at once, and a plan of one Gauss-Newton iteration a cycle started at rest takes
// about 50 cycles to converge, commanding as it goes. The first plan converged before the run (the
// default, docs/online.md, "The first plan") follows it from the first sample: gap 1.007 against 1.133
// from one iteration, and the first 0.25 s without the start's jolt.
TEST(ClosedLoop, AConvergedFirstPlanFollowsAWeakYawTriangleFromTheFirstSample) {
  constexpr double kConvergedGapBound = 1.05;  // the moonshot bound; measured 1.007
  constexpr double kPlainExcess = 0.05;        // one iteration's gap is at least this much above
  constexpr int kStartSamples = 21;            // the first 0.25 s
  const BestAchievable best(BatterySignal("omega_z_triangle_A0.5_D1.h5", DefaultParameters().sample_time));
  ASSERT_TRUE(best.converged());
  Trajectory converged, plain;
  const double converged_gap = best.Gap("default", &converged);
  const double plain_gap = best.Gap("default", &plain, /*first_plan_max_iterations=*/1);
  RecordProperty("converged_gap", std::to_string(converged_gap));
  RecordProperty("plain_gap", std::to_string(plain_gap));
  EXPECT_LE(converged_gap, kConvergedGapBound);
  EXPECT_GT(plain_gap, converged_gap + kPlainExcess);
  EXPECT_GT(converged.numeric_attributes.at("first_plan_sqp_iterations"), 1.0);
  EXPECT_EQ(plain.numeric_attributes.at("first_plan_sqp_iterations"), 1.0);
  // The run file reports the first plan's objective of eq. (11): the converged plan's is the lower.
  EXPECT_LT(converged.numeric_attributes.at("first_plan_objective"),
            plain.numeric_attributes.at("first_plan_objective"));
  // The largest vertical specific-force error of the start (the reference is at rest there).
  const auto start_error = [&](const Trajectory& run) {
    return (run.y_model.topRows(kStartSamples).col(2) - run.y_reference.topRows(kStartSamples).col(2))
        .cwiseAbs()
        .maxCoeff();
  };
  const double converged_jolt = start_error(converged), plain_jolt = start_error(plain);
  RecordProperty("converged_start_error", std::to_string(converged_jolt));
  RecordProperty("plain_start_error", std::to_string(plain_jolt));
  EXPECT_LT(converged_jolt, 0.5 * plain_jolt);
  std::printf("yaw triangle: gap converged %.4f, one iteration %.4f; start's f_z error %.4f, %.4f m/s^2\n",
              converged_gap, plain_gap, converged_jolt, plain_jolt);
}

// The battery's vertical doublet (2 m/s^2, 3 s; 11 s in all) asks for more than the robot can give, and
// a full Gauss-Newton step a cycle overshoots there: with beta = 0.01 the command alternated from
// sample to sample by up to 2 rad/s^2 on axis 4 (chatter 0.31 rad/s^2, CommandChatter) and the gap was
// 1.27. The default's Levenberg-Marquardt term damps the step (docs/online.md, "The
// Levenberg-Marquardt term"): no chatter, and within 1.10 of the best achievable motion.
TEST(ClosedLoop, DefaultFollowsTheVerticalDoubletWithoutChatter) {
  // Ten times the optimum's own second difference here (0.002), a fifteenth of the chatter above.
  constexpr double kChatterBound = 0.02;
  const BestAchievable best(BatterySignal("f_z_doublet_A2_D3.h5", DefaultParameters().sample_time));
  ASSERT_TRUE(best.converged());
  Trajectory run;
  const double gap = best.Gap("default", &run);
  int axis = 0;
  const double chatter = CommandChatter(run, &axis);
  RecordProperty("gap", std::to_string(gap));
  RecordProperty("chatter", std::to_string(chatter));
  EXPECT_LE(gap, kDefaultGapBound);
  EXPECT_LE(chatter, kChatterBound) << "axis " << axis + 1;
  std::printf("vertical doublet: gap %.4f, chatter %.4f (axis %d)\n", gap, chatter, axis + 1);
}

// A plan that brakes an axis onto its limit at full deceleration, which the safety filter passes to the
// sample (docs/online.md, "Safety"): on an 8.64 s horizon the battery's yaw triangle of 1 rad/s, 1 s
// drives the wrist A5 onto its limit. Every QP solves and no command leaves the limits. Without the
// QP's bounds giving way along the braking path from the estimate (RtiController), three QPs in a row
// fail there and the run ends in a fault stop.
TEST(ClosedLoop, LongHorizonBrakesTheWristOntoItsLimitWithoutAFallback) {
  CmsParameters p = DefaultParameters();
  ClosedLoopOptions options;
  ApplyPreset("one_plan", &p, &options);
  p.horizon = 132;  // 16 x 12 ms, 56 x 48 ms, 60 x 96 ms
  p.coarse_stages = 60;
  options.plant.kind = PlantKind::kIdeal;
  const Recording reference = BatterySignal("omega_z_triangle_A1_D1.h5", p.sample_time);
  ASSERT_GT(reference.size(), 0);
  ClosedLoopSummary summary;
  const Trajectory run = RunClosedLoop(p, reference, options, &summary);
  EXPECT_EQ(summary.rti.fallbacks, 0);
  EXPECT_LE(summary.max_limit_violation, kLimitTolerance);
  // The case is exercised: A5 comes within a millimetre's worth (1e-3 rad) of its limit.
  EXPECT_GE(run.q.col(5).maxCoeff(), p.limits.q_max[5] - 1e-3);
}

// The position encoders' noise (the plant's default 1e-4) is not felt: the run's weighted output error
// (tracking part of eq. 12, noise-free IMU) with it is that of the run without it to within a tenth of
// what the filter tuned to the encoders (measurement_noise_q = 1e-4) let through, 3e-4 on this weak
// signal (the battery's f_z doublet, 1 m/s^2, 1 s, whose whole error is 6.8e-4; docs/gap.md, "The
// estimator's share").
TEST(ClosedLoop, EncoderNoiseIsNotFeltOnAWeakSignal) {
  constexpr double kFeltNoiseBound = 3e-5;  // weighted output error the encoder noise may add
  const CmsParameters p = DefaultParameters();
  const Recording reference = BatterySignal("f_z_doublet_A1_D1.h5", p.sample_time);
  ASSERT_GT(reference.size(), 0);
  const auto felt_error = [&](double position_noise, double filter_position_noise) {
    ClosedLoopOptions options;
    options.cycle.alternative.parallel = false;  // differences of 1e-5: independent of the machine's load
    options.kalman.measurement_noise_q.setConstant(filter_position_noise);
    options.plant.kind = PlantKind::kIdeal;
    options.plant.imu_force_noise = options.plant.imu_rate_noise = 0.0;
    options.plant.position_noise = position_noise;
    ClosedLoopSummary summary;
    const Trajectory run = RunClosedLoop(p, reference, options, &summary);
    EXPECT_LE(summary.max_limit_violation, kLimitTolerance);
    EXPECT_EQ(summary.rti.fallbacks, 0);
    return MeanOutputCost(p, run, OutputSource::kMeasured);
  };
  const double encoder_noise = PlantOptions().position_noise;
  const double filter_default = KalmanOptions().measurement_noise_q(0);
  const double without = felt_error(0.0, filter_default);
  const double with = felt_error(encoder_noise, filter_default);
  const double with_encoder_tuned_filter = felt_error(encoder_noise, encoder_noise);
  std::printf("felt error: without encoder noise %.4g, with %.4g, with the filter at the encoders' noise %.4g\n",
              without, with, with_encoder_tuned_filter);
  EXPECT_LE(std::abs(with - without), kFeltNoiseBound);
  // The bound tells the tunings apart: a filter that trusts the encoders passes their noise on.
  EXPECT_GT(with_encoder_tuned_filter - without, 3.0 * kFeltNoiseBound);
}

// A preset reaches the options RunClosedLoop uses (its own rti and kalman, which it takes over the
// cycle's), and leaves the closed loop's tight filter prior alone.
TEST(ClosedLoop, ApplyPresetSetsTheOptionsTheRunUses) {
  CmsParameters p = DefaultParameters();
  ClosedLoopOptions options;
  ASSERT_EQ(options.rti.feedback_phase, FeedbackPhase::kPredictor);
  ApplyPreset("paper", &p, &options);
  EXPECT_EQ(options.rti.feedback_phase, FeedbackPhase::kQp);  // rti.advanced_step = 0
  EXPECT_EQ(options.cycle.rti.feedback_phase, FeedbackPhase::kQp);
  EXPECT_EQ(p.horizon, 60);
  EXPECT_EQ(options.kalman.initial_std_q, ClosedLoopOptions::TightPrior().initial_std_q);
  EXPECT_FALSE(options.cycle.alternative.enabled);
  ApplyPreset("default", &p, &options);
  EXPECT_EQ(options.rti.feedback_phase, FeedbackPhase::kPredictor);
  EXPECT_EQ(p.horizon, 156);
  EXPECT_EQ(p.fine_stages, 48);
  EXPECT_EQ(p.coarse_stages, 60);
  EXPECT_NEAR(p.horizon_time(), 8.64, 1e-12);
  EXPECT_DOUBLE_EQ(p.levenberg_marquardt, 0.3);
  EXPECT_TRUE(options.cycle.alternative.enabled);
  EXPECT_TRUE(options.cycle.alternative.parallel);
  EXPECT_EQ(options.cycle.alternative.confirmations, 1);
  EXPECT_DOUBLE_EQ(options.cycle.alternative.levenberg_marquardt, 0.01);
  ApplyPreset("two_plans", &p, &options);  // the default's keys
  EXPECT_EQ(p.horizon, 156);
  EXPECT_TRUE(options.cycle.alternative.enabled);
  EXPECT_TRUE(options.cycle.alternative.parallel);
  EXPECT_EQ(options.cycle.alternative.confirmations, 1);
  ApplyPreset("one_plan", &p, &options);
  EXPECT_EQ(p.horizon, 92);
  EXPECT_EQ(p.fine_stages, 16);
  EXPECT_NEAR(p.horizon_time(), 4.8, 1e-12);
  EXPECT_FALSE(options.cycle.alternative.enabled);
  ApplyPreset("one_plan48", &p, &options);  // one plan on 4.8 s
  EXPECT_EQ(p.horizon, 116);
  EXPECT_EQ(p.fine_stages, 48);
  EXPECT_EQ(p.coarse_stages, 20);
  EXPECT_NEAR(p.horizon_time(), 4.8, 1e-12);
  EXPECT_FALSE(options.cycle.alternative.enabled);  // every preset sets it
  ApplyPreset("default", &p, &options);  // the built-in values
  const CmsParameters built_in = DefaultParameters();
  const AlternativePlanOptions built_in_plans;
  EXPECT_EQ(p.horizon, built_in.horizon);
  EXPECT_EQ(p.fine_stages, built_in.fine_stages);
  EXPECT_EQ(p.coarse_stages, built_in.coarse_stages);
  EXPECT_EQ(p.levenberg_marquardt, built_in.levenberg_marquardt);
  EXPECT_EQ(p.tightening_alpha, built_in.tightening_alpha);
  EXPECT_EQ(options.cycle.alternative.enabled, built_in_plans.enabled);
  EXPECT_EQ(options.cycle.alternative.parallel, built_in_plans.parallel);
  EXPECT_EQ(options.cycle.alternative.confirmations, built_in_plans.confirmations);
  EXPECT_EQ(options.cycle.alternative.levenberg_marquardt, built_in_plans.levenberg_marquardt);
  EXPECT_THROW(ApplyPreset("nonesuch", &p, &options), InputError);
}

TEST(ClosedLoop, WarmStartTracksTheOfflinePlan) {
  // Scripted maneuver: start on the offline solution and track its states instead of x_neutral. The
  // washout weights of Table III (0.03-0.2, W = w^2 / N) barely constrain the axes, so a user who
  // replays a plan raises the state weights; the offline plan is optimal for the paper's weights.
  const CmsParameters p = DefaultParameters();
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 10.0);
  const Trajectory offline = ToTrajectory(SolveOffline(p, reference, OfflineOptions()));
  CmsParameters replay = p;
  replay.w_q.head<7>().setConstant(3.0);
  replay.w_v.head<7>().setConstant(1.0);
  ClosedLoopOptions options;
  options.plant = Noiseless(PlantKind::kIdeal);
  options.warm_start = &offline;
  options.track_warm_start_states = true;
  ClosedLoopSummary summary;
  const Trajectory tracked = RunClosedLoop(replay, reference, options, &summary);
  EXPECT_LE(summary.max_limit_violation, kLimitTolerance);
  options.track_warm_start_states = false;
  const Trajectory washout = RunClosedLoop(replay, reference, options);
  const Trajectory plan = SamplePlanAtSampleTime(p, offline, tracked.y_reference);
  const auto deviation = [&](const Trajectory& t) {  // RMS over time of |q - q_plan|
    double sum = 0.0;
    for (int i = 0; i < plan.q.rows(); ++i) sum += (t.q.row(i) - plan.q.row(i)).squaredNorm();
    return std::sqrt(sum / plan.q.rows());
  };
  RecordProperty("deviation_tracked", std::to_string(deviation(tracked)));
  RecordProperty("deviation_washout", std::to_string(deviation(washout)));
  // Following the plan: a few centimetres / centiradians, and far closer than washing out to x_neut.
  constexpr double kPlanFollowingTolerance = 0.05;
  EXPECT_LT(deviation(tracked), kPlanFollowingTolerance);
  EXPECT_LT(deviation(tracked), 0.5 * deviation(washout));
  // ... while reproducing the reference about as well as the plan (paper weights, same t_s grid).
  EXPECT_LT(MeanStageCost(p, tracked, p.x_neutral()), 1.2 * MeanStageCost(p, plan, p.x_neutral()));
  // A warm start of another stage length is rejected.
  Trajectory wrong = offline;
  wrong.stage_time *= 2;
  options.warm_start = &wrong;
  EXPECT_THROW(RunClosedLoop(p, reference, options), InputError);
}

TEST(ClosedLoop, SensorNoiseCostsLittle) {
  // With the default sensor and IMU noise, the Kalman filter keeps the closed loop close to the
  // noiseless one.
  const CmsParameters p = DefaultParameters();
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 15.0);
  ClosedLoopOptions options;
  options.plant = Noiseless(PlantKind::kIdeal);
  const double noiseless = MeanStageCost(p, RunClosedLoop(p, reference, options), p.x_neutral());
  options.plant = PlantOptions();
  ClosedLoopSummary summary;
  const double noisy = MeanStageCost(p, RunClosedLoop(p, reference, options, &summary), p.x_neutral());
  EXPECT_LE(summary.max_limit_violation, kLimitTolerance);
  EXPECT_LT(noisy, 1.5 * noiseless) << "noisy " << noisy << " noiseless " << noiseless;
}

TEST(ClosedLoop, AugmentedModelBeatsPlainModelOnAnFyDoubletWithVibration) {
  const CmsParameters p = DefaultParameters();
  SyntheticSignalOptions signal;
  signal.shape = SignalShape::kDoublet;
  signal.channel = SignalChannel::kFy;
  signal.amplitude = 4.0;
  signal.duration = 1.0;
  signal.tail = 3.0;
  const Recording reference = MakeSyntheticSignal(signal);
  std::array<double, 2> rms{};
  for (int model = 0; model < 2; ++model) {
    ClosedLoopOptions options;
    options.model = model == 0 ? ControllerModel::kSm : ControllerModel::kAm;
    options.plant = Noiseless(PlantKind::kVibration);
    ClosedLoopSummary summary;
    const Trajectory run = RunClosedLoop(p, reference, options, &summary);
    EXPECT_LE(summary.max_limit_violation, kLimitTolerance);
    // f_y measured, shifted back by the identified 72 ms (paper Sec. VII).
    rms[model] = Rms(run.y_measured, run.y_reference, 1, 6);
  }
  RecordProperty("rms_sm", std::to_string(rms[0]));
  RecordProperty("rms_am", std::to_string(rms[1]));
  // The paper measured a factor 2.2 on the real robot; require a clear improvement.
  EXPECT_LT(rms[1], rms[0] / 1.3) << "SM " << rms[0] << " AM " << rms[1];
}

TEST(ClosedLoop, InjectedFaultsTakeTheFallbackPathAndKeepTheLimits) {
  const CmsParameters p = DefaultParameters();
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 6.0);
  ClosedLoopOptions options;
  // One plan: with two, the second plan's accepted QP stands in for a refused one (tests/online/
  // two_plans_test.cc).
  options.cycle.alternative.enabled = false;
  // Two failures in a row (one fewer than the supervisor's fault threshold), one alone, a NaN solution.
  options.faults = {{FaultKind::kQpFailure, 100, 2},
                    {FaultKind::kQpFailure, 200, 1},
                    {FaultKind::kNonFiniteSolution, 300, 1}};
  ClosedLoopSummary with_faults, clean;
  const Trajectory run = RunClosedLoop(p, reference, options, &with_faults);
  options.faults.clear();
  const Trajectory clean_run = RunClosedLoop(p, reference, options, &clean);
  EXPECT_EQ(with_faults.rti.fallbacks, 4);
  EXPECT_EQ(with_faults.final_state, SupervisorState::kCueing);
  EXPECT_EQ(clean.rti.fallbacks, 0);
  EXPECT_LE(with_faults.max_limit_violation, kLimitTolerance);
  EXPECT_TRUE(run.q.allFinite() && run.u.allFinite());
  EXPECT_EQ(run.status, "completed_with_fallbacks");
  // Recovered: a few missed solves barely change the tracking.
  const double cost_faults = MeanStageCost(p, run, p.x_neutral());
  const double cost_clean = MeanStageCost(p, clean_run, p.x_neutral());
  EXPECT_LT(cost_faults, 1.05 * cost_clean);
}

TEST(ClosedLoop, RowsSatisfyTheOneStepDynamics) {
  // docs/formats.md: consecutive rows of a closed-loop run satisfy q+ = q + t_s v + t_s^2 u, v+ = v + t_s u.
  const CmsParameters p = DefaultParameters();
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 3.0);
  ClosedLoopOptions options;
  const Trajectory run = RunClosedLoop(p, reference, options);
  const double ts = p.sample_time;
  for (int i = 0; i + 1 < run.q.rows(); ++i) {
    const Eigen::RowVectorXd q_next = run.q.row(i) + ts * run.v.row(i) + ts * ts * run.u.row(i);
    const Eigen::RowVectorXd v_next = run.v.row(i) + ts * run.u.row(i);
    ASSERT_LT((q_next - run.q.row(i + 1)).norm(), 1e-12) << "row " << i;
    ASSERT_LT((v_next - run.v.row(i + 1)).norm(), 1e-10) << "row " << i;
  }
  EXPECT_EQ(run.timing_preparation.size(), run.time.size());
  EXPECT_EQ(run.y_measured.rows(), run.time.size());
}

// With a cycle period the cycles follow the steady clock, as live: the run takes at least its samples'
// time and, with one plan (nothing on another thread), gives the same motion to the last bit.
TEST(ClosedLoop, ACyclePeriodPacesTheRunAndLeavesOnePlansMotionAlone) {
  const CmsParameters p = DefaultParameters();
  const Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 0.6);
  ClosedLoopOptions options;
  const Trajectory back_to_back = RunClosedLoop(p, reference, options);
  options.cycle_period_s = p.sample_time;
  const auto start = std::chrono::steady_clock::now();
  const Trajectory paced = RunClosedLoop(p, reference, options);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(wall, (reference.size() - 1) * p.sample_time);
  EXPECT_EQ(paced.q, back_to_back.q);
  EXPECT_EQ(paced.u, back_to_back.u);
  options.cycle_period_s = -0.012;
  EXPECT_THROW(RunClosedLoop(p, reference, options), InputError);
  options.cycle_period_s = std::numeric_limits<double>::infinity();
  EXPECT_THROW(RunClosedLoop(p, reference, options), InputError);
}

TEST(ClosedLoop, RejectsAReferenceAtAnotherSampleTime) {
  const CmsParameters p = DefaultParameters();
  Recording reference = FirstSeconds(LoadBundledRecording(p.sample_time), 1.0);
  reference.sample_time = 0.01;
  EXPECT_THROW(RunClosedLoop(p, reference, ClosedLoopOptions()), InputError);
}

using CliResult = testing::CommandResult;

CliResult RunCli(const std::string& args) {
  return testing::RunProgram(CMS_ONLINE_BIN, "--progress=false " + args);
}

TEST(CmsOnlineCli, RunsAndWritesATrajectoryWithMeasurementsAndTiming) {
  const std::string signal = ::testing::TempDir() + std::to_string(::getpid()) + "_cms_online_cli_signal.h5";
  const std::string out = ::testing::TempDir() + std::to_string(::getpid()) + "_cms_online_cli_run.h5";
  SyntheticSignalOptions s;
  s.channel = SignalChannel::kFx;
  s.lead_in = 0.5;
  s.tail = 1.0;
  WriteRecording(MakeSyntheticSignal(s), signal);
  const CliResult r = RunCli("--reference=" + signal + " --out=" + out + " --model=am --plant=vibration");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("| f_x |"), std::string::npos) << r.output;
  const Trajectory run = ReadTrajectory(out);
  EXPECT_EQ(run.model, "AM");
  EXPECT_EQ(run.y_measured.rows(), run.time.size());
  EXPECT_EQ(run.timing_feedback.size(), run.time.size());
  std::remove(signal.c_str());
  std::remove(out.c_str());
}

TEST(CmsOnlineCli, BadInputExitsTwo) {
  const std::string out = ::testing::TempDir() + std::to_string(::getpid()) + "_cms_online_cli_bad.h5";
  CliResult r = RunCli("--reference=/nonexistent.h5 --out=" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("/nonexistent.h5"), std::string::npos) << r.output;
  r = RunCli("--model=xm --out=" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("xm"), std::string::npos) << r.output;
  r = RunCli("--plant=wobbly --out=" + out);
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli("");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace cms
