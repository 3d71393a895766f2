#include "safeform/sim/simulation.hpp"

#include <gtest/gtest.h>

#include "safeform/control/registry.hpp"
#include "safeform/core/error.hpp"
#include "safeform/metrics/metrics.hpp"

namespace safeform::sim {
namespace {

// Four robots in a ±0.2 m square crossing towards a goal past a static block and a rectangle
// oscillating across their way.
SimulationSpec square_team() {
  SimulationSpec spec;
  spec.name = "square_team";
  spec.dt_s = 0.1;
  spec.steps = 600;
  spec.seed = 7;
  spec.team.formation_offsets_m = {{-0.2, -0.2}, {0.2, -0.2}, {0.2, 0.2}, {-0.2, 0.2}};
  spec.team.formation_edges = {{0, 1}, {1, 2}, {2, 3}, {3, 0}};
  spec.team.goal_m = Vec2(1.3, 0.0);
  spec.team.robot_radius_m = 0.04;
  spec.team.max_speed_mps = 0.2;
  spec.team.communication_range_m = 1.5;
  for (const Vec2& offset : spec.team.formation_offsets_m) {
    spec.starts.push_back(Pose2{.position_m = Vec2(-1.3, 0.0) + offset, .heading_rad = 0.0});
  }
  spec.obstacles.emplace_back(
      geometry::Polygon({{-0.4, -0.15}, {-0.2, -0.15}, {-0.2, 0.1}, {-0.4, 0.1}}), Fixed{});
  spec.obstacles.emplace_back(geometry::Polygon({{0.5, 0.6}, {0.7, 0.6}, {0.7, 0.8}, {0.5, 0.8}}),
                              Oscillation{Vec2::UnitY(), 0.5, 20.0, 0.0});
  return spec;
}

ControllerFactory by_name(std::string name) {
  return [name](int robot, const control::TeamSpec& team) {
    return control::make_controller(name, robot, team);
  };
}

TEST(Simulation, DistributedCbfCrossesWithoutCollisions) {
  const SimulationSpec spec = square_team();
  const RunRecord record = run_simulation(spec, by_name("distributed_cbf"));
  const metrics::RunMetrics m = metrics::compute_metrics(spec, record, "distributed_cbf");
  EXPECT_EQ(m.steps, spec.steps);
  EXPECT_EQ(m.collisions, 0);
  EXPECT_GT(m.min_robot_robot_distance_m, 0.0);
  EXPECT_GT(m.min_robot_obstacle_distance_m, 0.0);
  EXPECT_GT(record.messages_delivered, 0);
}

TEST(Simulation, SameSeedSameTrajectory) {
  SimulationSpec spec = square_team();
  spec.steps = 200;
  spec.network.drop_probability = 0.2;
  const RunRecord a = run_simulation(spec, by_name("distributed_cbf"));
  const RunRecord b = run_simulation(spec, by_name("distributed_cbf"));
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    for (std::size_t i = 0; i < a.samples[k].size(); ++i) {
      ASSERT_EQ(a.samples[k][i].pose.position_m, b.samples[k][i].pose.position_m) << k;
    }
  }
  EXPECT_EQ(a.messages_lost, b.messages_lost);
  EXPECT_GT(a.messages_lost, 0);
}

TEST(Simulation, StopsAtGoalWhenAsked) {
  SimulationSpec spec = square_team();
  spec.obstacles.clear();
  spec.stop_at_goal = true;
  spec.steps = 2000;
  const RunRecord record = run_simulation(spec, by_name("distributed_cbf"));
  EXPECT_EQ(record.stop, StopReason::GoalReached);
  EXPECT_LT(record.samples.size(), 2000U);
  const metrics::RunMetrics m = metrics::compute_metrics(spec, record, "distributed_cbf");
  EXPECT_TRUE(m.reached_goal);
  EXPECT_NEAR(*m.time_to_goal_s, record.time_s.back(), 1e-12);
}

TEST(Simulation, DetectsDeadlockBehindAWall) {
  // One robot, goal straight behind a wide wall: the CBF-QP drives it to a standstill.
  SimulationSpec spec;
  spec.name = "wall";
  spec.steps = 1000;
  spec.team.formation_offsets_m = {Vec2::Zero()};
  spec.team.goal_m = Vec2(2.0, 0.0);
  spec.starts = {Pose2{}};
  spec.obstacles.emplace_back(geometry::Polygon({{0.5, -3.0}, {0.7, -3.0}, {0.7, 3.0}, {0.5, 3.0}}),
                              Fixed{});
  const RunRecord record = run_simulation(spec, by_name("distributed_cbf"));
  EXPECT_EQ(record.stop, StopReason::Deadlock);
  const metrics::RunMetrics m = metrics::compute_metrics(spec, record, "distributed_cbf");
  EXPECT_TRUE(m.deadlock);
  EXPECT_FALSE(m.reached_goal);
  EXPECT_GT(m.min_robot_obstacle_distance_m, 0.0);
}

TEST(Simulation, UnicyclesStayInsideWheelLimits) {
  SimulationSpec spec = square_team();
  spec.dynamics = Dynamics::Unicycle;
  spec.steps = 300;
  const RunRecord record = run_simulation(spec, by_name("distributed_cbf"));
  const double wheel_limit_mps = spec.unicycle.wheel_radius_m * spec.unicycle.max_wheel_speed_radps;
  for (std::size_t k = 1; k < record.samples.size(); ++k) {
    for (std::size_t i = 0; i < record.samples[k].size(); ++i) {
      const double moved =
          (record.samples[k][i].pose.position_m - record.samples[k - 1][i].pose.position_m).norm();
      ASSERT_LE(moved, wheel_limit_mps * spec.dt_s + 1e-12);
    }
  }
  const metrics::RunMetrics m = metrics::compute_metrics(spec, record, "distributed_cbf");
  EXPECT_EQ(m.collisions, 0);
}

TEST(Simulation, RejectsInconsistentSpecs) {
  SimulationSpec spec = square_team();
  spec.starts.pop_back();
  EXPECT_THROW((void)run_simulation(spec, by_name("distributed_cbf")), Error);
  spec = square_team();
  spec.dt_s = 0.0;
  EXPECT_THROW((void)run_simulation(spec, by_name("distributed_cbf")), Error);
}

}  // namespace
}  // namespace safeform::sim
