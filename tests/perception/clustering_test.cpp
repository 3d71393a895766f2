// Clustering, teammate removal, convex pieces (a U is not filled in), the uncertainty margin and
// confidence, and the accuracy of the estimated visible boundary (Hausdorff distance).
#include "safeform/perception/clustering.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "safeform/core/error.hpp"
#include "safeform/geometry/convex_hull.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::perception {
namespace {

Scan scan_of(std::span<const geometry::Polygon> polygons, std::span<const geometry::Disc> discs,
             const Pose2& pose, double noise_m = 0.0, double dropout = 0.0,
             std::uint64_t seed = 1) {
  LidarParams params;
  params.range_noise_m = noise_m;
  params.dropout_probability = dropout;
  params.max_range_m = 3.0;
  Rng rng(seed);
  Scan scan;
  Lidar(params).scan(pose, polygons, discs, rng, scan);
  return scan;
}

double min_signed_distance(const std::vector<geometry::Polygon>& pieces, const Vec2& p) {
  double d = std::numeric_limits<double>::infinity();
  for (const geometry::Polygon& piece : pieces) {
    d = std::min(d, geometry::signed_distance(piece, p).distance_m);
  }
  return d;
}

TEST(Clustering, SeparateObstaclesGiveSeparateClusters) {
  const std::vector<geometry::Polygon> boxes{
      geometry::Polygon({{1.0, -0.6}, {1.3, -0.6}, {1.3, -0.3}, {1.0, -0.3}}),
      geometry::Polygon({{1.0, 0.3}, {1.3, 0.3}, {1.3, 0.6}, {1.0, 0.6}})};
  const Scan scan = scan_of(boxes, {}, Pose2{Vec2::Zero(), 0.0});
  const ClusterParams params;
  const std::vector<Cluster> clusters = cluster_scan(scan, {}, 0.0, params);
  ASSERT_EQ(clusters.size(), 2U);
  for (const Cluster& cluster : clusters) {
    EXPECT_EQ(cluster.missing_beams, 0);
    EXPECT_DOUBLE_EQ(cluster_confidence(cluster), 1.0);
    // Every return is on (within 1e-9 of) its own box and covered by the cluster's pieces.
    const std::vector<geometry::Polygon> pieces =
        cluster_pieces(cluster, scan.sensor_pose.position_m, 0.0, params);
    for (const Vec2& p : cluster.points_m) EXPECT_LE(min_signed_distance(pieces, p), 1e-9);
  }
}

TEST(Clustering, RangeJumpSplitsAWallBehindAPost) {
  // A post in front of a wall: the jump in range separates them.
  const std::vector<geometry::Polygon> shapes{
      geometry::Polygon({{2.0, -1.0}, {2.2, -1.0}, {2.2, 1.0}, {2.0, 1.0}}),
      geometry::Polygon({{1.0, -0.05}, {1.1, -0.05}, {1.1, 0.05}, {1.0, 0.05}})};
  const Scan scan = scan_of(shapes, {}, Pose2{Vec2::Zero(), 0.0});
  EXPECT_EQ(cluster_scan(scan, {}, 0.0, ClusterParams{}).size(), 3U);  // wall, post, wall
}

TEST(Clustering, TeammateReturnsAreDroppedOthersStay) {
  const geometry::Polygon wall({{1.5, -1.0}, {1.7, -1.0}, {1.7, 1.0}, {1.5, 1.0}});
  const std::vector<geometry::Disc> robots{{Vec2(0.8, 0.0), 0.05}, {Vec2(0.8, 0.6), 0.05}};
  const Scan scan = scan_of(std::span(&wall, 1), robots, Pose2{Vec2::Zero(), 0.0});
  const std::vector<geometry::Disc> teammates{robots[0]};  // robots[1] is not a neighbour
  const std::vector<Cluster> clusters = cluster_scan(scan, teammates, 0.0, ClusterParams{});
  bool saw_stranger = false;
  for (const Cluster& cluster : clusters) {
    for (const Vec2& p : cluster.points_m) {
      EXPECT_GT((p - robots[0].center_m).norm(), 0.05 + 0.03);
      saw_stranger = saw_stranger || (p - robots[1].center_m).norm() < 0.06;
    }
  }
  EXPECT_TRUE(saw_stranger);
  // The wall is split where the teammate shadows it: wall, stranger, wall pieces remain.
  EXPECT_GE(clusters.size(), 3U);
}

/// The clusters with a return within 5 cm of `shape`.
std::vector<Cluster> clusters_on(const std::vector<Cluster>& clusters,
                                 const geometry::Polygon& shape) {
  std::vector<Cluster> on;
  for (const Cluster& c : clusters) {
    const bool near = std::any_of(c.points_m.begin(), c.points_m.end(), [&](const Vec2& p) {
      return std::abs(geometry::signed_distance(shape, p).distance_m) < 0.05;
    });
    if (near) on.push_back(c);
  }
  return on;
}

TEST(Clustering, ADropoutWhereTheRingIsJoinedDoesNotCutAFace) {
  // A wall west of the sensor: its returns run past the last beam into beam 0, which drops out.
  const geometry::Polygon wall({{-1.2, -0.5}, {-1.0, -0.5}, {-1.0, 0.5}, {-1.2, 0.5}});
  Scan scan = scan_of(std::span(&wall, 1), {}, Pose2{Vec2::Zero(), 0.0});
  ASSERT_TRUE(scan.full_circle());
  ASSERT_TRUE(scan.hit(0) && scan.hit(1) && scan.hit(scan.ranges_m.size() - 1));
  scan.ranges_m[0] = Scan::kNoReturn;
  const std::vector<Cluster> on = clusters_on(cluster_scan(scan, {}, 0.0, {}), wall);
  ASSERT_EQ(on.size(), 1U);  // bridged, as a dropout anywhere else is
  EXPECT_EQ(on.front().missing_beams, 1);
  EXPECT_TRUE(on.front().first_is_silhouette);
  EXPECT_TRUE(on.front().last_is_silhouette);
}

TEST(Clustering, AFaceCutByDropoutsHasNoSilhouetteAtTheCut) {
  const geometry::Polygon wall({{1.0, -0.5}, {1.2, -0.5}, {1.2, 0.5}, {1.0, 0.5}});
  Scan scan = scan_of(std::span(&wall, 1), {}, Pose2{Vec2::Zero(), 0.0});
  const std::size_t east = scan.ranges_m.size() / 2;  // the beam along +x
  ASSERT_TRUE(scan.hit(east - 1) && scan.hit(east + 2));
  scan.ranges_m[east] = scan.ranges_m[east + 1] = Scan::kNoReturn;  // wider than max_gap_beams
  const std::vector<Cluster> clusters = cluster_scan(scan, {}, 0.0, {});
  ASSERT_EQ(clusters.size(), 2U);
  const Cluster& south =
      clusters[0].beams.front() < clusters[1].beams.front() ? clusters[0] : clusters[1];
  const Cluster& north = &south == &clusters[0] ? clusters[1] : clusters[0];
  EXPECT_TRUE(south.first_is_silhouette);  // the wall's own ends
  EXPECT_TRUE(north.last_is_silhouette);
  EXPECT_FALSE(south.last_is_silhouette);  // the cut: the same face resumes past it
  EXPECT_FALSE(north.first_is_silhouette);
}

TEST(Clustering, AFaceMetAtAGrazingAngleHasNoSilhouetteWhereARangeJumpCutsIt) {
  // A long thin wall along y = 0.2 from x = 0.3: toward its far end the beams meet it ever more
  // obliquely, and the range steps between them outgrow the jump threshold (from 10°, where the
  // range is 1.15 m).
  const geometry::Polygon wall({{0.3, 0.2}, {3.5, 0.2}, {3.5, 0.25}, {0.3, 0.25}});
  const Scan scan = scan_of(std::span(&wall, 1), {}, Pose2{Vec2::Zero(), 0.0});
  const std::vector<Cluster> on = clusters_on(cluster_scan(scan, {}, 0.0, {}), wall);
  ASSERT_EQ(on.size(), 1U);  // (past the cut, each return stands alone: too few for a cluster)
  const Cluster& c = on.front();
  // Scan order runs counter-clockwise: from the far end toward the near corner.
  ASSERT_LT(c.points_m.back().x(), 0.32);
  EXPECT_TRUE(c.last_is_silhouette);  // the wall's corner
  const std::size_t beyond = c.beams.front() - 1;
  ASSERT_TRUE(scan.hit(beyond));  // the face goes on past the cut, farther away
  EXPECT_GT(scan.ranges_m[beyond], scan.ranges_m[c.beams.front()] + 0.1);
  EXPECT_FALSE(c.first_is_silhouette);
}

TEST(Clustering, AUSeenFromItsMouthIsNotFilledIn) {
  // A U opening to the west, sensor inside its mouth.
  const geometry::Polygon u({{0.0, -0.6},
                             {0.8, -0.6},
                             {0.8, 0.6},
                             {0.0, 0.6},
                             {0.0, 0.45},
                             {0.6, 0.45},
                             {0.6, -0.45},
                             {0.0, -0.45}});
  const Vec2 sensor(0.2, 0.0);
  const Scan scan = scan_of(std::span(&u, 1), {}, Pose2{sensor, 0.0});
  const ClusterParams params;
  const std::vector<Cluster> clusters = cluster_scan(scan, {}, 0.0, params);
  ASSERT_FALSE(clusters.empty());
  std::vector<geometry::Polygon> pieces;
  std::vector<Vec2> all_points;
  for (const Cluster& c : clusters) {
    for (geometry::Polygon& p : cluster_pieces(c, sensor, 0.0, params))
      pieces.push_back(std::move(p));
    all_points.insert(all_points.end(), c.points_m.begin(), c.points_m.end());
  }
  // The robot is clear of every piece by nearly the true gap (0.25 m to the back, 0.45 to sides).
  EXPECT_GT(min_signed_distance(pieces, sensor), 0.2);
  // One convex hull of the same returns would swallow the robot.
  EXPECT_LT(geometry::signed_distance(geometry::Polygon(geometry::convex_hull(all_points)), sensor)
                .distance_m,
            0.0);
}

TEST(Clustering, MarginAndConfidenceUnderNoiseAndDropouts) {
  const geometry::Polygon wall({{1.0, -0.5}, {1.2, -0.5}, {1.2, 0.5}, {1.0, 0.5}});
  const Scan scan = scan_of(std::span(&wall, 1), {}, Pose2{Vec2::Zero(), 0.0}, 0.01, 0.2, 7);
  ClusterParams params;
  params.max_gap_beams = 3;
  const std::vector<Cluster> clusters = cluster_scan(scan, {}, 0.01, params);
  ASSERT_EQ(clusters.size(), 1U);  // the dropouts are bridged
  const Cluster& c = clusters.front();
  EXPECT_GT(c.missing_beams, 0);
  EXPECT_LT(cluster_confidence(c), 1.0);
  EXPECT_GT(cluster_confidence(c), 0.6);
  const double margin = sampling_margin_m(c, scan);
  EXPECT_NEAR(margin, 0.5 * c.max_range_m * scan.angle_step_rad, 1e-15);
  // With the margin, every true boundary point the beams saw is covered.
  const std::vector<geometry::Polygon> pieces =
      cluster_pieces(c, scan.sensor_pose.position_m, 0.01, params);
  for (std::size_t k : c.beams) {
    const Vec2 truth = scan.sensor_pose.position_m + geometry::cast_ray(scan.sensor_pose.position_m,
                                                                        scan.direction(k), 3.0,
                                                                        std::span(&wall, 1), {})
                                                             ->distance_m *
                                                         scan.direction(k);
    EXPECT_LE(min_signed_distance(pieces, truth), margin);
  }
}

TEST(Clustering, VisibleBoundaryHausdorffErrorIsWithinTheNoiseBound) {
  // A box seen from two sides (σ = 0.01 m): the Hausdorff distance between the true visible
  // boundary (true hits) and the estimated one (the pieces' faces) stays below 4σ + split tol.
  const geometry::Polygon box({{0.8, 0.3}, {1.3, 0.3}, {1.3, 0.8}, {0.8, 0.8}});
  const Pose2 pose{Vec2::Zero(), 0.0};
  const Scan noisy = scan_of(std::span(&box, 1), {}, pose, 0.01, 0.0, 11);
  const ClusterParams params;
  const std::vector<Cluster> clusters = cluster_scan(noisy, {}, 0.01, params);
  ASSERT_EQ(clusters.size(), 1U);
  const std::vector<geometry::Polygon> pieces =
      cluster_pieces(clusters[0], Vec2::Zero(), 0.01, params);
  double truth_to_estimate = 0.0;
  double estimate_to_truth = 0.0;
  for (std::size_t k : clusters[0].beams) {
    const double true_range =
        geometry::cast_ray(Vec2::Zero(), noisy.direction(k), 3.0, std::span(&box, 1), {})
            ->distance_m;
    const Vec2 truth = true_range * noisy.direction(k);
    truth_to_estimate = std::max(truth_to_estimate, std::abs(min_signed_distance(pieces, truth)));
    estimate_to_truth = std::max(
        estimate_to_truth, std::abs(geometry::signed_distance(box, noisy.point_m(k)).distance_m));
  }
  const double bound = 4 * 0.01 + params.split_tolerance_m;
  EXPECT_LE(std::max(truth_to_estimate, estimate_to_truth), bound);
}

TEST(Clustering, ASinglePointGivesASquareBehindIt) {
  // Seen from the origin, a lone return at (1, 1): the obstacle lies beyond it, so the piece's
  // nearest point to the viewpoint is the return itself, drawn in by its noise bound.
  const std::array<Vec2, 1> point{Vec2(1.0, 1.0)};
  const std::array<Vec2, 1> viewpoint{Vec2::Zero()};
  const std::array<double, 1> bound{0.02};
  const ClusterParams params;
  const std::vector<geometry::Polygon> pieces = boundary_pieces(point, viewpoint, bound, params);
  ASSERT_EQ(pieces.size(), 1U);
  EXPECT_NEAR(geometry::signed_distance(pieces[0], Vec2::Zero()).distance_m,
              std::numbers::sqrt2 - 0.02, 1e-12);
  EXPECT_NEAR(pieces[0].area_m2(), params.thickness_m * params.thickness_m, 1e-12);
  // The return is on the piece's near side, not 2.5 cm inside a square round it.
  EXPECT_LE(std::abs(geometry::signed_distance(pieces[0], point[0]).distance_m), 0.02 + 1e-12);
}

TEST(Clustering, RejectsInvalidParameters) {
  ClusterParams params;
  params.thickness_m = 0.0;
  EXPECT_THROW(params.validate(), Error);
  params = ClusterParams{};
  params.min_points = 0;
  EXPECT_THROW(params.validate(), Error);
}

}  // namespace
}  // namespace safeform::perception
