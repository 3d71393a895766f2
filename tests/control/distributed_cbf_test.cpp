#include "safeform/control/distributed_cbf.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "safeform/control/registry.hpp"
#include "safeform/core/error.hpp"

namespace safeform::control {
namespace {

TeamSpec two_robots() {
  TeamSpec team;
  team.formation_offsets_m = {Vec2(-0.2, 0.0), Vec2(0.2, 0.0)};
  team.formation_edges = {{0, 1}};
  team.goal_m = Vec2(1.0, 0.0);
  team.robot_radius_m = 0.05;
  team.max_speed_mps = 0.2;
  return team;
}

TEST(DistributedCbf, RowsMatchHandComputedBarriers) {
  DistributedCbf controller(0, two_robots());
  const std::vector<Vec2> sensed{{0.3, 0.0}, {5.0, 0.0}};  // the second is beyond R_c = 1 m
  const std::vector<ObstacleEstimate> obstacles{
      {geometry::Polygon({{0.0, 0.5}, {1.0, 0.5}, {1.0, 1.0}, {0.0, 1.0}}), Vec2::Zero(),
       Vec2::Zero(), 0.01, 1.0}};
  AgentInput in;
  in.robot = 0;
  in.self.position_m = Vec2(0.0, 0.0);
  in.sensed_robots_m = sensed;
  in.obstacles = obstacles;
  AgentOutput out;
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  const qp::RowMatrix& a = controller.rows();
  const Eigen::VectorXd& b = controller.rhs();
  ASSERT_EQ(out.qp_rows, 2 + 8);
  // Pair: p_ij = (−0.3, 0), h = 0.09 − 0.0225 = 0.0675; row 2p_ijᵀu ≥ −50 h³.
  EXPECT_DOUBLE_EQ(a(0, 0), -0.6);
  EXPECT_DOUBLE_EQ(a(0, 1), 0.0);
  EXPECT_NEAR(b[0], -50.0 * std::pow(0.0675, 3), 1e-15);
  // Obstacle: sd = 0.5, gradient (0, −1); h = 0.5 − 0.05 − 0.08 − 0.01 = 0.36; row ≥ −5 h.
  EXPECT_DOUBLE_EQ(a(1, 0), 0.0);
  EXPECT_DOUBLE_EQ(a(1, 1), -1.0);
  EXPECT_NEAR(b[1], -5.0 * 0.36, 1e-15);
  // Nominal towards the slot (0.8, 0), saturated at 0.15 m/s.
  EXPECT_TRUE(controller.nominal_mps().isApprox(Vec2(0.15, 0.0)));
  // The pair row binds: 2·(−0.3)·u_x ≥ −50·0.0675³ → u_x ≤ 0.02563.
  EXPECT_NEAR(out.command_mps.x(), 50.0 * std::pow(0.0675, 3) / 0.6, 1e-12);
  EXPECT_NEAR(out.command_mps.y(), 0.0, 1e-12);
}

TEST(DistributedCbf, SpeedStaysInsideTheLimit) {
  TeamSpec team = two_robots();
  team.goal_m = Vec2(10.0, 7.0);
  DistributedCbfParams params;
  params.nominal_speed_mps = 1.0;  // nominal above the limit: the octagon must clip it
  DistributedCbf controller(0, team, params);
  AgentInput in;
  AgentOutput out;
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  EXPECT_LE(out.command_mps.norm(), team.max_speed_mps + 1e-12);
  EXPECT_GE(out.command_mps.norm(), team.max_speed_mps * std::cos(std::numbers::pi / 8) - 1e-12);
}

TEST(DistributedCbf, InfeasibleQpStops) {
  // Inside the margin of two facing walls: each row demands moving away from its wall.
  DistributedCbf controller(0, two_robots());
  const std::vector<ObstacleEstimate> walls{
      {geometry::Polygon({{-1.0, 0.05}, {1.0, 0.05}, {1.0, 0.5}, {-1.0, 0.5}}), Vec2::Zero(),
       Vec2::Zero(), 0, 1},
      {geometry::Polygon({{-1.0, -0.5}, {1.0, -0.5}, {1.0, -0.05}, {-1.0, -0.05}}), Vec2::Zero(),
       Vec2::Zero(), 0, 1}};
  AgentInput in;
  in.obstacles = walls;
  AgentOutput out;
  EXPECT_EQ(controller.step(in, out), StepStatus::SafeFallback);
  EXPECT_EQ(out.qp_status, qp::QpStatus::Infeasible);
  EXPECT_EQ(out.command_mps, Vec2::Zero());
}

TEST(DistributedCbf, ManyNeighboursGrowTheWorkspace) {
  TeamSpec team;
  team.goal_m = Vec2(5, 0);
  for (int i = 0; i < 100; ++i) team.formation_offsets_m.emplace_back(0.0, 0.3 * i);
  DistributedCbfParams params;
  params.reserved_rows = 4;
  team.communication_range_m = 100.0;
  DistributedCbf controller(0, team, params);
  std::vector<Vec2> sensed;
  for (int i = 1; i < 100; ++i) sensed.emplace_back(0.0, 0.3 * i);
  AgentInput in;
  in.sensed_robots_m = sensed;
  AgentOutput out;
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  EXPECT_EQ(out.qp_rows, 99 + 8);
}

TEST(DistributedCbf, RejectsBadConfigurationAndInput) {
  EXPECT_THROW(DistributedCbf(2, two_robots()), Error);
  DistributedCbfParams params;
  params.pair_gain = 0.0;
  EXPECT_THAT([&] { DistributedCbf(0, two_robots(), params); },
              ::testing::ThrowsMessage<Error>(::testing::HasSubstr("pair_gain must be > 0")));
  DistributedCbf controller(0, two_robots());
  AgentInput in;
  in.self.position_m = Vec2(std::nan(""), 0.0);
  AgentOutput out;
  EXPECT_EQ(controller.step(in, out), StepStatus::InvalidInput);
}

// A caller's nominal velocity (the Robotarium's dxi) replaces the slot-goal one, saturated at
// v_max rather than at nominal_speed_mps; a teammate's row still filters it. The controllers
// that do not take one refuse it (composed takes one: composed_test.cpp).
TEST(DistributedCbf, FiltersACallersNominalVelocity) {
  DistributedCbf controller(0, two_robots());
  EXPECT_TRUE(controller.takes_nominal());
  AgentInput in;
  in.robot = 0;
  in.self.position_m = Vec2(0.0, 0.0);
  in.nominal_mps = Vec2(0.0, 0.18);  // away from the goal, above nominal_speed_mps
  AgentOutput out;
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  EXPECT_TRUE(controller.nominal_mps().isApprox(Vec2(0.0, 0.18)));
  EXPECT_TRUE(out.command_mps.isApprox(Vec2(0.0, 0.18), 1e-12));
  in.nominal_mps = Vec2(0.0, 0.5);  // above v_max: saturated there, then inside the octagon
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  EXPECT_TRUE(controller.nominal_mps().isApprox(Vec2(0.0, 0.2)));
  EXPECT_LE(out.command_mps.norm(), 0.2 + 1e-12);
  // Toward a teammate 0.16 m away: its row 2p_ijᵀu ≥ −50 h³ binds.
  const std::vector<Vec2> sensed{{0.16, 0.0}};
  in.sensed_robots_m = sensed;
  in.nominal_mps = Vec2(0.15, 0.0);
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  const double h = 0.16 * 0.16 - 0.15 * 0.15;
  EXPECT_NEAR(-0.32 * out.command_mps.x(), -50.0 * h * h * h, 1e-12);
  in.nominal_mps = Vec2(std::nan(""), 0.0);
  EXPECT_EQ(controller.step(in, out), StepStatus::InvalidInput);
  for (const char* name : {"rigid_elastic", "distributed_mpc"}) {
    const std::unique_ptr<Controller> other = make_controller(name, 0, two_robots(), {});
    EXPECT_FALSE(other->takes_nominal()) << name;
    AgentInput wanted;
    wanted.robot = 0;
    wanted.self.position_m = Vec2(-0.2, 0.0);
    wanted.nominal_mps = Vec2(0.1, 0.0);
    EXPECT_EQ(other->step(wanted, out), StepStatus::InvalidInput) << name;
    EXPECT_EQ(out.command_mps, Vec2::Zero()) << name;
  }
}

TEST(ControllerRegistry, BuildsByNameAndListsValidNames) {
  EXPECT_EQ(make_controller("distributed_cbf", 0, two_robots())->name(), "distributed_cbf");
  EXPECT_EQ(make_controller("composed", 0, two_robots())->name(), "composed");
  EXPECT_THAT([] { (void)make_controller("nope", 0, two_robots()); },
              ::testing::ThrowsMessage<Error>(::testing::HasSubstr(
                  "unknown controller 'nope'; valid controllers: composed, distributed_cbf")));
  EXPECT_EQ(to_string(StepStatus::SafeFallback), "safe_fallback");
}

}  // namespace
}  // namespace safeform::control
