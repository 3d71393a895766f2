// One robot's perception at N = 20 in a Table I scene: the simulated 360-beam scan (culled) next to
// the same scan cast beam by beam against every shape (the reference), scan → clusters → pieces,
// and a whole tracker update with every other robot an obstacle (the worst case). Then the tracker
// over the scans robot 0 took in each shipped Table I run (the obstacle counts of those scenes).
// Last, a robot's whole on-board cycle (tracker update and controller step) replayed on the exact
// scans and inputs of every robot of the N = 20 run.
//
//   taskset -c 1 build/release/bin/perception_bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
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
  const double noise_m = perception::LidarParams{}.range_noise_m;
  for (auto _ : state) {
    std::size_t pieces = 0;
    for (const perception::Cluster& cluster :
         perception::cluster_scan(scan, scene.robots, noise_m, params)) {
      pieces +=
          perception::cluster_pieces(cluster, scan.sensor_pose.position_m, noise_m, params).size();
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

/// One robot-step of a recorded run, as the robot had it: its scan, the teammates its tracker
/// removed, and its controller's input (owned copies), and the command it gave.
struct RecordedCycle {
  std::size_t step = 0;  // index into the run's samples
  int robot = 0;
  double time_s = 0.0;
  perception::Scan scan;
  std::vector<geometry::Disc> teammates;
  control::RobotState self;
  std::vector<control::NeighborMessage> inbox;
  std::vector<control::Beacon> beacons;
  std::vector<Vec2> sensed_robots_m;
  std::vector<Vec2> scan_points_m;
  Vec2 command_mps = Vec2::Zero();
};

/// Every robot's every step of a shipped scenario's run with lidar, recorded exactly
/// (sim::Simulation::set_observer), with the scenario to rebuild its robots.
struct RecordedCycles {
  scenario::Scenario scenario;
  std::vector<RecordedCycle> cycles;  // in step order, then robot order
};

RecordedCycles record_cycles(const std::string& scenario_file) {
  RecordedCycles run{
      scenario::load_scenario(std::string(SAFEFORM_SCENARIO_DIR) + "/" + scenario_file), {}};
  sim::SimulationSpec spec = run.scenario.simulation;
  spec.perception = sim::Perception::Lidar;
  spec.threads = 1;  // the observer appends from the one thread
  sim::Simulation simulation(spec, scenario::controller_factory(run.scenario));
  simulation.set_observer([&](const sim::RobotStepView& view) {
    RecordedCycle& c = run.cycles.emplace_back();
    c.step = static_cast<std::size_t>(simulation.steps_done());  // the step under way
    c.robot = view.robot;
    c.time_s = view.time_s;
    c.scan = *view.scan;
    c.teammates.assign(view.teammates.begin(), view.teammates.end());
    c.self = view.input->self;
    c.inbox.assign(view.input->inbox.begin(), view.input->inbox.end());
    c.beacons.assign(view.input->beacons.begin(), view.input->beacons.end());
    c.sensed_robots_m.assign(view.input->sensed_robots_m.begin(),
                             view.input->sensed_robots_m.end());
    c.scan_points_m.assign(view.input->scan_points_m.begin(), view.input->scan_points_m.end());
  });
  while (simulation.step()) {
  }
  const sim::RunRecord& record = simulation.record();
  for (RecordedCycle& c : run.cycles) {
    c.command_mps = record.samples[c.step][static_cast<std::size_t>(c.robot)].command_mps;
  }
  return run;
}

/// The order a replay takes the recorded robot-steps in.
enum class ReplayOrder {
  StepByStep,    // every robot's step k before any robot's step k + 1, as the simulator steps
  RobotByRobot,  // each robot's whole run before the next robot's, as one robot's computer runs
};

// What a robot would run on board each step, on recorded scans: its tracker's update and its
// controller's step (not the simulated scan), for every robot of the run, timed per robot-step.
// Each iteration replays the whole run with fresh trackers and controllers; the commands must
// be the recorded ones (the replay is the run), or the benchmark fails. Step by step, the other
// robots' cycles come between two of one robot's and take its state out of the caches; robot by
// robot, nothing does.
void bm_robot_cycle_over_run(benchmark::State& state, const std::string& scenario_file,
                             ReplayOrder order) {
  RecordedCycles run = record_cycles(scenario_file);
  if (order == ReplayOrder::RobotByRobot) {
    std::stable_sort(
        run.cycles.begin(), run.cycles.end(),
        [](const RecordedCycle& a, const RecordedCycle& b) { return a.robot < b.robot; });
  }
  const sim::SimulationSpec& spec = run.scenario.simulation;
  const sim::ControllerFactory make = scenario::controller_factory(run.scenario);
  PerCallTimer timer;
  perception::Scan live = run.cycles.front().scan;
  // Each robot's estimates as its controller reads them, in storage kept between its steps (as
  // the simulator keeps it): a step assigns over the last step's polygons.
  std::vector<std::vector<control::ObstacleEstimate>> perceived(
      static_cast<std::size_t>(spec.team.size()));
  control::AgentOutput out;
  long mismatches = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<perception::ObstacleTracker> trackers;
    std::vector<std::unique_ptr<control::Controller>> controllers;
    for (int i = 0; i < spec.team.size(); ++i) {
      trackers.emplace_back(spec.tracker, spec.lidar.range_noise_m);
      controllers.push_back(make(i, spec.team));
    }
    state.ResumeTiming();
    for (const RecordedCycle& c : run.cycles) {
      live = c.scan;  // as in the loop: the scan buffer was just written (untimed copy's cache)
      const auto i = static_cast<std::size_t>(c.robot);
      timer.time([&] {
        trackers[i].update(live, c.teammates, c.time_s);
        const std::vector<perception::EstimatedObstacle>& estimates = trackers[i].estimates();
        std::vector<control::ObstacleEstimate>& mine = perceived[i];
        for (std::size_t k = 0; k < estimates.size(); ++k) {
          const perception::EstimatedObstacle& e = estimates[k];
          if (k == mine.size()) {
            mine.push_back(
                {e.polygon, e.velocity_mps, e.acceleration_mps2, e.margin_m, e.confidence});
            continue;
          }
          mine[k].polygon = e.polygon;
          mine[k].velocity_mps = e.velocity_mps;
          mine[k].acceleration_mps2 = e.acceleration_mps2;
          mine[k].margin_m = e.margin_m;
          mine[k].confidence = e.confidence;
        }
        control::AgentInput in;
        in.robot = c.robot;
        in.time_s = c.time_s;
        in.self = c.self;
        in.obstacles = std::span(mine).first(estimates.size());
        in.inbox = c.inbox;
        in.beacons = c.beacons;
        in.sensed_robots_m = c.sensed_robots_m;
        in.scan_points_m = c.scan_points_m;
        (void)controllers[i]->step(in, out);
      });
      mismatches += out.command_mps == c.command_mps ? 0 : 1;
    }
  }
  if (mismatches > 0) {
    state.SkipWithError("the replay's commands differ from the recorded run's");
    return;
  }
  timer.publish(state);
  state.counters["robot_steps"] = static_cast<double>(run.cycles.size());
}
BENCHMARK_CAPTURE(bm_robot_cycle_over_run, o2_n20, std::string("table1_o2_n20.yaml"),
                  ReplayOrder::StepByStep)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_robot_cycle_over_run, o2_n20_robot_by_robot, std::string("table1_o2_n20.yaml"),
                  ReplayOrder::RobotByRobot)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace safeform::bench

BENCHMARK_MAIN();
