// RepeatRecording (experiments/offline/long_reference.h), the long reference of the offline
// benchmark: butt joints repeat the samples exactly; a crossfade removes the step at the seams.
#include "experiments/offline/long_reference.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "io/imu_import.h"

namespace cms {
namespace {

// A short recording whose end and start differ by a step: f_x ramps from 0 to 1 m/s^2, the other
// channels are constant.
Recording Ramp(int n) {
  Recording r;
  r.sample_time = 0.012;
  r.time.resize(n);
  r.specific_force.resize(n, 3);
  r.angular_velocity.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    r.time[i] = i * r.sample_time;
    r.specific_force.row(i) << static_cast<double>(i) / (n - 1), 0.0, -9.81;
    r.angular_velocity.row(i) << 0.0, 0.0, 0.1;
  }
  return r;
}

// Largest change of any channel between consecutive samples.
double LargestStep(const Recording& r) {
  double worst = 0.0;
  for (Eigen::Index i = 1; i < r.size(); ++i) {
    worst = std::max(worst, (r.Output(i) - r.Output(i - 1)).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(OfflineLongReferenceTest, ButtJointsRepeatTheSamples) {
  const Recording one = Ramp(100);
  const Recording r = RepeatRecording(one, 3.0, 0.0);
  ASSERT_EQ(r.size(), 251);  // round(3 / 0.012) + 1
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    EXPECT_DOUBLE_EQ(r.time[i], i * 0.012);
    EXPECT_EQ(r.Output(i), one.Output(i % 100)) << i;
  }
  EXPECT_NEAR(LargestStep(r), 1.0, 1e-12);  // the seam
}

TEST(OfflineLongReferenceTest, CrossfadeIsContinuousAndReturnsToTheRecording) {
  const Recording one = Ramp(100);
  const int overlap = 25;  // 0.3 s
  const Recording r = RepeatRecording(one, 3.0, overlap * 0.012);
  const int period = 100 - overlap;
  ASSERT_EQ(r.size(), 251);
  EXPECT_DOUBLE_EQ(r.numeric_attributes.at("crossfade"), overlap * 0.012);
  // The first copy is untouched; the fade starts where the first copy would continue and ends on
  // the next copy's own samples.
  for (int i = 0; i < period; ++i) EXPECT_EQ(r.Output(i), one.Output(i));
  EXPECT_EQ(r.Output(period), one.Output(period));
  for (int j = overlap; j < period; ++j) EXPECT_EQ(r.Output(period + j), one.Output(j));
  // Raised cosine over 25 samples: steps at most (pi / 2) / 25 of the 1 m/s^2 difference plus the
  // ramp's own slope, far below the butt joint's step.
  EXPECT_LT(LargestStep(r), 0.08);
  // Channels that agree at the seam are not disturbed.
  for (Eigen::Index i = 0; i < r.size(); ++i) EXPECT_DOUBLE_EQ(r.angular_velocity(i, 2), 0.1);
}

TEST(OfflineLongReferenceTest, BundledRecordingJoinedWithoutASeamStep) {
  // The bundled city drive ends braking at f_x = +3.0 m/s^2 and starts at -0.86 m/s^2: butt joints
  // step by 3.86 m/s^2; the default 1 s crossfade keeps every step within the drive's own largest.
  const Recording one = LoadBundledRecording();
  const double own = LargestStep(one);
  EXPECT_GT(LargestStep(RepeatRecording(one, 332.0, 0.0)), 3.5);
  EXPECT_LE(LargestStep(RepeatRecording(one, 332.0, 1.0)), own);
}

TEST(OfflineLongReferenceTest, NoSeamWithinTheRecordingsOwnLength) {
  // The benchmark's "60 s" case is the bundled recording itself: no crossfade reaches into it.
  const Recording one = Ramp(100);
  const Recording r = RepeatRecording(one, 99 * 0.012, 0.3);
  ASSERT_EQ(r.size(), 100);
  for (Eigen::Index i = 0; i < r.size(); ++i) EXPECT_EQ(r.Output(i), one.Output(i)) << i;
  EXPECT_EQ(r.numeric_attributes.at("crossfade"), 0.0);
}

TEST(OfflineLongReferenceTest, RejectsBadArguments) {
  const Recording one = Ramp(100);
  EXPECT_THROW(RepeatRecording(one, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(RepeatRecording(one, 3.0, -0.1), std::invalid_argument);
  EXPECT_THROW(RepeatRecording(one, 3.0, 0.6), std::invalid_argument);  // half of 100 samples
}

}  // namespace
}  // namespace cms
