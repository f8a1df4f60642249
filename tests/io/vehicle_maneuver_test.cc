// The double lane change from the single-track vehicle model (io/vehicle_maneuver.h): at rest before
// and after, the driver keeps the path, the first turn is to the left, and the peaks are those of a car.
#include "io/vehicle_maneuver.h"

#include <gtest/gtest.h>

#include <cmath>

#include "io/errors.h"

namespace cms {
namespace {

// Straight driving at constant speed is the reference's rest value (f0, 0) to rounding.
constexpr double kRestTolerance = 1e-9;

TEST(DoubleLaneChange, IsACarsLaneChange) {
  const DoubleLaneChangeOptions o;  // 80 km/h, 3.5 m
  const Recording r = MakeDoubleLaneChange(o);
  ASSERT_GT(r.size(), 100);
  EXPECT_DOUBLE_EQ(r.sample_time, o.sample_time);
  // At rest in the lead-in and at the end.
  for (const Eigen::Index i : {Eigen::Index{0}, static_cast<Eigen::Index>(o.lead_in / o.sample_time) - 1}) {
    EXPECT_NEAR(r.specific_force(i, 2), -9.81, kRestTolerance) << i;
    EXPECT_NEAR(r.specific_force.row(i).head<2>().norm(), 0.0, kRestTolerance) << i;
    EXPECT_NEAR(r.angular_velocity.row(i).norm(), 0.0, kRestTolerance) << i;
  }
  const Eigen::Index last = r.size() - 1;
  EXPECT_LT(r.specific_force.row(last).head<2>().norm(), 0.1);
  EXPECT_LT(r.angular_velocity.row(last).norm(), 0.02);
  // The driver keeps the path; the peaks of a car in an ISO 3888-1 lane change at 80 km/h.
  EXPECT_LT(r.numeric_attributes.at("max_path_error"), 0.5);
  const double a_max = r.numeric_attributes.at("max_lateral_acceleration");
  EXPECT_GT(a_max, 2.0);
  EXPECT_LT(a_max, 8.0);
  EXPECT_LT(r.numeric_attributes.at("max_yaw_rate"), 0.5);
  // The first turn is to the left: yaw rate up (Z up), the specific force to the right (f = g - r'').
  Eigen::Index first = 0;
  while (first < r.size() && std::abs(r.angular_velocity(first, 2)) < 0.02) ++first;
  ASSERT_LT(first, r.size());
  EXPECT_GT(r.angular_velocity(first, 2), 0.0);
  EXPECT_LT(r.specific_force(first + 10, 1), 0.0);
}

TEST(DoubleLaneChange, RejectsABadSpeed) {
  DoubleLaneChangeOptions o;
  o.speed_kmh = 0.0;
  EXPECT_THROW(MakeDoubleLaneChange(o), InputError);
}

}  // namespace
}  // namespace cms
