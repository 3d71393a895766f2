// rigid_elastic's QP rows on hand-computed cases (baselines.md §1), its stop-on-infeasible rule,
// the tolerance update and what it broadcasts.
#include "safeform/control/rigid_elastic.hpp"

#include <gtest/gtest.h>

#include "safeform/core/error.hpp"

namespace safeform::control {
namespace {

// Robot 0 at the origin; its only formation neighbour, robot 1, 0.45 m east (desired 0.4 m).
TeamSpec pair_team() {
  TeamSpec team;
  team.formation_offsets_m = {Vec2(-0.2, 0.0), Vec2(0.2, 0.0)};
  team.formation_edges = {{0, 1}};
  team.goal_m = Vec2(1.0, 0.0);
  team.robot_radius_m = 0.045;
  team.max_speed_mps = 0.2;
  return team;
}

struct Step {
  std::vector<NeighborMessage> inbox;
  std::vector<Vec2> scan;
  AgentInput in;
  AgentOutput out;
  explicit Step(double neighbor_tolerance_m = 0.05) {
    NeighborMessage m;
    m.sender = 1;
    m.position_m = Vec2(0.45, 0.0);
    m.payload = {0.0, neighbor_tolerance_m};  // (robot 0, ε_10)
    inbox.push_back(m);
    scan = {Vec2(0.0, 0.3), Vec2(0.0, -1.0)};
    in.robot = 0;
    in.self.position_m = Vec2::Zero();
    in.inbox = inbox;
    in.scan_points_m = scan;
  }
};

TEST(RigidElastic, ElasticRowsMatchHandComputedBarriers) {
  RigidElastic controller(0, pair_team());
  Step s;
  ASSERT_EQ(controller.step(s.in, s.out), StepStatus::Ok);
  ASSERT_EQ(controller.row_count(), 5);
  const qp::RowMatrix& a = controller.rows();
  const Eigen::VectorXd& b = controller.rhs();
  // p_ij = (−0.45, 0), d = 0.4, E = 0.05 + 0.05.
  // Upper: −2p_ijᵀu + 2(d + E)v ≥ −20((d + E)² − ‖p_ij‖²) = −20(0.25 − 0.2025).
  EXPECT_NEAR(a(0, 0), 0.9, 1e-12);
  EXPECT_NEAR(a(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(a(0, 2), 1.0, 1e-12);
  EXPECT_NEAR(b[0], -0.95, 1e-12);
  // Lower: 2p_ijᵀu + 2(d − E)v ≥ −20(‖p_ij‖² − (d − E)²) = −20(0.2025 − 0.09).
  EXPECT_NEAR(a(1, 0), -0.9, 1e-12);
  EXPECT_NEAR(a(1, 2), 0.6, 1e-12);
  EXPECT_NEAR(b[1], -2.25, 1e-12);
  // Ceiling −v ≥ −20(0.2 − 0.1); floor v ≥ −20·0.05.
  EXPECT_NEAR(a(2, 2), -1.0, 1e-12);
  EXPECT_NEAR(b[2], -2.0, 1e-12);
  EXPECT_NEAR(a(3, 2), 1.0, 1e-12);
  EXPECT_NEAR(b[3], -1.0, 1e-12);
  // One hit in the active band: (0, 0.3), h = 0.09 − 0.125² = 0.074375; the hit at 1 m has
  // h = 0.984 > h_min + κ. Row 2(p − o)ᵀu ≥ −200 h_min³.
  EXPECT_NEAR(a(4, 0), 0.0, 1e-12);
  EXPECT_NEAR(a(4, 1), -0.6, 1e-12);
  EXPECT_NEAR(a(4, 2), 0.0, 1e-12);
  const double h = 0.09 - 0.125 * 0.125;
  EXPECT_NEAR(b[4], -200.0 * h * h * h, 1e-12);
  // The command stays in the box.
  EXPECT_LE(s.out.command_mps.cwiseAbs().maxCoeff(), 0.2 + 1e-12);
}

TEST(RigidElastic, RigidRowsAreCubicWithAFixedTolerance) {
  RigidElasticParams params;
  params.elastic = false;
  RigidElastic controller(0, pair_team(), params);
  Step s(0.05);
  ASSERT_EQ(controller.step(s.in, s.out), StepStatus::Ok);
  ASSERT_EQ(controller.row_count(), 3);  // upper, lower, one obstacle hit
  EXPECT_EQ(controller.rows().cols(), 2);
  // E = 0.05 + 0.05 (the rigid ε on both sides); γ = 2000, q = 3.
  const double hu = 0.25 - 0.2025;
  const double hl = 0.2025 - 0.09;
  EXPECT_NEAR(controller.rhs()[0], -2000.0 * hu * hu * hu, 1e-12);
  EXPECT_NEAR(controller.rhs()[1], -2000.0 * hl * hl * hl, 1e-12);
  EXPECT_EQ(controller.tolerances_m(), std::vector<double>{0.05});
}

TEST(RigidElastic, TolerancesIntegrateTheDecidedRateAndAreBroadcast) {
  RigidElastic controller(0, pair_team());
  Step s;
  ASSERT_EQ(controller.step(s.in, s.out), StepStatus::Ok);
  EXPECT_DOUBLE_EQ(controller.tolerances_m()[0], 0.05);  // the first step has no Δt
  s.in.time_s = 0.1;
  ASSERT_EQ(controller.step(s.in, s.out), StepStatus::Ok);
  // Nominal rate −k_ε ε = −0.035 m/s; no row binds v here, so ε falls by 0.0035 m.
  EXPECT_NEAR(controller.tolerances_m()[0], 0.05 - 0.1 * 0.7 * 0.05, 1e-9);
  ASSERT_EQ(s.out.outbox.payload.size(), 2U);
  EXPECT_EQ(s.out.outbox.payload[0], 1.0);
  EXPECT_DOUBLE_EQ(s.out.outbox.payload[1], controller.tolerances_m()[0]);
}

TEST(RigidElastic, StopsOnAnInfeasibleQp) {
  RigidElastic controller(0, pair_team());
  Step s;
  // Hits 5 cm either side: h_min < 0, so both rows demand moving away from both at once.
  s.scan = {Vec2(0.05, 0.0), Vec2(-0.05, 0.0)};
  s.in.scan_points_m = s.scan;
  s.in.time_s = 0.0;
  ASSERT_EQ(controller.step(s.in, s.out), StepStatus::SafeFallback);
  EXPECT_EQ(s.out.command_mps, Vec2::Zero());
  s.in.time_s = 0.1;
  ASSERT_EQ(controller.step(s.in, s.out), StepStatus::SafeFallback);
  EXPECT_DOUBLE_EQ(controller.tolerances_m()[0], 0.05);  // v = 0: the tolerance holds
}

TEST(RigidElastic, RejectsInvalidParameters) {
  RigidElasticParams params;
  params.initial_tolerance_m = 0.15;  // two halves above the 0.2 m ceiling
  EXPECT_THROW(RigidElastic(0, pair_team(), params), Error);
  EXPECT_THROW(RigidElastic(2, pair_team()), Error);
}

}  // namespace
}  // namespace safeform::control
