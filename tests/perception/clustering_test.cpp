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
#include "safeform/core/random.hpp"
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

// The returns dropped for teammates are exactly those within teammate_margin_m of a disc, as a
// test of every return against every disc finds them: full rings and partial fields of view,
// headings far outside [−π, π), discs across beam 0 and discs round the sensor. With
// min_points = 1 every kept return is in a cluster.
TEST(Clustering, TeammateReturnsAreThoseABruteForceTestFinds) {
  Rng rng(31);
  ClusterParams params;
  params.min_points = 1;
  int dropped_in_all = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Scan scan;
    const bool ring = trial % 2 == 0;
    const int beams = ring ? 360 : 271;
    scan.sensor_pose = {Vec2(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0)),
                        rng.uniform(-20.0, 20.0)};
    scan.first_angle_rad = ring ? rng.uniform(-4.0, 4.0) : -0.75 * std::numbers::pi;
    scan.angle_step_rad =
        ring ? 2.0 * std::numbers::pi / beams : 1.5 * std::numbers::pi / (beams - 1);
    scan.max_range_m = 2.0;
    for (int k = 0; k < beams; ++k) {
      const double angle =
          scan.sensor_pose.heading_rad + scan.first_angle_rad + k * scan.angle_step_rad;
      scan.directions.emplace_back(std::cos(angle), std::sin(angle));
      scan.ranges_m.push_back(rng.uniform(0.0, 1.0) < 0.1 ? Scan::kNoReturn
                                                          : rng.uniform(0.05, 2.0));
    }
    std::vector<geometry::Disc> teammates;
    for (int d = 0; d < 6; ++d) {
      const auto k = static_cast<std::size_t>(rng.uniform_int(0, beams - 1));
      const Vec2 near = scan.hit(k) ? scan.point_m(k) : scan.sensor_pose.position_m;
      teammates.push_back(
          {near + Vec2(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)), rng.uniform(0.03, 0.2)});
    }
    if (trial % 5 == 0) teammates.push_back({scan.sensor_pose.position_m, 0.05});  // round it
    std::vector<char> expected(static_cast<std::size_t>(beams), 0);
    for (std::size_t k = 0; k < expected.size(); ++k) {
      if (!scan.hit(k)) continue;
      expected[k] =
          std::none_of(teammates.begin(), teammates.end(),
                       [&](const geometry::Disc& d) {
                         const double reach = d.radius_m + params.teammate_margin_m;
                         return (scan.point_m(k) - d.center_m).squaredNorm() <= reach * reach;
                       })
              ? 1
              : 0;
      dropped_in_all += expected[k] == 0 ? 1 : 0;
    }
    std::vector<char> kept(static_cast<std::size_t>(beams), 0);
    for (const Cluster& c : cluster_scan(scan, teammates, 0.0, params)) {
      for (const std::size_t k : c.beams) kept[k] = 1;
    }
    ASSERT_EQ(kept, expected) << "trial " << trial;
  }
  EXPECT_GT(dropped_in_all, 1000);  // the discs do cover returns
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

TEST(Clustering, ASinglePointGivesASliverBehindIt) {
  // Seen from the origin, a lone return at (1, 1): the obstacle lies beyond it, so the piece's
  // nearest point to the viewpoint is the return itself, drawn in by its noise bound. The piece
  // is a sliver 1 cm wide and thickness_m deep: how far the surface runs to either side is the
  // margin's to cover.
  const std::array<Vec2, 1> point{Vec2(1.0, 1.0)};
  const std::array<Vec2, 1> viewpoint{Vec2::Zero()};
  const std::array<double, 1> bound{0.02};
  const ClusterParams params;
  const std::vector<geometry::Polygon> pieces = boundary_pieces(point, viewpoint, bound, params);
  ASSERT_EQ(pieces.size(), 1U);
  EXPECT_NEAR(geometry::signed_distance(pieces[0], Vec2::Zero()).distance_m,
              std::numbers::sqrt2 - 0.02, 1e-12);
  EXPECT_NEAR(pieces[0].area_m2(), 0.01 * params.thickness_m, 1e-12);
  // The return is on the piece's near side, not 2.5 cm inside a square round it.
  EXPECT_LE(std::abs(geometry::signed_distance(pieces[0], point[0]).distance_m), 0.02 + 1e-12);
}

/// An ordered chain through the means of the 3 cm lattice cells that the boundary from `from`
/// through `corner` to `to` crosses, sampled every millimetre, as seen from `viewpoint`; each mean
/// has the noise bound 0.1 mm, and the two ends are coarse.
BoundaryChain cell_means(const Vec2& from, const Vec2& corner, const Vec2& to,
                         const Vec2& viewpoint) {
  std::vector<std::pair<std::array<long, 2>, std::pair<Vec2, int>>> cells;  // in order met
  const auto add = [&](const Vec2& p) {
    const std::array<long, 2> key{std::lround(std::floor(p.x() / 0.03)),
                                  std::lround(std::floor(p.y() / 0.03))};
    auto at =
        std::find_if(cells.begin(), cells.end(), [&](const auto& c) { return c.first == key; });
    if (at == cells.end()) at = cells.insert(cells.end(), {key, {Vec2::Zero(), 0}});
    at->second.first += p;
    ++at->second.second;
  };
  for (const auto& [a, b] : {std::pair{from, corner}, std::pair{corner, to}}) {
    const int steps = static_cast<int>(std::ceil((b - a).norm() / 0.001));
    for (int k = 0; k < steps; ++k) add(a + (b - a) * (k + 0.5) / steps);
  }
  BoundaryChain chain;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const auto& [sum, n] = cells[k].second;
    chain.push_back(sum / n, viewpoint, 1e-4, k == 0 || k + 1 == cells.size());
  }
  return chain;
}

