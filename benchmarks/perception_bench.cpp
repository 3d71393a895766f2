// One robot's perception at N = 20 in a Table I scene: the simulated 360-beam scan (culled) next to
// the same scan cast beam by beam against every shape (the reference), scan → clusters → pieces,
// and a whole tracker update with every other robot an obstacle (the worst case). Then the tracker
// over the scans robot 0 took in each shipped Table I run (the obstacle counts of those scenes).
//
//   taskset -c 1 build/release/bin/perception_bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "per_call_timer.hpp"
#include "safeform/perception/clustering.hpp"
#include "safeform/perception/lidar.hpp"
#include "safeform/perception/tracker.hpp"
#include "safeform/scenario/scenario.hpp"
#include "safeform/sim/simulation.hpp"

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

/// What robot 0 saw in a whole run of a shipped scenario: its scans, and the teammates it heard
/// from (approximated by the robots within communication range; the run's network also loses
/// messages).
struct RecordedRun {
  std::vector<perception::Scan> scans;
  std::vector<std::vector<geometry::Disc>> teammates;
  std::vector<double> time_s;
  perception::TrackerParams tracker;
  double range_noise_m = 0.0;
};

RecordedRun record_run(const std::string& scenario_file) {
  const scenario::Scenario s =
      scenario::load_scenario(std::string(SAFEFORM_SCENARIO_DIR) + "/" + scenario_file);
  const sim::RunRecord record = sim::run_simulation(s.simulation, scenario::controller_factory(s));
  const perception::Lidar lidar(s.simulation.lidar);
  Rng rng(s.simulation.seed);
  RecordedRun run;
  run.tracker = s.simulation.tracker;
  run.range_noise_m = s.simulation.lidar.range_noise_m;
  const double radius = s.simulation.team.robot_radius_m;
  for (std::size_t k = 0; k + 1 < record.samples.size(); ++k) {
    const double t = record.time_s[k];
    const std::vector<sim::RobotSample>& robots = record.samples[k];
    std::vector<geometry::Polygon> shapes;
    for (const sim::MovingObstacle& o : s.simulation.obstacles) shapes.push_back(o.shape_at(t));
    std::vector<geometry::Disc> others;
    std::vector<geometry::Disc> heard;
    for (std::size_t j = 1; j < robots.size(); ++j) {
      const geometry::Disc disc{robots[j].pose.position_m, radius};
      others.push_back(disc);
      if ((disc.center_m - robots[0].pose.position_m).norm() <=
          s.simulation.team.communication_range_m) {
        heard.push_back(disc);
      }
    }
    perception::Scan scan;
    lidar.scan(robots[0].pose, shapes, others, rng, scan);
    run.scans.push_back(std::move(scan));
    run.teammates.push_back(std::move(heard));
    run.time_s.push_back(t);
  }
  return run;
}

void bm_tracker_over_run(benchmark::State& state, const std::string& scenario_file) {
  const RecordedRun run = record_run(scenario_file);
  perception::Scan live = run.scans.front();
  PerCallTimer timer;
  std::size_t tracks = 0;
  for (auto _ : state) {
    perception::ObstacleTracker tracker(run.tracker, run.range_noise_m);
    for (std::size_t k = 0; k < run.scans.size(); ++k) {
      // In the loop the lidar has just written the robot's scan buffer when the tracker reads it;
      // copying the recorded scan into one reused buffer, untimed, keeps that cache state.
      live = run.scans[k];
      timer.time([&] { tracker.update(live, run.teammates[k], run.time_s[k]); });
      tracks += tracker.tracks().size();
    }
    benchmark::DoNotOptimize(tracker.estimates().data());
  }
  timer.publish(state);
  const auto updates =
      static_cast<double>(state.iterations()) * static_cast<double>(run.scans.size());
  state.counters["tracks"] = static_cast<double>(tracks) / updates;
}
BENCHMARK_CAPTURE(bm_tracker_over_run, o2_n4, std::string("table1_o2_n4.yaml"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_tracker_over_run, o4_n4, std::string("table1_o4_n4.yaml"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_tracker_over_run, o6_n4, std::string("table1_o6_n4.yaml"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_tracker_over_run, o2_n8, std::string("table1_o2_n8.yaml"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_tracker_over_run, o2_n20, std::string("table1_o2_n20.yaml"))
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace safeform::bench

BENCHMARK_MAIN();
