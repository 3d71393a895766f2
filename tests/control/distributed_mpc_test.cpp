// distributed_mpc's condensed QP on hand-computed cases (baselines.md §3): the plan it sends, the
// obstacle and robot rows, the plan's consistency with its own rows, and the fallbacks.
#include "safeform/control/distributed_mpc.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "safeform/core/error.hpp"

namespace safeform::control {
namespace {

TeamSpec solo_team() {
  TeamSpec team;
  team.formation_offsets_m = {Vec2::Zero()};
  team.goal_m = Vec2(1.0, 0.0);
  team.robot_radius_m = 0.045;
  team.max_speed_mps = 0.2;
  return team;
}

constexpr int kSpeedRows = 8;

// A static 0.2 m square 0.3 m ahead (east) of a robot at the origin, known exactly.
std::vector<ObstacleEstimate> block_ahead() {
  return {{geometry::Polygon({{0.3, -0.1}, {0.5, -0.1}, {0.5, 0.1}, {0.3, 0.1}}), Vec2::Zero(),
           Vec2::Zero(), 0.0, 1.0}};
}

TEST(DistributedMpc, PlansTowardTheGoalWithinTheSpeedLimitAndSendsThePlan) {
  DistributedMpc controller(0, solo_team());
  AgentInput in;
  in.self.position_m = Vec2::Zero();
  in.time_s = 2.0;
  AgentOutput out;
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  EXPECT_GT(out.command_mps.x(), 0.15);
  EXPECT_NEAR(out.command_mps.y(), 0.0, 1e-9);
  EXPECT_LE(out.command_mps.norm(), 0.2 + 1e-9);
  ASSERT_EQ(out.outbox.payload.size(), 1U + 2U * 15U);
  EXPECT_EQ(out.outbox.payload[0], 2.0);  // the plan's time, then p_1..p_N
  const Eigen::VectorXd& plan = controller.plan_m();
  EXPECT_NEAR(plan[0], 0.1 * out.command_mps.x(), 1e-12);
  EXPECT_DOUBLE_EQ(out.outbox.payload[1], plan[0]);
  EXPECT_EQ(controller.row_count(), kSpeedRows * 15);
  EXPECT_EQ(out.safety_slack_m, 0.0);
}

TEST(DistributedMpc, ObstacleRowsAreTheLinearisedSignedDistance) {
  DistributedMpc controller(0, solo_team());
  const std::vector<ObstacleEstimate> obstacles = block_ahead();
  AgentInput in;
  in.self.position_m = Vec2::Zero();
  in.obstacles = obstacles;
  AgentOutput out;
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  ASSERT_EQ(controller.row_count(), kSpeedRows * 15 + 15);
  // No previous plan: linearised at p̄_k = p_0, n = (−1, 0), sd = 0.3; clearance 0.125.
  // Row k: Ts Σ_{l<k} nᵀu_l + s_o ≥ 0.125 − 0.3.
  const qp::RowMatrix& a = controller.rows();
  for (int k = 1; k <= 15; ++k) {
    const int r = kSpeedRows * 15 + k - 1;
    for (int l = 0; l < 15; ++l) {
      EXPECT_NEAR(a(r, 2 * l), l < k ? -0.1 : 0.0, 1e-12) << k << " " << l;
      EXPECT_NEAR(a(r, 2 * l + 1), 0.0, 1e-12);
    }
    EXPECT_EQ(a(r, 30), 0.0);  // robot slack
    EXPECT_EQ(a(r, 31), 1.0);  // obstacle slack
    EXPECT_NEAR(controller.rhs()[r], 0.125 - 0.3, 1e-12);
  }
  // The plan keeps every predicted position clear of the obstacle without slack.
  EXPECT_NEAR(controller.slack_m(), 0.0, 1e-12);
  for (int k = 0; k < 15; ++k) EXPECT_LE(controller.plan_m()[2 * k], 0.3 - 0.125 + 1e-9);
}

TEST(DistributedMpc, RobotRowsSplitTheDistanceAtTheMidpoint) {
  TeamSpec team = solo_team();
  team.formation_offsets_m = {Vec2::Zero(), Vec2(0.5, 0.0)};
  DistributedMpc controller(0, team);
  const std::vector<Vec2> sensed{Vec2(0.3, 0.0)};  // no message: it is assumed to stay there
  AgentInput in;
  in.self.position_m = Vec2::Zero();
  in.sensed_robots_m = sensed;
  AgentOutput out;
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  ASSERT_EQ(controller.row_count(), kSpeedRows * 15 + 15);
  // n = (−1, 0), m = (0.15, 0): −p_k,x ≥ D_s/2 − 0.15 − s_r, i.e. p_k,x ≤ 0.1 + s_r.
  const int r = kSpeedRows * 15;
  EXPECT_NEAR(controller.rows()(r, 0), -0.1, 1e-12);
  EXPECT_EQ(controller.rows()(r, 30), 1.0);
  EXPECT_NEAR(controller.rhs()[r], 0.05 - 0.15, 1e-12);
  for (int k = 0; k < 15; ++k) EXPECT_LE(controller.plan_m()[2 * k], 0.1 + 1e-9);
}

TEST(DistributedMpc, DiscreteCbfRowsChainConsecutiveSteps) {
  DistributedMpcParams params;
  params.discrete_cbf = true;
  params.cbf_decay = 0.5;
  DistributedMpc controller(0, solo_team(), params);
  const std::vector<ObstacleEstimate> obstacles = block_ahead();
  AgentInput in;
  in.self.position_m = Vec2::Zero();
  in.obstacles = obstacles;
  AgentOutput out;
  ASSERT_EQ(controller.step(in, out), StepStatus::Ok);
  // h_k = 0.3 − 0.125 − p_k,x. Row k = 2: h_2 − 0.5 h_1 ≥ −s:
  // −Ts(u_0 + u_1) + 0.5 Ts u_0 ≥ −0.175 + 0.5·0.175.
  const int r = kSpeedRows * 15 + 1;
  EXPECT_NEAR(controller.rows()(r, 0), -0.1 + 0.05, 1e-12);
  EXPECT_NEAR(controller.rows()(r, 2), -0.1, 1e-12);
  EXPECT_NEAR(controller.rhs()[r], -0.175 + 0.5 * 0.175, 1e-12);
  // The first row bounds the first step by h_0: h_1 ≥ 0.5 h_0.
  EXPECT_NEAR(controller.rhs()[r - 1], -0.175 + 0.5 * 0.175, 1e-12);
  EXPECT_LE(controller.plan_m()[0], 0.175 - 0.5 * 0.175 + 1e-9);
}

TEST(DistributedMpc, NonFiniteInputIsReportedAndRejectedParametersThrow) {
  DistributedMpc controller(0, solo_team());
  AgentInput in;
  in.self.position_m = Vec2(std::nan(""), 0.0);
  AgentOutput out;
  EXPECT_EQ(controller.step(in, out), StepStatus::InvalidInput);
  EXPECT_EQ(out.command_mps, Vec2::Zero());
  DistributedMpcParams params;
  params.horizon_steps = 0;
  EXPECT_THROW(DistributedMpc(0, solo_team(), params), Error);
}

}  // namespace
}  // namespace safeform::control
