// All-inclusive cost per agent-step at N = 20, 250 and 1000: one Simulation::step() of the
// whole team divided by N. A step is everything a robot's cycle costs in the simulator: the
// messages, the neighbour grids and queries, the oracle's obstacles within range, the controller
// step, the dynamics and the contact check, and the recording (ORCA's doStep likewise builds its
// neighbour tree, queries it, solves and moves its agents). Oracle perception, one thread.
//
// Two scenes, the first 300 steps (30 s) of each:
//  - swap: the antipodal swap of scripts/swaps (neighbours 0.25 m apart on the circle, radius
//    0.045 m, d_min 0.1 m, v_max 0.2 m/s, dt 0.1 s, sensing range 1.5 m, no obstacles,
//    goal_mode every_slot); benchmarks/orca_bench.cpp runs ORCA on the same one;
//  - grid: the grid formation of scripts/scale (0.3 m apart, linked to grid neighbours) bound
//    for a goal beyond a column of static blocks.
//
// Counters: per_agent_step (CPU time per robot-step, the run's mean), worst_step_per_agent_us (the
// slowest step's wall time per robot), fallback_share (robot-steps in a fallback).
//
// bm_cycle times, on the swap, only what ORCA's doStep does, with safeform's parts: bucket the
// robots (geometry::NeighborGrid), then for each robot query the teammates within its sensing
// range, fill its input (their positions, and the beacons of those within R_c, as a lossless
// network without delay would deliver them) and step its controller, then move every robot by
// its command. No simulated network, contacts, recording or metrics: the issue's "neighbour
// query + controller step", side by side with orca_bench's figure.
//
//   taskset -c 1 build/release/bin/scale_bench --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "safeform/control/registry.hpp"
#include "safeform/geometry/neighbor_grid.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::bench {
namespace {

constexpr int kSteps = 300;

sim::SimulationSpec base_spec(const std::string& name) {
  sim::SimulationSpec spec;
  spec.name = name;
  spec.steps = kSteps;
  spec.dt_s = 0.1;
  spec.seed = 1;
  spec.team.robot_radius_m = 0.045;
  spec.team.max_speed_mps = 0.2;
  spec.sensing_range_m = 1.5;
  return spec;
}

sim::SimulationSpec swap_scene(int robots) {
  sim::SimulationSpec spec = base_spec("swap");
  const double radius = std::max(0.8, robots * 0.25 / (2.0 * std::numbers::pi));
  for (int i = 0; i < robots; ++i) {
    const double angle = 0.1 + 2.0 * std::numbers::pi * i / robots;
    const Vec2 start(radius * std::cos(angle), radius * std::sin(angle));
    spec.starts.push_back(Pose2{.position_m = start, .heading_rad = 0.0});
    spec.team.formation_offsets_m.push_back(-start);
  }
  spec.team.goal_m = Vec2::Zero();
  spec.team.communication_range_m = 1.0;
  spec.goal_mode = sim::GoalMode::EverySlot;
  return spec;
}

sim::SimulationSpec grid_scene(int robots) {
  sim::SimulationSpec spec = base_spec("grid");
  const int columns = static_cast<int>(std::ceil(std::sqrt(robots)));
  constexpr double kSpacingM = 0.3;
  Vec2 centre = Vec2::Zero();
  for (int i = 0; i < robots; ++i) centre += kSpacingM * Vec2(i % columns, i / columns);
  centre /= robots;
  for (int i = 0; i < robots; ++i) {
    const Vec2 offset = kSpacingM * Vec2(i % columns, i / columns) - centre;
    spec.team.formation_offsets_m.push_back(offset);
    spec.starts.push_back(Pose2{.position_m = offset, .heading_rad = 0.0});
    if ((i + 1) % columns != 0 && i + 1 < robots) spec.team.formation_edges.emplace_back(i, i + 1);
    if (i + columns < robots) spec.team.formation_edges.emplace_back(i, i + columns);
  }
  const double half = (columns - 1) * kSpacingM / 2 + 0.5;
  for (Pose2& start : spec.starts) start.position_m.x() -= half + 0.5;  // left of the blocks
  spec.team.goal_m = Vec2(half + 1.0, 0.0);
  spec.team.communication_range_m = 1.0;
  for (int k = 0; - half + 0.75 * k < half; ++k) {
    const double y = -half + 0.75 * k;
    spec.obstacles.emplace_back(
        geometry::Polygon({{0.0, y}, {0.2, y}, {0.2, y + 0.15}, {0.0, y + 0.15}}), sim::Fixed{});
  }
  return spec;
}

control::ControllerConfig scale_config() {
  control::ControllerConfig config;  // the scripts' d_min: 0.1 m between centres
  config.composed.robot_distance_m = 0.1;
  config.distributed_cbf.pair_distance_m = 0.1;
  return config;
}

// The counters of the header comment, for a benchmark of `robots` robots.
void publish(benchmark::State& state, int robots, long robot_steps, long fallbacks,
             double worst_step_s) {
  state.counters["per_agent_step"] = benchmark::Counter(
      static_cast<double>(robot_steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["worst_step_per_agent_us"] = 1e6 * worst_step_s / robots;
  state.counters["fallback_share"] =
      robot_steps > 0 ? static_cast<double>(fallbacks) / static_cast<double>(robot_steps) : 0.0;
}

// Each iteration is one step of the whole team; a run that ends (its 300 steps, or a stop) is
// started again, untimed.
void bm_step(benchmark::State& state, const std::string& controller,
             sim::SimulationSpec (*scene)(int)) {
  const int robots = static_cast<int>(state.range(0));
  const sim::SimulationSpec spec = scene(robots);
  const control::ControllerConfig config = scale_config();
  const auto make = [&](int robot, const control::TeamSpec& team) {
    return control::make_controller(controller, robot, team, config);
  };
  auto simulation = std::make_unique<sim::Simulation>(spec, make);
  long fallbacks = 0;
  long robot_steps = 0;
  double worst_step_s = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const bool more = simulation->step();
    worst_step_s =
        std::max(worst_step_s,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    const auto k = static_cast<std::size_t>(simulation->steps_done() - 1);
    for (const sim::RobotSample& r : simulation->record().samples[k]) {
      fallbacks += r.status == control::StepStatus::SafeFallback ? 1 : 0;
    }
    robot_steps += robots;
    if (!more) {
      state.PauseTiming();
      simulation = std::make_unique<sim::Simulation>(spec, make);
      state.ResumeTiming();
    }
  }
  publish(state, robots, robot_steps, fallbacks, worst_step_s);
}

// One team of the swap, each robot with its own controller, stepped as ORCA's doStep steps its
// agents.
class Cycle {
 public:
  Cycle(const sim::SimulationSpec& spec, const std::string& controller)
      : spec_(spec),
        outputs_(spec.starts.size()),
        sent_(spec.starts.size()),
        velocities_(spec.starts.size(), Vec2::Zero()) {
    const control::ControllerConfig config = scale_config();
    for (std::size_t i = 0; i < spec.starts.size(); ++i) {
      positions_.push_back(spec.starts[i].position_m);
      controllers_.push_back(
          control::make_controller(controller, static_cast<int>(i), spec.team, config));
    }
  }

  // One step of every robot; returns the robot-steps that fell back.
  long step() {
    const double t = steps_ * spec_.dt_s;
    const double comm_range = spec_.team.communication_range_m;
    // What each robot broadcasts at t: its state and last step's flags.
    for (std::size_t j = 0; j < positions_.size(); ++j) {
      const control::NeighborMessage& said = outputs_[j].outbox;
      sent_[j] = {
          static_cast<int>(j),    t, positions_[j], velocities_[j], said.escaping, said.yielding,
          said.escape_clearance_m};
    }
    grid_.build(positions_, spec_.sensing_range_m);
    long fallbacks = 0;
    for (std::size_t i = 0; i < positions_.size(); ++i) {
      grid_.within(positions_[i], spec_.sensing_range_m, near_);
      sensed_.clear();
      beacons_.clear();
      for (const std::size_t j : near_) {
        if (j == i) continue;
        sensed_.push_back(positions_[j]);
        if ((positions_[j] - positions_[i]).norm() <= comm_range) beacons_.push_back(sent_[j]);
      }
      control::AgentInput in;
      in.robot = static_cast<int>(i);
      in.time_s = t;
      in.self = {positions_[i], 0.0, velocities_[i]};
      in.beacons = beacons_;
      in.sensed_robots_m = sensed_;
      const control::StepStatus status = controllers_[i]->step(in, outputs_[i]);
      fallbacks += status == control::StepStatus::SafeFallback ? 1 : 0;
    }
    for (std::size_t i = 0; i < positions_.size(); ++i) {
      Vec2 u = outputs_[i].command_mps;
      if (const double speed = u.norm(); speed > spec_.team.max_speed_mps) {
        u *= spec_.team.max_speed_mps / speed;
      }
      velocities_[i] = u;
      positions_[i] += spec_.dt_s * u;
    }
    ++steps_;
    return fallbacks;
  }

 private:
  sim::SimulationSpec spec_;
  std::vector<std::unique_ptr<control::Controller>> controllers_;
  std::vector<control::AgentOutput> outputs_;
  std::vector<control::Beacon> sent_;
  std::vector<Vec2> positions_;
  std::vector<Vec2> velocities_;
  geometry::NeighborGrid grid_;
  std::vector<std::size_t> near_;
  std::vector<Vec2> sensed_;
  std::vector<control::Beacon> beacons_;
  int steps_ = 0;
};

void bm_cycle(benchmark::State& state, const std::string& controller) {
  const int robots = static_cast<int>(state.range(0));
  const sim::SimulationSpec spec = swap_scene(robots);
  auto cycle = std::make_unique<Cycle>(spec, controller);
  long fallbacks = 0;
  long robot_steps = 0;
  int steps = 0;
  double worst_step_s = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    fallbacks += cycle->step();
    worst_step_s =
        std::max(worst_step_s,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    robot_steps += robots;
    if (++steps == kSteps) {
      state.PauseTiming();
      cycle = std::make_unique<Cycle>(spec, controller);
      steps = 0;
      state.ResumeTiming();
    }
  }
  publish(state, robots, robot_steps, fallbacks, worst_step_s);
}

// N = 20, 250 and 1000, one run of kSteps steps each.
void team_sizes(benchmark::internal::Benchmark* b) {
  b->Arg(20)->Arg(250)->Arg(1000)->Iterations(kSteps)->Unit(benchmark::kMicrosecond);
}

BENCHMARK_CAPTURE(bm_step, swap_distributed_cbf, std::string("distributed_cbf"), swap_scene)
    ->Apply(team_sizes);
BENCHMARK_CAPTURE(bm_step, swap_composed, std::string("composed"), swap_scene)->Apply(team_sizes);
BENCHMARK_CAPTURE(bm_step, grid_distributed_cbf, std::string("distributed_cbf"), grid_scene)
    ->Apply(team_sizes);
BENCHMARK_CAPTURE(bm_cycle, swap_distributed_cbf, std::string("distributed_cbf"))
    ->Apply(team_sizes);
BENCHMARK_CAPTURE(bm_cycle, swap_composed, std::string("composed"))->Apply(team_sizes);
BENCHMARK_CAPTURE(bm_step, grid_composed, std::string("composed"), grid_scene)->Apply(team_sizes);

}  // namespace
}  // namespace safeform::bench

BENCHMARK_MAIN();
