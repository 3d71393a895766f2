// The simulation loop allocates only what it records once a run has warmed up: each step, the
// vector of its robots' samples. This binary counts allocations through the global operator new
// (support/counting_new.cpp), which std::vector and every other standard container use.
#include <gtest/gtest.h>

#include <string>

#include "safeform/control/registry.hpp"
#include "safeform/sim/simulation.hpp"
#include "support/counting_new.hpp"

namespace safeform::sim {
namespace {

// A square team holding its formation at its goal (the goal mode never stops it) while a block
// oscillates past it, within sensing range: every robot senses the same teammates each step, and
// the block comes in and out of some robots' range.
SimulationSpec holding_team() {
  SimulationSpec spec;
  spec.name = "holding_team";
  spec.dt_s = 0.1;
  spec.steps = 1000;
  spec.seed = 3;
  spec.stop_at_goal = false;
  spec.team.formation_offsets_m = {{-0.2, -0.2}, {0.2, -0.2}, {0.2, 0.2}, {-0.2, 0.2}};
  spec.team.formation_edges = {{0, 1}, {1, 2}, {2, 3}, {3, 0}};
  spec.team.goal_m = Vec2::Zero();
  spec.team.robot_radius_m = 0.04;
  spec.team.max_speed_mps = 0.2;
  spec.team.communication_range_m = 1.5;
  for (const Vec2& offset : spec.team.formation_offsets_m) {
    spec.starts.push_back(Pose2{.position_m = offset, .heading_rad = 0.0});
  }
  spec.obstacles.emplace_back(geometry::Polygon({{0.6, -0.1}, {0.8, -0.1}, {0.8, 0.1}, {0.6, 0.1}}),
                              Oscillation{Vec2::UnitX(), 0.3, 8.0, 0.0});
  return spec;
}

// Allocations over steps [warm_up, warm_up + steps) with oracle perception and `controller`.
long allocations_in_steps(const std::string& controller, int warm_up, int steps) {
  const SimulationSpec spec = holding_team();
  Simulation simulation(spec, [&](int robot, const control::TeamSpec& team) {
    return control::make_controller(controller, robot, team);
  });
  for (int k = 0; k < warm_up; ++k) EXPECT_TRUE(simulation.step());
  test::start_counting_allocations();
  for (int k = 0; k < steps; ++k) (void)simulation.step();
  return test::stop_counting_allocations();
}

// One allocation a step, the vector of its samples in the record; before 2026-12-25 `composed`
// made several per robot-step (the swept mover's hull, the mover's outline, its sight lines).
TEST(StepAllocation, AnOracleStepAllocatesOnlyItsRecordedSamples) {
  EXPECT_EQ(allocations_in_steps("distributed_cbf", 200, 300), 300);
  EXPECT_EQ(allocations_in_steps("composed", 200, 300), 300);
}

}  // namespace
}  // namespace safeform::sim
