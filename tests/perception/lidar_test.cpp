// The simulated lidar against brute-force ray casting (no culling), known answers, and the
// statistics of its noise and dropouts.
#include "safeform/perception/lidar.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>

#include "safeform/core/error.hpp"
#include "support/random_problems.hpp"

namespace safeform::perception {
namespace {

const geometry::Polygon kWall({{1.0, -2.0}, {1.2, -2.0}, {1.2, 2.0}, {1.0, 2.0}});

TEST(Lidar, KnownRangesToAWall) {
  LidarParams params;
  params.range_noise_m = 0.0;
  const Lidar lidar(params);
  Rng rng(1);
  Scan scan;
  lidar.scan(Pose2{Vec2::Zero(), 0.0}, std::span(&kWall, 1), {}, rng, scan);
  ASSERT_EQ(scan.ranges_m.size(), 360U);
  // Full circle: beam 0 points backwards (−π), beam 180 straight ahead.
  EXPECT_NEAR(scan.ranges_m[180], 1.0, 1e-12);
  EXPECT_NEAR(scan.ranges_m[180 + 30], 1.0 / std::cos(30.0 * std::numbers::pi / 180.0), 1e-9);
  EXPECT_FALSE(scan.hit(0));         // behind: nothing
  EXPECT_FALSE(scan.hit(180 + 60));  // 2 m away along that beam: beyond the 1.5 m range
  EXPECT_NEAR(scan.point_m(180).x(), 1.0, 1e-12);
}

TEST(Lidar, MatchesBruteForceRayCastingWithCulling) {
  Rng rng(2);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<geometry::Polygon> polygons;
    while (polygons.size() < 4) {
      try {
        polygons.emplace_back(test::random_star_polygon(
            rng, static_cast<int>(rng.uniform_int(3, 8)),
            Vec2(rng.uniform(-2, 2), rng.uniform(-2, 2)), rng.uniform(0.1, 0.6)));
      } catch (const Error&) {
        // degenerate ring; draw again
      }
    }
    std::vector<geometry::Disc> discs;
    for (int d = 0; d < 5; ++d) {
      discs.push_back({Vec2(rng.uniform(-2, 2), rng.uniform(-2, 2)), rng.uniform(0.03, 0.1)});
    }
    LidarParams params;
    params.range_noise_m = 0.0;
    params.beams = static_cast<int>(rng.uniform_int(8, 400));
    params.field_of_view_rad = trial % 2 == 0 ? 2.0 * std::numbers::pi : rng.uniform(0.5, 6.0);
    params.max_range_m = rng.uniform(0.5, 3.0);
    params.mount_offset_m = Vec2(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
    params.mount_yaw_rad = rng.uniform(-3, 3);
    const Lidar lidar(params);
    const Pose2 body{Vec2(rng.uniform(-2, 2), rng.uniform(-2, 2)), rng.uniform(-3, 3)};
    Rng noise(3);
    Scan scan;
    lidar.scan(body, polygons, discs, noise, scan);
    for (std::size_t k = 0; k < scan.ranges_m.size(); ++k) {
      const auto hit = geometry::cast_ray(scan.sensor_pose.position_m, scan.direction(k),
                                          params.max_range_m, polygons, discs);
      if (hit) {
        ASSERT_TRUE(scan.hit(k)) << "trial " << trial << " beam " << k;
        EXPECT_NEAR(scan.ranges_m[k], hit->distance_m, 1e-9) << "trial " << trial;
      } else {
        EXPECT_FALSE(scan.hit(k)) << "trial " << trial << " beam " << k;
      }
    }
  }
}

TEST(Lidar, BeamsSpanTheFieldOfViewAboutTheMountedHeading) {
  LidarParams params;
  params.beams = 4;
  params.field_of_view_rad = std::numbers::pi / 2;
  params.mount_offset_m = Vec2(0.1, 0.0);
  params.mount_yaw_rad = std::numbers::pi / 2;
  const Lidar lidar(params);
  Rng rng(4);
  Scan scan;
  lidar.scan(Pose2{Vec2(1.0, 1.0), std::numbers::pi / 2}, {}, {}, rng, scan);
  EXPECT_NEAR(scan.sensor_pose.position_m.x(), 1.0, 1e-12);
  EXPECT_NEAR(scan.sensor_pose.position_m.y(), 1.1, 1e-12);
  EXPECT_NEAR(scan.sensor_pose.heading_rad, std::numbers::pi, 1e-12);
  // Beams at −3π/16, −π/16, π/16, 3π/16 about the sensor heading.
  EXPECT_NEAR(scan.first_angle_rad, -3.0 * std::numbers::pi / 16, 1e-12);
  EXPECT_NEAR(scan.angle_step_rad, std::numbers::pi / 8, 1e-12);
}

TEST(Lidar, NoiseAndDropoutsHaveTheirStatistics) {
  LidarParams params;
  params.range_noise_m = 0.01;
  params.dropout_probability = 0.3;
  const Lidar lidar(params);
  Rng rng(5);
  Scan scan;
  double sum = 0.0;
  double sum_squares = 0.0;
  int returns = 0;
  int dropped = 0;
  for (int s = 0; s < 200; ++s) {
    lidar.scan(Pose2{Vec2::Zero(), 0.0}, std::span(&kWall, 1), {}, rng, scan);
    const double r = scan.ranges_m[180];
    if (!scan.hit(180)) {
      ++dropped;
      continue;
    }
    sum += r - 1.0;
    sum_squares += (r - 1.0) * (r - 1.0);
    ++returns;
  }
  const double mean = sum / returns;
  const double stddev = std::sqrt(sum_squares / returns - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.003);
  EXPECT_NEAR(stddev, 0.01, 0.002);
  EXPECT_NEAR(dropped / 200.0, 0.3, 0.08);
  // Same seed, same scan.
  Rng a(9);
  Rng b(9);
  Scan sa;
  Scan sb;
  lidar.scan(Pose2{Vec2::Zero(), 0.3}, std::span(&kWall, 1), {}, a, sa);
  lidar.scan(Pose2{Vec2::Zero(), 0.3}, std::span(&kWall, 1), {}, b, sb);
  EXPECT_EQ(sa.ranges_m, sb.ranges_m);
}

TEST(Lidar, RejectsInvalidParameters) {
  LidarParams params;
  params.beams = 0;
  EXPECT_THROW(Lidar{params}, Error);
  params = LidarParams{};
  params.dropout_probability = 1.0;
  EXPECT_THROW(Lidar{params}, Error);
  params = LidarParams{};
  params.field_of_view_rad = 7.0;
  EXPECT_THROW(Lidar{params}, Error);
  params = LidarParams{};
  params.range_noise_m = -0.1;
  EXPECT_THROW(Lidar{params}, Error);
}

}  // namespace
}  // namespace safeform::perception
