// One robot's perception at N = 20 in a Table I scene: the simulated 360-beam scan (culled) next to
// the same scan cast beam by beam against every shape (the reference), scan → clusters → pieces,
// and a whole tracker update.
//
//   taskset -c 1 build/release/bin/perception_bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "safeform/perception/clustering.hpp"
#include "safeform/perception/lidar.hpp"
#include "safeform/perception/tracker.hpp"

namespace safeform::bench {
namespace {

// The O=2, N=20 scene at t = 0 seen by robot 0: four obstacles and the 19 other robots.
struct Scene {
  std::vector<geometry::Polygon> polygons{
      geometry::Polygon({{-0.4, 0.75}, {-0.1, 0.7}, {-0.05, 0.95}, {-0.35, 1.0}}),
      geometry::Polygon({{0.3, -0.95}, {0.6, -1.0}, {0.65, -0.75}, {0.35, -0.7}}),
      geometry::Polygon({{-0.1, -0.1}, {0.1, -0.1}, {0.1, 0.1}, {-0.1, 0.1}}),
      geometry::Polygon({{0.5, -0.1}, {0.7, -0.1}, {0.7, 0.1}, {0.5, 0.1}})};
  std::vector<geometry::Disc> robots;
  Pose2 pose{Vec2(-0.7, 0.0), 0.0};
  Scene() {
    for (int i = 1; i < 20; ++i) {
      const double angle = 2.0 * std::numbers::pi * i / 20;
      robots.push_back({Vec2(-1.3 + 0.6 * std::cos(angle), 0.6 * std::sin(angle)), 0.045});
    }
  }
};

void bm_scan_culled(benchmark::State& state) {
  const Scene scene;
  const perception::Lidar lidar(perception::LidarParams{});
  Rng rng(1);
  perception::Scan scan;
  for (auto _ : state) {
    lidar.scan(scene.pose, scene.polygons, scene.robots, rng, scan);
    benchmark::DoNotOptimize(scan.ranges_m.data());
  }
}
BENCHMARK(bm_scan_culled)->Unit(benchmark::kMicrosecond);

void bm_scan_reference_every_beam_every_shape(benchmark::State& state) {
  const Scene scene;
  const perception::LidarParams params;
  std::vector<double> ranges(static_cast<std::size_t>(params.beams));
  for (auto _ : state) {
    for (int k = 0; k < params.beams; ++k) {
      const double angle = -std::numbers::pi + 2.0 * std::numbers::pi * k / params.beams;
      const auto hit =
          geometry::cast_ray(scene.pose.position_m, Vec2(std::cos(angle), std::sin(angle)),
                             params.max_range_m, scene.polygons, scene.robots);
      ranges[static_cast<std::size_t>(k)] = hit ? hit->distance_m : -1.0;
    }
    benchmark::DoNotOptimize(ranges.data());
  }
}
BENCHMARK(bm_scan_reference_every_beam_every_shape)->Unit(benchmark::kMicrosecond);

void bm_clusters_and_pieces(benchmark::State& state) {
  const Scene scene;
  const perception::Lidar lidar(perception::LidarParams{});
  Rng rng(1);
  perception::Scan scan;
  lidar.scan(scene.pose, scene.polygons, scene.robots, rng, scan);
  const perception::ClusterParams params;
  for (auto _ : state) {
    std::size_t pieces = 0;
    for (const perception::Cluster& cluster :
         perception::cluster_scan(scan, scene.robots, params)) {
      pieces += perception::cluster_pieces(cluster, scan.sensor_pose.position_m, params).size();
    }
    benchmark::DoNotOptimize(pieces);
  }
}
BENCHMARK(bm_clusters_and_pieces)->Unit(benchmark::kMicrosecond);

void bm_tracker_update(benchmark::State& state) {
  // Clusters, association, filter, memory and pieces, scan after scan of the same scene.
  const Scene scene;
  const perception::Lidar lidar(perception::LidarParams{});
  Rng rng(1);
  perception::Scan scan;
  lidar.scan(scene.pose, scene.polygons, scene.robots, rng, scan);
  perception::ObstacleTracker tracker(perception::TrackerParams{}, 0.01);
  double t = 0.0;
  for (auto _ : state) {
    tracker.update(scan, {}, t);
    t += 0.1;
    benchmark::DoNotOptimize(tracker.estimates().data());
  }
}
BENCHMARK(bm_tracker_update)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace safeform::bench

BENCHMARK_MAIN();