std::vector<geometry::Polygon> chain_pieces(const BoundaryChain& chain) {
  return boundary_pieces(chain.points_m, chain.viewpoints_m, chain.noise_bounds_m, ClusterParams{});
}

// Convex corners of 80–160° at random places on the 3 cm lattice and random orientations, seen
// from outside: a chain through the cells' means cuts the corner (a mean that straddles it lies
// inside), and restore_corners puts it back, or marks a point near it coarse. Every point it adds
// lies within the bound it may add of the true outline, outside the obstacle.
TEST(Clustering, RestoredCornersCoverTheCornersThatCellMeansCut) {
  Rng rng(5);
  int cut = 0;
  int restored_exactly = 0;
  const int trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    const Vec2 corner(rng.uniform(0.0, 0.03), rng.uniform(0.0, 0.03));
    const double heading = rng.uniform(0.0, 2.0 * std::numbers::pi);
    const double interior = rng.uniform(80.0, 160.0) * std::numbers::pi / 180.0;
    const Vec2 a(std::cos(heading), std::sin(heading));
    const Vec2 b(std::cos(heading + interior), std::sin(heading + interior));
    const Vec2 viewpoint = corner - (a + b).normalized();
    const BoundaryChain chain = cell_means(corner + 0.15 * a, corner, corner + 0.15 * b, viewpoint);
    const double reach_m = 0.06;
    const double max_bound_m = 0.015;
    if (min_signed_distance(chain_pieces(chain), corner) > 1e-3) ++cut;
    const BoundaryChain restored = restore_corners(chain, reach_m, max_bound_m);
    const geometry::Polygon truth(
        {corner, corner + 0.15 * a, corner + 0.15 * (a + b), corner + 0.15 * b});
    for (std::size_t k = 0; k < restored.size(); ++k) {
      const double outside_m = geometry::signed_distance(truth, restored.points_m[k]).distance_m;
      EXPECT_LE(outside_m, restored.noise_bounds_m[k] + 1e-9) << trial;
    }
    bool coarse_near = false;
    for (std::size_t k = 0; k < restored.size(); ++k) {
      coarse_near =
          coarse_near || (restored.coarse[k] && (restored.points_m[k] - corner).norm() <= reach_m);
    }
    const bool covered = min_signed_distance(chain_pieces(restored), corner) <= 1e-3;
    EXPECT_TRUE(covered || coarse_near) << trial;
    if (covered && !coarse_near) ++restored_exactly;
  }
  EXPECT_GE(cut, trials / 2);                    // the means do cut corners
  EXPECT_GE(restored_exactly, 9 * trials / 10);  // and most are restored, not just marked
}

// A face along y = 0 that ends at x = 0.08 m, seen from (0, 1): the last cell's mean (x = 0.07 m)
// lies half its stretch inside the end, and the end is carried out to where its last beam, through
// the return at x = 0.079 m, meets the face. A beam that grazes the end segment, a return that is
// not on its line, or an end segment too noisy to extrapolate leaves the end coarse.
TEST(Clustering, AnEndIsCarriedOutToItsLastBeam) {
  const Vec2 sensor(0.0, 1.0);
  BoundaryChain chain;
  for (const double x : {-0.015, 0.015, 0.045, 0.07}) {
    chain.push_back(Vec2(x, 0.0), sensor, 1e-3, x > 0.06);
  }
  BoundaryChain extended = chain;
  EXPECT_TRUE(extend_end_to_beam(extended, false, sensor, Vec2(0.079, 0.0), 0.03, 0.06, 0.015));
  ASSERT_EQ(extended.size(), 5U);
  EXPECT_NEAR((extended.points_m.back() - Vec2(0.079, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_FALSE(extended.coarse.back());
  EXPECT_FALSE(extended.coarse[3]);
  // The extrapolated point is as uncertain as a point 0.009 m beyond a 0.025 m segment.
  EXPECT_NEAR(extended.noise_bounds_m.back(), 1e-3 * (1.0 + 2.0 * 0.009 / 0.025), 1e-12);

  BoundaryChain inconsistent = chain;  // the return lies 5 cm beyond the face's line
  EXPECT_FALSE(
      extend_end_to_beam(inconsistent, false, sensor, Vec2(0.083, -0.05), 0.03, 0.06, 0.015));
  EXPECT_EQ(inconsistent.size(), 4U);
  EXPECT_TRUE(inconsistent.coarse.back());

  const Vec2 grazing_sensor(-1.0, 0.05);
  BoundaryChain grazing = chain;
  EXPECT_FALSE(
      extend_end_to_beam(grazing, false, grazing_sensor, Vec2(0.079, 0.0), 0.03, 0.06, 0.015));
  EXPECT_TRUE(grazing.coarse.back());

  BoundaryChain uncertain = chain;  // extrapolated from means of single returns: too uncertain
  std::fill(uncertain.noise_bounds_m.begin(), uncertain.noise_bounds_m.end(), 0.01);
  EXPECT_FALSE(extend_end_to_beam(uncertain, false, sensor, Vec2(0.079, 0.0), 0.03, 0.06, 0.015));
  EXPECT_TRUE(uncertain.coarse.back());

  BoundaryChain past = chain;  // an end already beyond its beam is kept as it is
  EXPECT_TRUE(extend_end_to_beam(past, false, sensor, Vec2(0.06, 0.0), 0.03, 0.06, 0.015));
  EXPECT_EQ(past.size(), 4U);
  EXPECT_FALSE(past.coarse.back());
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
