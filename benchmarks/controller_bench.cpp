// One controller step of one robot, and whole closed-loop runs, for every controller (oracle
// perception; every robot also scans, for rigid_elastic's raw points).
//
//   build/release/bin/controller_bench
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "per_call_timer.hpp"
#include "safeform/control/registry.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::bench {
namespace {

// N robots on a circle of radius 0.1·N m heading for the opposite side, four moving blocks.
sim::SimulationSpec circle_team(int robots) {
  sim::SimulationSpec spec;
  spec.name = "circle";
  spec.steps = 1000;
  const double radius = 0.06 * robots;
  for (int i = 0; i < robots; ++i) {
    const double angle = 2.0 * std::numbers::pi * i / robots;
    const Vec2 slot(radius * std::cos(angle), radius * std::sin(angle));
    spec.team.formation_offsets_m.push_back(slot);
    spec.team.formation_edges.emplace_back(i, (i + 1) % robots);
    spec.starts.push_back(Pose2{.position_m = Vec2(-1.5, 0.0) + slot, .heading_rad = 0.0});
  }
  spec.team.goal_m = Vec2(1.5, 0.0);
  spec.team.robot_radius_m = 0.04;
  spec.team.communication_range_m = 10.0;
  for (int k = 0; k < 4; ++k) {
    const double x = -0.6 + 0.4 * k;
    spec.obstacles.emplace_back(
        geometry::Polygon({{x, -0.1}, {x + 0.15, -0.1}, {x + 0.15, 0.05}, {x, 0.05}}),
        sim::Oscillation{Vec2::UnitY(), 0.6, 15.0 + k, 0.5 * k});
  }
  return spec;
}

// Whole runs with every robot running `controller`; counters give the per-robot controller step
// (median, p99, max) as the simulator timed it inside the loop.
void bm_run(benchmark::State& state, const std::string& controller) {
  const sim::SimulationSpec spec = circle_team(static_cast<int>(state.range(0)));
  const auto make = [&](int robot, const control::TeamSpec& team) {
    return control::make_controller(controller, robot, team);
  };
  std::vector<double> step_times_s;
  for (auto _ : state) {
    const sim::RunRecord record = sim::run_simulation(spec, make);
    for (std::size_t k = 0; k + 1 < record.samples.size(); ++k) {
      for (const sim::RobotSample& r : record.samples[k]) step_times_s.push_back(r.solve_time_s);
    }
  }
  std::sort(step_times_s.begin(), step_times_s.end());
  const auto quantile = [&](double q) {
    return 1e6 *
           step_times_s[static_cast<std::size_t>(q * static_cast<double>(step_times_s.size() - 1))];
  };
  state.counters["robot_step_median_us"] = quantile(0.5);
  state.counters["robot_step_p99_us"] = quantile(0.99);
  state.counters["robot_step_max_us"] = quantile(1.0);
}
BENCHMARK_CAPTURE(bm_run, distributed_cbf, std::string("distributed_cbf"))
    ->Arg(4)
    ->Arg(20)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_run, composed, std::string("composed"))
    ->Arg(4)
    ->Arg(20)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_run, rigid_elastic, std::string("rigid_elastic"))
    ->Arg(4)
    ->Arg(20)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_run, distributed_mpc, std::string("distributed_mpc"))
    ->Arg(4)
    ->Arg(20)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace safeform::bench

BENCHMARK_MAIN();
