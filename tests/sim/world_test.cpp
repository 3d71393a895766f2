#include "safeform/sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "safeform/core/error.hpp"

namespace safeform::sim {
namespace {

geometry::Polygon unit_square() {
  return geometry::Polygon({{0, 0}, {1, 0}, {1, 1}, {0, 1}});
}

TEST(MovingObstacle, ConstantVelocity) {
  const MovingObstacle o(unit_square(), ConstantVelocity{Vec2(0.1, -0.2)});
  EXPECT_TRUE(o.offset_m(10.0).isApprox(Vec2(1.0, -2.0)));
  EXPECT_TRUE(o.shape_at(10.0).vertices()[0].isApprox(Vec2(1.0, -2.0)));
  EXPECT_FALSE(o.is_static());
  EXPECT_TRUE(MovingObstacle(unit_square(), Fixed{}).is_static());
}

TEST(MovingObstacle, WaypointLoopAroundASquare) {
  // A 1 m square loop at 0.5 m/s: 8 s per lap.
  const MovingObstacle o(unit_square(), WaypointLoop{{{2, 2}, {3, 2}, {3, 3}, {2, 3}}, 0.5});
  EXPECT_TRUE(o.offset_m(0.0).isZero());
  EXPECT_TRUE(o.offset_m(1.0).isApprox(Vec2(0.5, 0.0)));
  EXPECT_TRUE(o.offset_m(3.0).isApprox(Vec2(1.0, 0.5)));
  EXPECT_TRUE(o.offset_m(7.0).isApprox(Vec2(0.0, 0.5)));
  EXPECT_NEAR((o.offset_m(8.0) - Vec2::Zero()).norm(), 0.0, 1e-12);
  EXPECT_TRUE(o.velocity_mps(3.0).isApprox(Vec2(0.0, 0.5)));
  EXPECT_TRUE(o.velocity_mps(5.0).isApprox(Vec2(-0.5, 0.0)));
}

TEST(MovingObstacle, OscillationAndVelocityMatchFiniteDifferences) {
  const MovingObstacle wave(unit_square(), Oscillation{Vec2(0, 2), 0.3, 4.0, 0.0});
  EXPECT_TRUE(wave.offset_m(1.0).isApprox(Vec2(0.0, 0.3)));  // a quarter period, axis normalised
  const std::vector<MovingObstacle> all{
      wave, MovingObstacle(unit_square(), ConstantVelocity{Vec2(0.1, 0.05)}),
      MovingObstacle(unit_square(), WaypointLoop{{{0, 0}, {2, 0}, {2, 1}}, 0.3})};
  const double h = 1e-6;
  for (const MovingObstacle& o : all) {
    for (double t = 0.13; t < 20.0; t += 0.77) {
      const Vec2 fd = (o.offset_m(t + h) - o.offset_m(t - h)) / (2 * h);
      EXPECT_TRUE(o.velocity_mps(t).isApprox(fd, 1e-5)) << t;
    }
  }
}

TEST(MovingObstacle, RejectsInvalidMotions) {
  EXPECT_THROW(MovingObstacle(unit_square(), WaypointLoop{{{0, 0}}, 0.1}), Error);
  EXPECT_THROW(MovingObstacle(unit_square(), WaypointLoop{{{0, 0}, {0, 0}}, 0.1}), Error);
  EXPECT_THROW(MovingObstacle(unit_square(), WaypointLoop{{{0, 0}, {1, 0}}, 0.0}), Error);
  EXPECT_THROW(MovingObstacle(unit_square(), Oscillation{Vec2::Zero(), 0.1, 1.0, 0.0}), Error);
  EXPECT_THROW(MovingObstacle(unit_square(), Oscillation{Vec2::UnitX(), 0.1, 0.0, 0.0}), Error);
}

TEST(Dynamics, SingleIntegratorIsExact) {
  Pose2 pose{.position_m = Vec2(1, 2), .heading_rad = 0.3};
  const Vec2 moved = advance(Dynamics::SingleIntegrator, {}, 0.1, Vec2(0.2, -0.1), pose);
  EXPECT_TRUE(pose.position_m.isApprox(Vec2(1.02, 1.99)));
  EXPECT_EQ(moved, Vec2(0.2, -0.1));
  EXPECT_DOUBLE_EQ(pose.heading_rad, 0.3);
}

TEST(Dynamics, UnicycleDrivesStraightAndClipsWheels) {
  const UnicycleParams params;
  Pose2 pose;
  advance(Dynamics::Unicycle, params, 0.1, Vec2(0.1, 0.0), pose);
  EXPECT_TRUE(pose.position_m.isApprox(Vec2(0.01, 0.0)));
  EXPECT_NEAR(pose.heading_rad, 0.0, 1e-15);
  // 1 m/s forward asks 62.5 rad/s per wheel: clipped to 12.5 rad/s, i.e. 0.2 m/s.
  Pose2 fast;
  const Vec2 moved = advance(Dynamics::Unicycle, params, 0.1, Vec2(1.0, 0.0), fast);
  EXPECT_NEAR(fast.position_m.x(), 0.02, 1e-12);
  EXPECT_NEAR(moved.x(), 0.2, 1e-12);
}

TEST(Dynamics, UnicycleArcMatchesFineEulerIntegration) {
  const UnicycleParams params;
  Pose2 exact{.position_m = Vec2(0.3, -0.2), .heading_rad = 0.7};
  Pose2 euler = exact;
  const Vec2 command(0.05, 0.12);
  // Hold the (v, ω) that the command maps to at the start pose.
  const double c = std::cos(exact.heading_rad);
  const double s = std::sin(exact.heading_rad);
  const double v = c * command.x() + s * command.y();
  const double omega = (-s * command.x() + c * command.y()) / params.projection_distance_m;
  advance(Dynamics::Unicycle, params, 0.1, command, exact);
  const int substeps = 100000;
  for (int k = 0; k < substeps; ++k) {
    euler.position_m +=
        (0.1 / substeps) * v * Vec2(std::cos(euler.heading_rad), std::sin(euler.heading_rad));
    euler.heading_rad += (0.1 / substeps) * omega;
  }
  EXPECT_NEAR((exact.position_m - euler.position_m).norm(), 0.0, 1e-7);
  EXPECT_NEAR(exact.heading_rad, euler.heading_rad, 1e-12);
  // The controlled point of a unicycle is ℓ ahead of the axle.
  EXPECT_TRUE(controlled_point(Dynamics::Unicycle, params,
                               Pose2{.position_m = Vec2(1, 1), .heading_rad = std::numbers::pi / 2})
                  .isApprox(Vec2(1.0, 1.05)));
}

}  // namespace
}  // namespace safeform::sim
