// ORCA (RVO2) on the swap of benchmarks/scale_bench.cpp, for a side-by-side figure: one doStep
// of every agent per iteration, divided by N. doStep builds RVO2's agent k-d tree, queries every
// agent's neighbours, solves its linear programs and moves the agents. The same 300 steps of the
// same circle (neighbours 0.25 m apart), dt 0.1 s, v_max 0.2 m/s, agent radius 0.05 m (centres
// 0.1 m apart, our d_min), neighbour distance 1.5 m (our sensing range), at most 10 neighbours,
// time horizons 10/3 s (RVO2's Circle example scaled by 1/3 in time); preferred velocity
// K (g − p), K = 1/s, capped at v_max (our u_nom).
//
// Built only with -DSAFEFORM_RVO2_DIR=/path/to/RVO2 (see benchmarks/CMakeLists.txt).
//   build/release/bin/orca_bench --benchmark_repetitions=3
#include <RVO.h>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

namespace {

constexpr int kSteps = 300;

struct Swap {
  std::unique_ptr<RVO::RVOSimulator> simulator = std::make_unique<RVO::RVOSimulator>();
  std::vector<RVO::Vector2> goals;
};

Swap make_swap(int agents) {
  Swap swap;
  swap.simulator->setTimeStep(0.1F);
  swap.simulator->setAgentDefaults(1.5F, 10U, 10.0F / 3.0F, 10.0F / 3.0F, 0.05F, 0.2F);
  const double radius = std::max(0.8, agents * 0.25 / (2.0 * std::numbers::pi));
  for (int i = 0; i < agents; ++i) {
    const double angle = 0.1 + 2.0 * std::numbers::pi * i / agents;
    const RVO::Vector2 p(static_cast<float>(radius * std::cos(angle)),
                         static_cast<float>(radius * std::sin(angle)));
    swap.simulator->addAgent(p);
    swap.goals.push_back(-p);
  }
  return swap;
}

void bm_orca_step(benchmark::State& state) {
  const int agents = static_cast<int>(state.range(0));
  Swap swap = make_swap(agents);
  int steps = 0;
  long agent_steps = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < swap.simulator->getNumAgents(); ++i) {
      RVO::Vector2 preferred = swap.goals[i] - swap.simulator->getAgentPosition(i);
      if (RVO::abs(preferred) > 0.2F) preferred = 0.2F * RVO::normalize(preferred);
      swap.simulator->setAgentPrefVelocity(i, preferred);
    }
    swap.simulator->doStep();
    agent_steps += agents;
    if (++steps == kSteps) {
      state.PauseTiming();
      swap = make_swap(agents);
      steps = 0;
      state.ResumeTiming();
    }
  }
  state.counters["per_agent_step"] = benchmark::Counter(
      static_cast<double>(agent_steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(bm_orca_step)
    ->Arg(20)
    ->Arg(250)
    ->Arg(1000)
    ->Iterations(kSteps)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
