// Guidance costs: one A* replan on a campaign-sized map (docs/planning.md), and the per-step work
// of marking outlines and testing the line to the goal.
//
//   build/release/bin/planning_bench
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "safeform/planning/grid_search.hpp"
#include "safeform/planning/occupancy_grid.hpp"

namespace safeform::bench {
namespace {

geometry::Polygon box(double x0, double y0, double x1, double y1) {
  return geometry::Polygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

// A U 1.4 m wide and 0.8 m deep opening toward −x.
geometry::Polygon u_trap() {
  return geometry::Polygon({{-0.4, -0.7},
                            {0.4, -0.7},
                            {0.4, 0.7},
                            {-0.4, 0.7},
                            {-0.4, 0.58},
                            {0.28, 0.58},
                            {0.28, -0.58},
                            {-0.4, -0.58}});
}

// The map a robot of a `traps` scene builds: 7.6 × 5 m of 4 cm cells (the box round the start and
// the slot goal, padded by 2 m), blocked within r + 0.02 m and near within r + 0.15 m, with the
// U opening toward the start.
planning::OccupancyGrid trap_map() {
  planning::OccupancyGrid grid({-3.8, -2.5}, {3.8, 2.5}, 0.04, 0.065, 0.195);
  (void)grid.mark_outline(u_trap(), 1);
  return grid;
}

void bm_replan_round_a_trap(benchmark::State& state) {
  const planning::OccupancyGrid grid = trap_map();
  for (auto _ : state) {
    benchmark::DoNotOptimize(planning::shortest_path(grid, {-1.8, 0.0}, {1.8, 0.0}));
  }
}
BENCHMARK(bm_replan_round_a_trap)->Unit(benchmark::kMicrosecond);

void bm_replan_through_a_gap(benchmark::State& state) {
  planning::OccupancyGrid grid({-3.8, -2.5}, {3.8, 2.5}, 0.04, 0.065, 0.195);
  (void)grid.mark_outline(box(-0.05, 0.16, 0.05, 2.5), 1);
  (void)grid.mark_outline(box(-0.05, -2.5, 0.05, -0.16), 1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(planning::shortest_path(grid, {-1.8, 0.3}, {1.8, -0.2}));
  }
}
BENCHMARK(bm_replan_through_a_gap)->Unit(benchmark::kMicrosecond);

// One step's map upkeep: the U's outline marked again (no cell changes) and the line to the goal.
void bm_step_upkeep(benchmark::State& state) {
  planning::OccupancyGrid grid = trap_map();
  const geometry::Polygon u = u_trap();
  std::uint32_t stamp = 2;
  const auto in_view = [](const Vec2&) { return true; };
  for (auto _ : state) {
    benchmark::DoNotOptimize(grid.mark_outline(u, ++stamp));
    benchmark::DoNotOptimize(grid.clear_unseen({-1.0, 0.0}, 1.0, stamp, in_view));
    benchmark::DoNotOptimize(grid.segment_free({-1.0, 0.0}, {1.8, 0.0}, 0.105));
  }
}
BENCHMARK(bm_step_upkeep)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace safeform::bench

BENCHMARK_MAIN();
