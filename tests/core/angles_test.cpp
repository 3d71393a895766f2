#include "safeform/core/angles.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "safeform/core/random.hpp"

namespace safeform {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_angle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(wrap_angle(3.0 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(2.0 * kPi + 0.5), 0.5, 1e-12);
  EXPECT_NEAR(wrap_angle(-2.0 * kPi - 0.5), -0.5, 1e-12);
  for (double a = -20.0; a < 20.0; a += 0.37) {
    const double w = wrap_angle(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::remainder(a - w, 2.0 * kPi), 0.0, 1e-9);
  }
}

// Against std::atan2 on a fine sweep of directions and on random points over many scales: within
// the documented bound everywhere, and that bound not loose by more than a factor 4.
TEST(ApproximateAtan2, StaysWithinItsBoundOfTheExactAngle) {
  double worst = 0.0;
  for (int k = 0; k <= 400000; ++k) {
    const double a = -kPi + 2.0 * kPi * k / 400000.0;
    worst = std::max(worst, std::abs(approximate_atan2(std::sin(a), std::cos(a)) -
                                     std::atan2(std::sin(a), std::cos(a))));
  }
  Rng rng(5);
  for (int k = 0; k < 100000; ++k) {
    const double scale = std::pow(10.0, rng.uniform(-6.0, 6.0));
    const double x = scale * rng.uniform(-1.0, 1.0);
    const double y = scale * rng.uniform(-1.0, 1.0);
    worst = std::max(worst, std::abs(approximate_atan2(y, x) - std::atan2(y, x)));
  }
  EXPECT_LE(worst, kApproximateAtan2ErrorRad);
  EXPECT_GE(worst, 0.25 * kApproximateAtan2ErrorRad);
  EXPECT_EQ(approximate_atan2(0.0, 0.0), 0.0);
  EXPECT_NEAR(approximate_atan2(0.0, -1.0), kPi, kApproximateAtan2ErrorRad);
  EXPECT_NEAR(approximate_atan2(-1.0, 0.0), -0.5 * kPi, kApproximateAtan2ErrorRad);
}

TEST(WrapAngle, PassesNonFiniteThrough) {
  EXPECT_TRUE(std::isnan(wrap_angle(std::nan(""))));
}

}  // namespace
}  // namespace safeform
