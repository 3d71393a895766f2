// The composed CBF-CLF-QP: QP rows on hand-computed cases, both assemblies, mode selection from
// the tree (including an edited XML threshold), tolerance agreement, slack → recovery → nominal,
// the infeasible fallback, and a deadlock the plain CBF-QP cannot leave.
#include "safeform/control/composed.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>

#include "safeform/control/registry.hpp"
#include "safeform/core/error.hpp"
#include "safeform/metrics/metrics.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::control {
namespace {

using ::testing::HasSubstr;

// Robot 0 at the origin, robot 1 at its formation distance 0.4 m to the east; goal 2 m east.
TeamSpec pair_team() {
  TeamSpec team;
  team.formation_offsets_m = {Vec2(0.0, 0.0), Vec2(0.4, 0.0)};
  team.formation_edges = {{0, 1}};
  team.goal_m = Vec2(2.0, 0.0);
  team.robot_radius_m = 0.05;
  team.max_speed_mps = 0.2;
  team.communication_range_m = 1.0;
  return team;
}

NeighborMessage message_from_1(double stamp_s, std::vector<double> payload = {}) {
  return {1, stamp_s, Vec2(0.4, 0.0), Vec2::Zero(), std::move(payload)};
}

const geometry::Polygon kNorthBlock({{0.0, 0.5}, {1.0, 0.5}, {1.0, 1.0}, {0.0, 1.0}});

struct Step {
  std::vector<ObstacleEstimate> obstacles;
  std::vector<NeighborMessage> inbox;
  std::vector<Vec2> sensed;
  AgentOutput out;
  StepStatus status = StepStatus::Ok;

  StepStatus run(ComposedController& c, double t, const Vec2& p = Vec2::Zero()) {
    AgentInput in;
    in.robot = 0;
    in.time_s = t;
    in.self.position_m = p;
    in.obstacles = obstacles;
    in.inbox = inbox;
    in.sensed_robots_m = sensed;
    status = c.step(in, out);
    return status;
  }
};

Step free_step() {
  Step s;
  s.obstacles = {{kNorthBlock, Vec2::Zero(), Vec2::Zero(), 0.0, 1.0}};
  s.inbox = {message_from_1(0.0)};
  s.sensed = {Vec2(0.4, 0.0)};
  return s;
}

double gate(double h, const ComposedParams& p) {
  const double scaled = 2.0 / (1.0 + std::exp(-p.sigmoid_steepness_per_m * h)) - 1.0;
  if (scaled <= p.gate_lower) return 0.0;
  if (scaled >= p.gate_upper) return 1.0;
  const double s = (scaled - p.gate_lower) / (p.gate_upper - p.gate_lower);
  return 3 * s * s - 2 * s * s * s;
}

// ComposedParams::max_robot_rows: rows for the nearest sensed robots only, in sensed order, and
// for every robot within the guard band (d_min + 4 v_max dt: two control periods at v_max each)
// whatever the cap; none dropped on the first step (no control period yet) or with no cap.
// Given a caller's nominal velocity (a Robotarium script's dxi) composed filters it: alone and
// clear it returns it (saturated at v_max), with no goal CLF row and never the stop mode, even at
// its slot goal; a teammate's pair row bends it by a multiple of that row's gradient only; a
// NaN nominal is invalid input.
TEST(Composed, FiltersACallersNominalVelocity) {
  TeamSpec alone;
  alone.formation_offsets_m = {Vec2::Zero(), Vec2(2.0, 2.0)};
  alone.goal_m = Vec2::Zero();  // robot 0 starts at its slot goal
  alone.robot_radius_m = 0.05;
  alone.max_speed_mps = 0.2;
  alone.communication_range_m = 1.0;
  ComposedController c(0, alone);
  EXPECT_TRUE(c.takes_nominal());
  AgentInput in;
  in.robot = 0;
  in.nominal_mps = Vec2(0.05, -0.12);
  AgentOutput out;
  for (int k = 0; k < 3; ++k) {
    in.time_s = 0.1 * k;
    ASSERT_EQ(c.step(in, out), StepStatus::Ok);
    EXPECT_NEAR((out.command_mps - *in.nominal_mps).norm(), 0.0, 1e-12) << k;
    EXPECT_NE(out.mode, "stop");
    for (const RowInfo& row : c.row_info()) EXPECT_NE(row.level, RowLevel::Goal);
  }
  in.nominal_mps = Vec2(0.0, 0.5);  // above v_max: saturated there
  ASSERT_EQ(c.step(in, out), StepStatus::Ok);
  EXPECT_TRUE(c.nominal_mps().isApprox(Vec2(0.0, 0.2), 1e-12));
  EXPECT_LE(out.command_mps.norm(), 0.2 + 1e-9);

  // Straight at a teammate 0.2 m east: u = u_nom + λ∇h, λ > 0, on the pair row's boundary.
  const ComposedParams params;
  ComposedController d(0, alone);
  const std::vector<Vec2> sensed{{0.2, 0.0}};
  in.sensed_robots_m = sensed;
  in.time_s = 0.0;
  in.nominal_mps = Vec2(0.15, 0.01);
  ASSERT_EQ(d.step(in, out), StepStatus::Ok);
  const barrier::BarrierValue pair =
      barrier::pair_barrier(Vec2::Zero(), sensed[0], params.robot_distance_m);
  const Vec2 bend = out.command_mps - *in.nominal_mps;
  EXPECT_GT(bend.norm(), 1e-3);  // it did bend
  EXPECT_NEAR(bend.x() * pair.gradient.y() - bend.y() * pair.gradient.x(), 0.0, 1e-12);
  EXPECT_GT(bend.dot(pair.gradient), 0.0);
  // The pair row is active: the command is on its boundary (a KKT point with that row alone).
  const auto row = std::find_if(d.row_info().begin(), d.row_info().end(),
                                [](const RowInfo& r) { return r.robot; });
  ASSERT_NE(row, d.row_info().end());
  const auto r = static_cast<Eigen::Index>(row - d.row_info().begin());
  EXPECT_NEAR(d.rows()(r, 0) * out.command_mps.x() + d.rows()(r, 1) * out.command_mps.y(),
              d.rhs()(r), 1e-9);
  EXPECT_NEAR(d.rows()(r, 0) * pair.gradient.y() - d.rows()(r, 1) * pair.gradient.x(), 0.0, 1e-12);

  in.nominal_mps = Vec2(std::nan(""), 0.0);
  EXPECT_EQ(d.step(in, out), StepStatus::InvalidInput);
}

TEST(Composed, CapsRobotRowsAtTheNearestAndKeepsTheGuardBand) {
  const auto robot_rows = [](const ComposedController& c) {
    std::vector<int> sensed;
    for (const RowInfo& info : c.row_info()) {
      if (info.level == RowLevel::Safety && info.robot) sensed.push_back(info.index);
    }
    return sensed;
  };
  // Ten robots within R_c = 1 m, farthest first; the last three inside the guard band
  // 0.15 + 4 · 0.2 · 0.1 = 0.23 m, one more beyond R_c.
  Step s;
  for (const double d : {0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.21, 0.2, 0.19, 1.2}) {
    const double angle = 10.0 * d;
    s.sensed.emplace_back(d * std::cos(angle), d * std::sin(angle));
  }
  for (const int cap : {0, 2, 5}) {
    ComposedParams params;
    params.max_robot_rows = cap;
    ComposedController c(0, pair_team(), params);
    s.inbox = {message_from_1(0.0)};
    (void)s.run(c, 0.0);
    EXPECT_EQ(robot_rows(c), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9})) << cap;
    s.inbox = {message_from_1(0.1)};
    (void)s.run(c, 0.1);
    const std::vector<int> expected = cap == 0   ? std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}
                                      : cap == 2 ? std::vector<int>{7, 8, 9}
                                                 : std::vector<int>{5, 6, 7, 8, 9};
    EXPECT_EQ(robot_rows(c), expected) << cap;
  }
  ComposedParams bad;
  bad.max_robot_rows = -1;
  EXPECT_THROW(ComposedController(0, pair_team(), bad), Error);
}

TEST(Composed, RowsMatchHandComputedBarriers) {
  const ComposedParams params;
  ComposedController c(0, pair_team(), params);
  Step s = free_step();
  ASSERT_EQ(s.run(c, 0.0), StepStatus::Ok);
  EXPECT_EQ(c.mode(), ComposedMode::Nominal);
  EXPECT_EQ(s.out.mode, "nominal");
  const auto a = c.rows();
  const auto b = c.rhs();
  const auto& info = c.row_info();
  ASSERT_EQ(a.rows(), 14);  // obstacle, robot, link, 2 tube, CLF, 8 speed
  // H1 obstacle: h = 0.5 − (0.05 + 0.08) = 0.37, ∇h = (0, −1), static: b = −γ_stat h.
  EXPECT_EQ(info[0].level, RowLevel::Safety);
  EXPECT_FALSE(info[0].robot);
  EXPECT_NEAR(info[0].h, 0.37, 1e-12);
  EXPECT_NEAR(a(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(a(0, 1), -1.0, 1e-12);
  EXPECT_NEAR(b[0], -params.static_obstacle_gain * 0.37, 1e-12);
  // H1 robot: h = 0.16 − 0.15², ∇h = 2(p − p_j) = (−0.8, 0), half share of −γ h.
  const double h_pair = 0.16 - 0.0225;
  EXPECT_TRUE(info[1].robot);
  EXPECT_NEAR(a(1, 0), -0.8, 1e-12);
  EXPECT_NEAR(b[1], 0.5 * (-params.robot_gain * h_pair), 1e-12);
  EXPECT_EQ(a(1, 2) + a(1, 3) + a(1, 4), 0.0);  // hard: no slack
  // The gates from the composed levels.
  const double lse_arg =
      std::exp(-params.sharpness_per_m * 0.37) + std::exp(-params.sharpness_per_m * h_pair / 0.3);
  const double h1 = -std::log(lse_arg) / params.sharpness_per_m;
  EXPECT_NEAR(c.level_values()[0], h1, 1e-12);
  const double link_range = 1.0 - params.connectivity_margin_m;
  const double h2 = (link_range * link_range - 0.16) / (2 * link_range);
  EXPECT_NEAR(c.level_values()[1], h2, 1e-12);
  const double g1 = gate(h1, params);
  const double g12 = g1 * gate(h2, params);
  // H2 link: h = R² − ‖p_ij‖², ∇h = (0.8, 0), gated, slack δ₂.
  EXPECT_EQ(info[2].level, RowLevel::Connectivity);
  EXPECT_NEAR(a(2, 0), g1 * 0.8, 1e-12);
  EXPECT_EQ(a(2, 2), 1.0);
  EXPECT_NEAR(b[2], g1 * 0.5 * (-params.connectivity_gain * (link_range * link_range - 0.16)),
              1e-12);
  // H3 tube: upper (0.45² − 0.16, ∇ = (0.8, 0)) and lower (0.16 − 0.35², ∇ = (−0.8, 0)), δ₃.
  EXPECT_TRUE(info[3].upper);
  EXPECT_NEAR(a(3, 0), g12 * 0.8, 1e-12);
  EXPECT_EQ(a(3, 3), 1.0);
  EXPECT_NEAR(b[3], g12 * 0.5 * (-params.formation_gain * (0.2025 - 0.16)), 1e-12);
  EXPECT_FALSE(info[4].upper);
  EXPECT_NEAR(a(4, 0), -g12 * 0.8, 1e-12);
  EXPECT_NEAR(b[4], g12 * 0.5 * (-params.formation_gain * (0.16 - 0.1225)), 1e-12);
  // CLF (eq. 20): V = 4, ∇V = (−4, 0): 4 u_x + δ_clf ≥ α V with the tree's α = 0.5.
  EXPECT_EQ(info[5].level, RowLevel::Goal);
  EXPECT_NEAR(a(5, 0), 4.0, 1e-12);
  EXPECT_EQ(a(5, 4), 1.0);
  EXPECT_NEAR(b[5], 0.5 * 4.0, 1e-12);
  for (int r = 6; r < 14; ++r) EXPECT_EQ(info[static_cast<std::size_t>(r)].level, RowLevel::Speed);
  // The command satisfies every row (slacks included) and the speed limit.
  const Eigen::VectorXd& x = c.solution();
  EXPECT_TRUE(((a * x - b).array() >= -1e-9).all());
  EXPECT_LE(s.out.command_mps.norm(), 0.2 + 1e-12);
  EXPECT_GT(s.out.command_mps.x(), 0.0);  // heading for the goal
}

TEST(Composed, ComposedRowsAssemblyHasOneRowPerLevel) {
  ComposedParams params;
  params.compose_rows = true;
  ComposedController c(0, pair_team(), params);
  Step s = free_step();
  ASSERT_EQ(s.run(c, 0.0), StepStatus::Ok);
  const auto& info = c.row_info();
  ASSERT_EQ(c.rows().rows(), 12);  // H1, H2, H3, CLF, 8 speed
  EXPECT_EQ(info[0].level, RowLevel::Safety);
  EXPECT_EQ(info[0].index, -1);
  EXPECT_NEAR(info[0].h, c.level_values()[0], 1e-12);
  EXPECT_EQ(info[1].level, RowLevel::Connectivity);
  EXPECT_EQ(info[2].level, RowLevel::Formation);
  EXPECT_NEAR(info[2].h, c.level_values()[2], 1e-12);
  // The H1 row's gradient is the weighted sum of the primitives' (scaled) gradients.
  const double w_obstacle = std::exp(-params.sharpness_per_m * 0.37);
  const double w_robot = std::exp(-params.sharpness_per_m * (0.16 - 0.0225) / 0.3);
  const double sum = w_obstacle + w_robot;
  EXPECT_NEAR(c.rows()(0, 0), (w_robot / sum) * (-0.8 / 0.3), 1e-12);
  EXPECT_NEAR(c.rows()(0, 1), (w_obstacle / sum) * -1.0, 1e-12);
}

TEST(Composed, ObstacleTooCloseKeepsOnlySafety) {
  ComposedController c(0, pair_team());
  Step s = free_step();
  // Obstacle 0.14 m away: h = 0.14 − 0.13 = 0.01 < d_min = 0.02 of the tree.
  s.obstacles = {{kNorthBlock.transformed(Pose2{Vec2(0.0, -0.36), 0.0}), Vec2::Zero(), Vec2::Zero(),
                  0.0, 1.0}};
  ASSERT_EQ(s.run(c, 0.0), StepStatus::Ok);
  EXPECT_EQ(c.mode(), ComposedMode::Safety);
  for (const RowInfo& info : c.row_info()) {
    EXPECT_NE(info.level, RowLevel::Connectivity);
    EXPECT_NE(info.level, RowLevel::Formation);
  }
}

std::filesystem::path write_tree(const std::string& name, const std::string& xml) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << xml;
  return path;
}

TEST(Composed, EditedThresholdInACopyOfTheTreeChangesTheMode) {
  std::string xml(default_formation_tree_xml());
  const std::string from = R"(d_min="0.02")";
  const std::size_t at = xml.find(from);
  ASSERT_NE(at, std::string::npos);
  xml.replace(at, from.size(), R"(d_min="1.0")");
  ComposedParams params;
  params.tree_file = write_tree("safeform_edited_tree.xml", xml).string();
  ComposedController edited(0, pair_team(), params);
  ComposedController stock(0, pair_team());
  Step s = free_step();
  ASSERT_EQ(s.run(stock, 0.0), StepStatus::Ok);
  EXPECT_EQ(stock.mode(), ComposedMode::Nominal);
  ASSERT_EQ(s.run(edited, 0.0), StepStatus::Ok);
  EXPECT_EQ(edited.mode(), ComposedMode::Safety);  // 0.37 m is now "too close"
  std::filesystem::remove(params.tree_file);
}

TEST(Composed, BadTreeFileIsAnErrorWithItsLine) {
  ComposedParams params;
  // The tree `body` (lines 3 on, inside one <BehaviorTree>) is refused with `message`.
  const auto expect_refused = [&](const std::string& body, const std::string& message) {
    params.tree_file =
        write_tree("safeform_bad_tree.xml", "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"T\">\n" +
                                                body + "</BehaviorTree>\n</root>")
            .string();
    EXPECT_THAT([&] { ComposedController c(0, pair_team(), params); },
                ::testing::ThrowsMessage<Error>(HasSubstr(message)));
  };
  expect_refused("<IsObstacleTooClose dmin=\"0.1\"/>\n",
                 "safeform_bad_tree.xml:3: a port with name [dmin]");
  // Every number port has a range: a clearance of -1e308 m or a turn past a right angle is refused
  // at its line.
  expect_refused(
      "<Sequence>\n<IsObstacleTooClose d_min=\"-1e308\"/>\n<KeepRight/>\n</Sequence>\n",
      "safeform_bad_tree.xml:4: port [d_min] of IsObstacleTooClose: -1e308 is outside [0, inf)");
  expect_refused("<KeepRight max_turn_rad=\"2\"/>\n",
                 "safeform_bad_tree.xml:3: port [max_turn_rad] of KeepRight: 2 is outside [0, "
                 "1.5707963267948966]");
  params.tree_file = "/nonexistent/tree.xml";
  EXPECT_THROW(ComposedController(0, pair_team(), params), Error);
  std::filesystem::remove(std::filesystem::temp_directory_path() / "safeform_bad_tree.xml");
}

TEST(Composed, InvalidParametersAndInputs) {
  ComposedParams params;
  params.formation_slack_weight = 1.0;  // below the CLF weight: the hierarchy would invert
  EXPECT_THAT([&] { ComposedController c(0, pair_team(), params); },
              ::testing::ThrowsMessage<Error>(HasSubstr("formation_slack_weight")));
  EXPECT_THROW(ComposedController(5, pair_team()), Error);
  ComposedController c(0, pair_team());
  Step s = free_step();
  EXPECT_EQ(s.run(c, 0.0, Vec2(std::nan(""), 0.0)), StepStatus::InvalidInput);
  EXPECT_EQ(s.out.command_mps, Vec2::Zero());
}

TEST(Composed, NeighboursAgreeOnTheLargerTolerance) {
  ComposedController c(0, pair_team());
  Step s = free_step();
  // Robot 1 reports ε = 0.15 on edge (1, 0), constant.
  s.inbox = {message_from_1(0.0, {0.0, 1.0, 0.0, 0.15, 0.0})};
  ASSERT_EQ(s.run(c, 0.0), StepStatus::Ok);
  EXPECT_NEAR(c.formation_tolerance_m(1), 0.15, 1e-12);
  // Its own message carries the agreed value for the edge.
  ASSERT_EQ(s.out.outbox.payload.size(), 5U);
  EXPECT_EQ(s.out.outbox.payload[2], 1.0);
  EXPECT_NEAR(s.out.outbox.payload[3], 0.15, 1e-12);
  // A lowering neighbour is extrapolated by its rate: sent at 1.0 s with 0.12 and −0.05 m/s,
  // read at 1.2 s as 0.11; the robot's own value (still 0.15, Hold) stays, being larger.
  s.inbox = {message_from_1(1.0, {0.0, 1.0, 0.0, 0.12, -0.05})};
  ASSERT_EQ(s.run(c, 1.2), StepStatus::Ok);
  EXPECT_NEAR(c.formation_tolerance_m(1), 0.15, 1e-12);
  // A malformed payload is ignored (the position still counts).
  s.inbox = {message_from_1(1.3, {0.0, 3.0, 0.0})};
  EXPECT_EQ(s.run(c, 1.3), StepStatus::Ok);
  EXPECT_TRUE(std::isnan(c.formation_tolerance_m(7)));  // not a neighbour
}

TEST(Composed, SlackThenRecoveryThenNominal) {
  // The robot moves with its command; its neighbour keeps formation beside it and an obstacle
  // (while present) rides along 0.25 m to its north (h = 0.12 < proximity_m = 0.2).
  ComposedController c(0, pair_team());
  Step s;
  Vec2 p = Vec2::Zero();
  double t = 0.0;
  const auto advance = [&](bool obstacle) {
    s.inbox = {{1, t, p + Vec2(0.4, 0.0), s.out.command_mps, {}}};
    s.sensed = {p + Vec2(0.4, 0.0)};
    s.obstacles.clear();
    if (obstacle) {
      s.obstacles.push_back({kNorthBlock.transformed(Pose2{Vec2(p.x(), -0.25), 0.0}), Vec2::Zero(),
                             Vec2::Zero(), 0.0, 1.0});
    }
    ASSERT_EQ(s.run(c, t, p), StepStatus::Ok);
    p += 0.1 * s.out.command_mps;
    t += 0.1;
  };
  for (int k = 0; k < 20; ++k) {
    advance(true);
    EXPECT_EQ(c.mode(), ComposedMode::Slack) << t;
  }
  const double raised = c.formation_tolerance_m(1);
  EXPECT_GT(raised, 0.12);
  EXPECT_LE(raised, ComposedParams{}.tolerance_max_m);
  // The obstacle is gone: after hold_time_s = 1 s passed_flag holds and RecoveryMode lowers ε
  // at rate_mps = 0.05 with the recovery gain.
  bool saw_recovery = false;
  double previous = raised;
  for (int k = 0; k < 100; ++k) {
    advance(false);
    if (c.mode() == ComposedMode::Recovery) {
      saw_recovery = true;
      EXPECT_TRUE(c.decision().recovery_gain);
      EXPECT_LE(c.formation_tolerance_m(1), previous + 1e-12);
    }
    previous = c.formation_tolerance_m(1);
  }
  EXPECT_TRUE(saw_recovery);
  EXPECT_NEAR(c.formation_tolerance_m(1), ComposedParams{}.tolerance_nominal_m, 1e-9);
  EXPECT_EQ(c.mode(), ComposedMode::Nominal);  // the flag clears once ε is back at nominal
}

TEST(Composed, InfeasibleQpFallsBackToTheLeastViolatingCommand) {
  ComposedController c(0, pair_team());
  Step s = free_step();
  s.sensed.clear();
  // Two walls closing in from north and south at 0.5 m/s, each 0.1 m from the centre line:
  // no command can keep both barriers' decay rates.
  const geometry::Polygon south({{-1.0, -1.0}, {1.0, -1.0}, {1.0, -0.24}, {-1.0, -0.24}});
  const geometry::Polygon north({{-1.0, 0.24}, {1.0, 0.24}, {1.0, 1.0}, {-1.0, 1.0}});
  s.obstacles = {{south, Vec2(0.0, 0.5), Vec2::Zero(), 0.0, 1.0},
                 {north, Vec2(0.0, -0.5), Vec2::Zero(), 0.0, 1.0}};
  EXPECT_EQ(s.run(c, 0.0), StepStatus::SafeFallback);
  EXPECT_EQ(s.out.qp_status, qp::QpStatus::Infeasible);
  EXPECT_TRUE(s.out.command_mps.allFinite());
  EXPECT_LE(s.out.command_mps.norm(), 0.2 + 1e-9);
  EXPECT_NEAR(s.out.command_mps.y(), 0.0, 1e-6);  // symmetric squeeze: no side is better
}

TEST(Composed, DisturbedIntoTheMarginItBacksOutOrFallsBackOutward) {
  ComposedController c(0, pair_team());
  Step s;
  s.inbox = {message_from_1(0.0)};
  s.sensed = {Vec2(0.4, 0.0)};
  // Robot 0.1 m south of the block's face: h = 0.1 − 0.13 = −0.03, inside the margin. The row
  // −u_y ≥ γ_stat·0.03 = 0.06 is still feasible: the command moves it out (south).
  s.obstacles = {
      {kNorthBlock.transformed(Pose2{Vec2(0.0, -0.4), 0.0}), Vec2::Zero(), Vec2::Zero(), 0.0, 1.0}};
  ASSERT_EQ(s.run(c, 0.0), StepStatus::Ok);
  EXPECT_LE(s.out.command_mps.y(), -0.06 + 1e-9);
  // Pushed deep inside (h = −0.13 m: γh demands 0.26 m/s > v_max): no feasible command, so the
  // fallback, which still moves it outward as fast as the speed bound allows.
  s.obstacles = {
      {kNorthBlock.transformed(Pose2{Vec2(0.0, -0.5), 0.0}), Vec2::Zero(), Vec2::Zero(), 0.0, 1.0}};
  EXPECT_EQ(s.run(c, 0.1), StepStatus::SafeFallback);
  EXPECT_LT(s.out.command_mps.y(), -0.15);
  EXPECT_LE(s.out.command_mps.norm(), 0.2 + 1e-9);
}

// A block drifting north at 0.03 m/s (a wall that lidar sees drifting, say) 0.11 m south of the
// robot, inside its margin (h = −0.015 m: the row asks u_y ≥ 0.06 m/s), and a mover 0.3 m north
// closing at 0.4 m/s (its row asks u_y ≤ −0.05 m/s): no command keeps both. The slow block keeps
// the static priority, so the fallback gives up the mover's margin and moves the robot out of
// the block's (u_y near 0.06); ranked as a mover, the block would share the violation (u_y near
// the midpoint, 0.005).
// The robot between two blocks, both estimated moving: the southern one (obstacle 0) slowly toward
// it, or fast away from it, the northern one fast toward it. A zero command keeps the southern
// one's barrier (its credit for receding is dropped), so the fallback gives it up last, with the
// static ones, and flees north only as far as that allows; ranked as a mover it would be fled into.
struct BetweenTwoBlocks {
  Vec2 command_mps;
  FallbackPriority south_priority = FallbackPriority::Hard;  ///< of its barrier now (eq. 9)
};

BetweenTwoBlocks fallback_between_two_blocks(const Vec2& south_velocity_mps, double slow_mps) {
  const geometry::Polygon south({{-1.0, -1.0}, {1.0, -1.0}, {1.0, -0.11}, {-1.0, -0.11}});
  const geometry::Polygon north({{-1.0, 0.3}, {1.0, 0.3}, {1.0, 1.0}, {-1.0, 1.0}});
  ComposedParams params;
  params.dynamic_lookahead_s = 0.0;  // the barriers now only (eq. 9): rows that are easy to read
  params.fallback_slow_obstacle_mps = slow_mps;
  ComposedController c(0, pair_team(), params);
  Step s = free_step();
  s.sensed.clear();
  s.obstacles = {{south, south_velocity_mps, Vec2::Zero(), 0.0, 1.0},
                 {north, Vec2(0.0, -0.4), Vec2::Zero(), 0.0, 1.0}};
  EXPECT_EQ(s.run(c, 0.0), StepStatus::SafeFallback);
  EXPECT_LE(s.out.command_mps.norm(), 0.2 + 1e-9);
  BetweenTwoBlocks result{s.out.command_mps};
  const Eigen::Ref<const Eigen::VectorXd> rhs = c.rhs();  // a view: kept alive while read
  for (std::size_t r = 0; r < c.row_info().size(); ++r) {
    const RowInfo& info = c.row_info()[r];
    if (info.level == RowLevel::Safety && info.index == 0 && !info.swept && !info.robot) {
      result.south_priority = c.fallback_priority(info, rhs[static_cast<Eigen::Index>(r)]);
    }
  }
  return result;
}

TEST(Composed, AFallbackGivesUpASlowObstacleLastWithTheStaticOnes) {
  const BetweenTwoBlocks kept =
      fallback_between_two_blocks(Vec2(0.0, 0.03), ComposedParams{}.fallback_slow_obstacle_mps);
  const BetweenTwoBlocks as_mover = fallback_between_two_blocks(Vec2(0.0, 0.03), 0.0);
  EXPECT_EQ(kept.south_priority, FallbackPriority::Static);
  EXPECT_EQ(as_mover.south_priority, FallbackPriority::Moving);
  EXPECT_GT(kept.command_mps.y(), 0.05);
  EXPECT_LT(as_mover.command_mps.y(), 0.02);
}

TEST(Composed, AFallbackGivesUpARecedingObstacleLastWithTheStaticOnes) {
  const double slow_mps = ComposedParams{}.fallback_slow_obstacle_mps;
  // Receding at 0.2 m/s, above the slow threshold, or sliding past at 0.2 m/s: the southern
  // block's barrier is a static one's, and keeps the static priority.
  for (const Vec2& velocity : {Vec2(0.0, -0.2), Vec2(0.2, 0.0)}) {
    const BetweenTwoBlocks receding = fallback_between_two_blocks(velocity, slow_mps);
    EXPECT_EQ(receding.south_priority, FallbackPriority::Static);
    EXPECT_GT(receding.command_mps.y(), 0.02);  // not fled into
  }
  // Approaching at 0.2 m/s it ranks as a mover.
  EXPECT_EQ(fallback_between_two_blocks(Vec2(0.0, 0.2), slow_mps).south_priority,
            FallbackPriority::Moving);
}

// Every row the fallback treats as hard holds at its command, the speed limit as ‖u‖ ≤ v_max.
void expect_hard_rows_hold(const ComposedController& c, const Vec2& u) {
  // rows() and rhs() are views: keep them alive while they are read.
  const Eigen::Ref<const qp::RowMatrix> rows = c.rows();
  const Eigen::Ref<const Eigen::VectorXd> rhs = c.rhs();
  for (std::size_t r = 0; r < c.row_info().size(); ++r) {
    const RowInfo& info = c.row_info()[r];
    const double b = rhs[static_cast<Eigen::Index>(r)];
    if (info.level != RowLevel::Safety && info.level != RowLevel::Speed) continue;
    if (c.fallback_priority(info, b) != FallbackPriority::Hard) continue;
    if (info.level == RowLevel::Speed) {
      // The fallback turns the octagon toward its answer, as the main QP does: within v_max.
      EXPECT_LE(u.norm(), pair_team().max_speed_mps + 1e-9);
      continue;
    }
    const auto row = rows.row(static_cast<Eigen::Index>(r));
    EXPECT_GE(row[0] * u.x() + row[1] * u.y(), b - 1e-9) << "row " << r;
  }
}

// A block 0.1 m west of the robot closing at 0.99 v_max asks for more than the fixed octagon's
// 0.924 v_max along +x (a face's normal): infeasible, and the fallback flees at the speed it asks
// for, the octagon turned toward its answer as the main QP turns it (oracle crowds_60 of the
// 2026-12-21 campaign: a fallback fleeing at 0.924 v_max was caught).
TEST(Composed, AFallbackFleesAtFullSpeedAlongAFaceOfTheOctagon) {
  const geometry::Polygon west({{-1.0, -1.0}, {-0.1, -1.0}, {-0.1, 1.0}, {-1.0, 1.0}});
  ComposedParams params;
  params.dynamic_lookahead_s = 0.0;
  ComposedController c(0, pair_team(), params);
  Step s;
  const double v_max = pair_team().max_speed_mps;
  s.obstacles = {{west, Vec2(0.99 * v_max, 0.0), Vec2::Zero(), 0.0, 1.0}};
  ASSERT_EQ(s.run(c, 0.0), StepStatus::SafeFallback);
  EXPECT_GT(s.out.command_mps.x(), 0.98 * v_max);
  EXPECT_LE(s.out.command_mps.norm(), v_max + 1e-9);
  expect_hard_rows_hold(c, s.out.command_mps);
}

TEST(Composed, EveryNearbyWallOfAConcaveObstacleGetsItsOwnRow) {
  ComposedController c(0, pair_team());
  Step s;
  s.inbox = {message_from_1(0.0)};
  s.sensed = {Vec2(0.4, 0.0)};
  // A U opening west, the robot at the origin inside its mouth: walls 0.2 m north and south, the
  // back wall 0.5 m east. One sd row would hold only the nearest wall.
  const geometry::Polygon u({{-0.5, -0.3},
                             {0.6, -0.3},
                             {0.6, 0.3},
                             {-0.5, 0.3},
                             {-0.5, 0.2},
                             {0.5, 0.2},
                             {0.5, -0.2},
                             {-0.5, -0.2}});
  ASSERT_FALSE(u.is_convex());
  s.obstacles = {{u, Vec2::Zero(), Vec2::Zero(), 0.0, 1.0}};
  ASSERT_EQ(s.run(c, 0.0), StepStatus::Ok);
  bool north = false;
  bool south = false;
  int obstacle_rows = 0;
  // rows() is a view: keep it alive while its rows are read.
  const Eigen::Ref<const qp::RowMatrix> rows = c.rows();
  for (std::size_t r = 0; r < c.row_info().size(); ++r) {
    if (c.row_info()[r].level != RowLevel::Safety || c.row_info()[r].robot) continue;
    ++obstacle_rows;
    const auto row = rows.row(static_cast<Eigen::Index>(r));
    north = north || row[1] < -0.99;  // ∇h points south, away from the north wall
    south = south || row[1] > 0.99;
  }
  EXPECT_TRUE(north);
  EXPECT_TRUE(south);
  EXPECT_GE(obstacle_rows, 3);
  EXPECT_LE(obstacle_rows, 8);
}

TEST(Composed, FallbackPrioritiesAreOrdered) {
  EXPECT_GT(fallback_slack_weight(FallbackPriority::Static),
            fallback_slack_weight(FallbackPriority::Moving));
  EXPECT_GT(fallback_slack_weight(FallbackPriority::Moving),
            fallback_slack_weight(FallbackPriority::Sweep));
  EXPECT_GT(fallback_slack_weight(FallbackPriority::Sweep),
            fallback_slack_weight(FallbackPriority::Teammate));
}

// A static wall whose face is `wall_face_m` north of the robot and a block 0.2 m south closing in
// at 0.6 m/s, three times v_max (h = 0.07: u_y ≥ −0.14 + 0.6 = 0.46): infeasible. The step's
// status is returned; the step is in `s`.
StepStatus wall_north_fast_mover_south(ComposedController& c, Step& s, double wall_face_m) {
  const geometry::Polygon north({{-1.0, wall_face_m}, {1.0, wall_face_m}, {1.0, 1.0}, {-1.0, 1.0}});
  const geometry::Polygon south({{-0.2, -0.6}, {0.2, -0.6}, {0.2, -0.2}, {-0.2, -0.2}});
  s.obstacles = {{north, Vec2::Zero(), Vec2::Zero(), 0.0, 1.0},
                 {south, Vec2(0.0, 0.6), Vec2::Zero(), 0.0, 1.0}};
  return s.run(c, 0.0);
}

// Inside a static wall's margin (face 0.1 m north: h = −0.03, u_y ≤ −0.06 restores it), with a
// teammate `teammate_m` south: infeasible for the teammates below.
StepStatus wall_north_teammate_south(ComposedController& c, Step& s, double teammate_m) {
  s.inbox = {message_from_1(0.0)};
  const geometry::Polygon north({{-1.0, 0.1}, {1.0, 0.1}, {1.0, 1.0}, {-1.0, 1.0}});
  s.obstacles = {{north, Vec2::Zero(), Vec2::Zero(), 0.0, 1.0}};
  s.sensed = {Vec2(0.0, -teammate_m)};
  return s.run(c, 0.0);
}

TEST(Composed, FallbackFleesAMoverAtVMax) {
  // A lone robot at its goal, a block 0.2 m south closing in at 0.6 m/s: the fallback flees north
  // at v_max, not at the 0.185 m/s that the octagon allows along its faces' normals.
  TeamSpec team;
  team.formation_offsets_m = {Vec2::Zero()};
  team.goal_m = Vec2::Zero();
  team.robot_radius_m = 0.05;
  team.max_speed_mps = 0.2;
  ComposedController c(0, team);
  const std::vector<ObstacleEstimate> obstacles{
      {geometry::Polygon({{-0.2, -0.6}, {0.2, -0.6}, {0.2, -0.2}, {-0.2, -0.2}}), Vec2(0.0, 0.6),
       Vec2::Zero(), 0.0, 1.0}};
  AgentInput in;
  in.obstacles = obstacles;
  AgentOutput out;
  ASSERT_EQ(c.step(in, out), StepStatus::SafeFallback);
  EXPECT_NEAR(out.command_mps.norm(), 0.2, 1e-6);
  EXPECT_GT(out.command_mps.y(), 0.18);
}

TEST(Composed, FallbackKeepsEveryRowAboveItsMarginHard) {
  ComposedController c(0, pair_team());
  Step s;
  // The wall 0.3 m north: h = 0.17, above its 0.08 m margin, so its row is hard.
  ASSERT_EQ(wall_north_fast_mover_south(c, s, 0.3), StepStatus::SafeFallback);
  expect_hard_rows_hold(c, s.out.command_mps);
  EXPECT_GT(s.out.command_mps.y(), 0.18);  // away from the mover as fast as the octagon allows
  EXPECT_GT(s.out.safety_slack_m, 0.0);
  for (std::size_t r = 0; r < c.row_info().size(); ++r) {
    const RowInfo& info = c.row_info()[r];
    const FallbackPriority p = c.fallback_priority(info, c.rhs()[static_cast<Eigen::Index>(r)]);
    if (info.level == RowLevel::Safety && !info.moving) {
      EXPECT_EQ(p, FallbackPriority::Hard);
    }
    if (info.moving) {
      EXPECT_NE(p, FallbackPriority::Hard);
    }
  }
}

TEST(Composed, FallbackGivesUpAStaticMarginBeforeAMoverReachesContactNeverTheStaticContact) {
  ComposedController c(0, pair_team());
  Step s;
  // The wall 0.15 m north (h = 0.02, within its margin: u_y ≤ γh = 0.04 keeps the margin,
  // u_y ≤ γ(h + 0.08) = 0.2 the barrier at contact): escaping the mover is worth the static
  // margin, never the static contact.
  ASSERT_EQ(wall_north_fast_mover_south(c, s, 0.15), StepStatus::SafeFallback);
  EXPECT_LE(s.out.command_mps.y(), 0.2 + 1e-9);
  EXPECT_GT(s.out.command_mps.y(), 0.04 + 0.1);
  expect_hard_rows_hold(c, s.out.command_mps);
}

TEST(Composed, FallbackGivesUpATeammateMarginBeforeAStaticOneButNotItsContact) {
  ComposedController c(0, pair_team());
  Step s;
  // The teammate 0.16 m south (h = 0.16² − 0.15², within its margin d_min² − (2r)²). Its margin
  // goes first, down to its barrier at contact: 0.32·u_y ≥ −(0.16² − 0.1²), u_y ≥ −0.0488.
  ASSERT_EQ(wall_north_teammate_south(c, s, 0.16), StepStatus::SafeFallback);
  const double contact_h = 0.16 * 0.16 - 0.1 * 0.1;
  EXPECT_GE(0.32 * s.out.command_mps.y(), -contact_h - 1e-9);
  EXPECT_LT(0.32 * s.out.command_mps.y(), -contact_h + 1e-5);
  expect_hard_rows_hold(c, s.out.command_mps);
}

TEST(Composed, FallbackRelaxesATeammateRowOnlyDownToContact) {
  ComposedController c(0, pair_team());
  Step s;
  // The teammate already inside d_min (0.12 m: h < 0), still clear of contact at 2r = 0.1 m. Its
  // row may be relaxed, but not below the same barrier at contact:
  // 0.24·u_y ≥ −½γ(0.12² − 0.1²), u_y ≥ −0.0183, where the static row's heavier slack pushes it.
  ASSERT_EQ(wall_north_teammate_south(c, s, 0.12), StepStatus::SafeFallback);
  const double contact_rate = -(0.12 * 0.12 - 0.1 * 0.1) / 0.24;
  EXPECT_GE(s.out.command_mps.y(), contact_rate - 1e-9);
  EXPECT_LT(s.out.command_mps.y(), contact_rate + 1e-4);
  int teammate_rows = 0;
  for (std::size_t r = 0; r < c.row_info().size(); ++r) {
    if (c.row_info()[r].robot) {
      ++teammate_rows;
      EXPECT_EQ(c.fallback_priority(c.row_info()[r], c.rhs()[static_cast<Eigen::Index>(r)]),
                FallbackPriority::Teammate);
    }
  }
  EXPECT_EQ(teammate_rows, 1);
}

TEST(Composed, YieldsToAnEscapingTeammateBacksOffAsItClosesAndTakesTheWholeShareWhenEscaping) {
  ComposedController c(0, pair_team());
  Step s;
  s.inbox = {message_from_1(0.0)};
  s.sensed = {Vec2(0.0, -0.2)};
  std::vector<Beacon> beacons{{1, 0.0, Vec2(0.0, -0.2), Vec2::Zero(), true, false, -0.05}};
  AgentInput in;
  in.time_s = 0.0;
  in.inbox = s.inbox;
  in.sensed_robots_m = s.sensed;
  in.beacons = beacons;
  ASSERT_EQ(c.step(in, s.out), StepStatus::Ok);
  EXPECT_TRUE(s.out.outbox.yielding);
  EXPECT_FALSE(s.out.outbox.escaping);
  const auto pair_rhs = [&] {
    for (std::size_t r = 0; r < c.row_info().size(); ++r) {
      if (c.row_info()[r].robot) return c.rhs()[static_cast<Eigen::Index>(r)];
    }
    return std::numeric_limits<double>::quiet_NaN();
  };
  EXPECT_EQ(pair_rhs(), 0.0);  // share 0: it may not close in at all
  // The escaper comes north at 0.1 m/s: ∇h = 2(0, 0.2), so 0.4 u_y ≥ 2·0.2·0.1 and the yielder
  // backs off north at least as fast.
  beacons[0].velocity_mps = Vec2(0.0, 0.1);
  in.beacons = beacons;
  in.time_s = 0.1;
  ASSERT_EQ(c.step(in, s.out), StepStatus::Ok);
  EXPECT_NEAR(pair_rhs(), 0.04, 1e-12);
  EXPECT_GE(s.out.command_mps.y(), 0.1 - 1e-9);
  // Receding, the escaper earns it no licence to close in.
  beacons[0].velocity_mps = Vec2(0.0, -0.1);
  in.beacons = beacons;
  in.time_s = 0.2;
  ASSERT_EQ(c.step(in, s.out), StepStatus::Ok);
  EXPECT_EQ(pair_rhs(), 0.0);
  beacons[0].escaping = false;
  in.beacons = beacons;
  in.time_s = 0.3;
  ASSERT_EQ(c.step(in, s.out), StepStatus::Ok);
  EXPECT_FALSE(s.out.outbox.yielding);
  const double h = 0.2 * 0.2 - 0.15 * 0.15;
  EXPECT_NEAR(pair_rhs(), 0.5 * -2.0 * h, 1e-12);  // half each again
}

/// Two steps of robot 0 escaping a block that slides north at 0.1 m/s, its top 0.15 m south of
/// the robot, with teammates sensed at `sensed` and their `beacons` (the first step learns that
/// it escapes).
struct BlockEscape {
  AgentOutput first;
  AgentOutput second;
  StepStatus second_status = StepStatus::Ok;
};
BlockEscape escape_a_block_sliding_north(ComposedController& c, const std::vector<Vec2>& sensed,
                                         const std::vector<Beacon>& beacons) {
  const std::vector<ObstacleEstimate> obstacles{ObstacleEstimate{
      geometry::Polygon({{-0.2, -0.35}, {0.2, -0.35}, {0.2, -0.15}, {-0.2, -0.15}}),
      Vec2(0.0, 0.1)}};
  const std::vector<NeighborMessage> inbox{message_from_1(0.0)};
  AgentInput in;
  in.obstacles = obstacles;
  in.inbox = inbox;
  in.sensed_robots_m = sensed;
  in.beacons = beacons;
  BlockEscape escape;
  (void)c.step(in, escape.first);
  in.time_s = 0.1;
  escape.second_status = c.step(in, escape.second);
  return escape;
}

TEST(Composed, OfTwoEscapingTeammatesTheNearerToItsMoverHasTheRightOfWay) {
  // Robot 0 escapes a block sliding north at 0.1 m/s whose top is 0.15 m south of it (barrier
  // 0.15 − 0.13 − sweep < 0); its teammate 0.2 m east escapes too, with a smaller or a larger
  // escape clearance.
  const auto run = [](double teammate_clearance_m) {
    ComposedController c(0, pair_team());
    const BlockEscape escape = escape_a_block_sliding_north(
        c, {Vec2(0.2, 0.0)},
        {{1, 0.0, Vec2(0.2, 0.0), Vec2::Zero(), true, true, teammate_clearance_m}});
    EXPECT_TRUE(escape.first.outbox.escaping);
    EXPECT_LT(escape.first.outbox.escape_clearance_m, 0.0);
    const AgentOutput& out = escape.second;
    for (std::size_t r = 0; r < c.row_info().size(); ++r) {
      if (c.row_info()[r].robot) {
        return std::pair{out.outbox.yielding, c.row_info()[r].rate_gain_per_s};
      }
    }
    return std::pair{false, -1.0};
  };
  const auto [yields_to_nearer, gain_yielding] = run(-1.0);
  EXPECT_TRUE(yields_to_nearer);
  EXPECT_EQ(gain_yielding, 0.0);
  const auto [yields_to_farther, gain_first] = run(-1e-3);
  EXPECT_FALSE(yields_to_farther);
  // The whole γ_col: the teammate yields, and escapes a lesser threat, so it yields to robot 0.
  EXPECT_EQ(gain_first, 2.0);
}

// Robot 0 escapes a block sliding north at 0.1 m/s (its top 0.15 m south) with three teammates
// 0.2 m west, east and north, each escaping a greater threat: robot 0 yields to all three, and
// with share 0 it could not move but south, into the block. Its fallback gives up the yields, last
// of all, down to its half share of each pair's barrier at contact, and flees north.
TEST(Composed, AFallbackGivesUpAYieldRatherThanStayInItsOwnMoversWay) {
  ComposedController c(0, pair_team());
  const std::vector<Vec2> sensed{Vec2(-0.2, 0.0), Vec2(0.2, 0.0), Vec2(0.0, 0.2)};
  std::vector<Beacon> beacons;
  for (const Vec2& at : sensed) beacons.push_back({1, 0.0, at, Vec2::Zero(), true, false, -1.0});
  const BlockEscape escape = escape_a_block_sliding_north(c, sensed, beacons);
  ASSERT_TRUE(escape.first.outbox.escaping);
  ASSERT_EQ(escape.second_status, StepStatus::SafeFallback);
  const AgentOutput& out = escape.second;
  EXPECT_TRUE(out.outbox.yielding);
  // Away from the block, as fast as its half share toward the north teammate allows:
  // 0.4·u_y ≤ ½γ(h + Δ) = 0.2² − 0.15² + 0.15² − 0.1², u_y ≤ 0.075 m/s (with the yields hard it
  // could not move north).
  EXPECT_GT(out.command_mps.y(), 0.02);
  int yield_rows = 0;
  for (std::size_t r = 0; r < c.row_info().size(); ++r) {
    const RowInfo& info = c.row_info()[r];
    if (!info.robot) continue;
    ASSERT_TRUE(info.yields);
    ++yield_rows;
    const auto row = static_cast<Eigen::Index>(r);
    EXPECT_EQ(c.fallback_priority(info, c.rhs()[row]), FallbackPriority::Teammate);
    // Never past the half share of the pair's barrier at contact: ∇h·u ≥ −½γ(h + Δ).
    EXPECT_GE(c.rows().row(row).head<2>().dot(out.command_mps),
              c.rhs()[row] - c.contact_cap(info) - 1e-9);
  }
  EXPECT_EQ(yield_rows, 3);
}

// As above, with one teammate north at 1 mm from contact: giving up the yield, robot 0 flees the
// block no faster than its half share of what is left of the pair's barrier before contact, so
// the pair does not touch (with the teammate still, as a yielded-to escaper may be).
TEST(Composed, AYieldGivenUpNeverTakesThePairPastContact) {
  ComposedController c(0, pair_team());
  const double contact_m = 2.0 * pair_team().robot_radius_m;
  const std::vector<Vec2> sensed{Vec2(0.0, contact_m + 0.001)};
  const std::vector<Beacon> beacons{{1, 0.0, sensed[0], Vec2::Zero(), true, false, -1.0}};
  const BlockEscape escape = escape_a_block_sliding_north(c, sensed, beacons);
  ASSERT_EQ(escape.second_status, StepStatus::SafeFallback);
  EXPECT_TRUE(escape.second.outbox.yielding);
  const Vec2 next_m = 0.1 * escape.second.command_mps;  // one control period
  EXPECT_GE((sensed[0] - next_m).norm(), contact_m);
  EXPECT_GE(escape.second.command_mps.y(), 0.0);  // still away from the block, as far as it may
}

// Robot 0 bound east for (2, 0), moving at `own_velocity_mps`; teammate 1 at `teammate_m`, heard
// only by its beacon. With `linked`, the two share a formation edge.
AgentOutput step_with_teammate(const Vec2& teammate_m, const Vec2& teammate_velocity_mps,
                               bool linked = true, const Vec2& own_velocity_mps = Vec2::Zero(),
                               const ComposedParams& params = {}) {
  TeamSpec team = pair_team();
  if (!linked) team.formation_edges.clear();
  ComposedController c(0, team, params);
  const std::vector<Beacon> beacons{{1, 0.0, teammate_m, teammate_velocity_mps, false, false}};
  AgentInput in;
  in.self.velocity_mps = own_velocity_mps;
  in.beacons = beacons;
  AgentOutput out;
  EXPECT_EQ(c.step(in, out), StepStatus::Ok);
  return out;
}

double heading_rad(const Vec2& v) {
  return std::atan2(v.y(), v.x());
}

TEST(Composed, AFormationMemberKeepsRightOfAnOncomingTeammateOnly) {
  // At rest, a teammate 0.3 m ahead head-on at v_max: closest approach in 1.5 s, missing by 0,
  // weight (1 − 1.5 / 5)·(1 − 0) = 0.7, turn min(1 rad, 2 rad · 0.7) = 1 rad to the right.
  const Vec2 ahead_m(0.3, 0.0);
  EXPECT_NEAR(heading_rad(step_with_teammate(ahead_m, Vec2(-0.2, 0.0)).command_mps), -1.0, 0.05);
  // A teammate going the same way, or crossing, turns nothing: the formation keeps their spacing.
  EXPECT_NEAR(step_with_teammate(ahead_m, Vec2(0.1, 0.0)).command_mps.y(), 0.0, 1e-6);
  EXPECT_NEAR(step_with_teammate(ahead_m, Vec2(-0.05, 0.2)).command_mps.y(), 0.0, 1e-6);
}

TEST(Composed, ARobotWithoutLinksKeepsRightOfAnyTeammateOnACollisionCourse) {
  // Robot 0 at v_max east; teammate at (0.4, −0.3) crossing north at v_max. Relative velocity
  // (−0.2, 0.2): closest approach after 0.14 / 0.08 = 1.75 s at offset (0.05, 0.05), missing by
  // 0.0707 m; weight (1 − 1.75 / 5)·(1 − 0.0707 / 0.2) = 0.4202, turn 2 · 0.4202 = 0.840 rad.
  const Vec2 east(0.2, 0.0);
  const Vec2 crossing =
      step_with_teammate(Vec2(0.4, -0.3), Vec2(0.0, 0.2), false, east).command_mps;
  EXPECT_NEAR(heading_rad(crossing), -0.840, 0.02);
  // The same teammate for a formation member: not oncoming, no turn.
  EXPECT_NEAR(step_with_teammate(Vec2(0.4, -0.3), Vec2(0.0, 0.2), true, east).command_mps.y(), 0.0,
              1e-6);
  // A teammate that passes wide (miss 0.41 / √2 = 0.29 m), draws away ahead, or closes from
  // behind: no turn.
  EXPECT_NEAR(step_with_teammate(Vec2(0.4, 0.01), Vec2(0.0, 0.2), false, east).command_mps.y(), 0.0,
              1e-6);
  EXPECT_NEAR(step_with_teammate(Vec2(0.3, 0.0), Vec2(0.3, 0.0), false, east).command_mps.y(), 0.0,
              1e-6);
  EXPECT_NEAR(step_with_teammate(Vec2(-0.3, 0.0), Vec2(0.4, 0.0), false, east).command_mps.y(), 0.0,
              1e-6);
}

TEST(Composed, ATreeWithoutKeepRightKeepsTheStraightLine) {
  ComposedParams params;
  params.tree_file = write_tree("safeform_no_keep_right.xml", R"(<root BTCPP_format="4">
  <BehaviorTree ID="T"><Sequence><NominalModeQP/><GoalCLF rate_per_s="0.5"/></Sequence></BehaviorTree>
</root>)")
                         .string();
  const Vec2 straight =
      step_with_teammate(Vec2(0.3, 0.0), Vec2(-0.2, 0.0), true, Vec2::Zero(), params).command_mps;
  std::filesystem::remove(params.tree_file);
  EXPECT_NEAR(straight.y(), 0.0, 1e-6);
  EXPECT_GT(straight.x(), 0.1);
}

/// Robot 0 of pair_team held at the origin for `held_s` by a teammate 0.2 m ahead, between it and
/// its slot goal (2, 0), and, if given, beside a block: the last step's mode and CLF target.
struct Stalled {
  std::string mode;
  Vec2 clf_target_m = Vec2::Zero();
};
Stalled stalled_behind_a_teammate(const std::vector<ObstacleEstimate>& obstacles,
                                  double held_s = 4.0) {
  ComposedController c(0, pair_team(), ComposedParams{});
  Step s;
  s.obstacles = obstacles;
  s.sensed = {Vec2(0.4, 0.0), Vec2(0.2, 0.0)};
  for (int k = 0; k <= static_cast<int>(std::lround(held_s / 0.1)); ++k) {
    const double t = 0.1 * k;
    s.inbox = {message_from_1(t)};
    EXPECT_NE(s.run(c, t), StepStatus::InvalidInput);
  }
  StepTrace trace;
  c.trace(trace);
  Stalled out{std::string(s.out.mode), Vec2::Zero()};
  for (const auto& [name, value] : trace.values) {
    if (name == "clf_target_x_m") out.clf_target_m.x() = value;
    if (name == "clf_target_y_m") out.clf_target_m.y() = value;
  }
  return out;
}

TEST(Composed, AFormationMemberHeldByTeammatesAloneDoesNotDetour) {
  // In the open the stall changes the mode, but the robot keeps aiming at its slot: a detour
  // would only take it from its slot and drag its neighbour after it.
  const Stalled open = stalled_behind_a_teammate({});
  EXPECT_EQ(open.mode, "connectivity_separation");
  EXPECT_LT((open.clf_target_m - pair_team().slot_goal(0)).norm(), 1e-9);
  // A block within a detour's reach (0.35 m north; a detour covers detour_time_s = 4 s at the
  // nominal speed): it detours, to a waypoint.
  const geometry::Polygon block({{-0.2, 0.35}, {0.2, 0.35}, {0.2, 0.6}, {-0.2, 0.6}});
  const Stalled near = stalled_behind_a_teammate({{block, Vec2::Zero(), Vec2::Zero(), 0.0, 1.0}});
  EXPECT_EQ(near.mode, "connectivity_separation");
  EXPECT_GT((near.clf_target_m - pair_team().slot_goal(0)).norm(), 0.5);
}

TEST(Composed, AFormationMemberHeldByTeammatesAloneDetoursOnceStalledForLong) {
  // A teammate that stays put (parked at its own slot, or jammed itself) holds it for good: after
  // teammate_detour_after_s (6 s) without progress it detours after all.
  ASSERT_DOUBLE_EQ(ComposedParams{}.teammate_detour_after_s, 6.0);
  const Stalled before = stalled_behind_a_teammate({}, 5.5);
  EXPECT_LT((before.clf_target_m - pair_team().slot_goal(0)).norm(), 1e-9);
  const Stalled after = stalled_behind_a_teammate({}, 8.0);
  EXPECT_EQ(after.mode, "connectivity_separation");
  EXPECT_GT((after.clf_target_m - pair_team().slot_goal(0)).norm(), 0.5);
}

TEST(Composed, AStillObstacleBehindAFormationMemberHeldByTeammatesDoesNotStartItsDetour) {
  // The same block 0.35 m away, but behind it (west, the goal is east): a detour would not meet
  // it, so the robot waits for its teammates as in the open.
  const geometry::Polygon behind({{-0.6, -0.2}, {-0.35, -0.2}, {-0.35, 0.2}, {-0.6, 0.2}});
  const Stalled held = stalled_behind_a_teammate({{behind, Vec2::Zero(), Vec2::Zero(), 0.0, 1.0}});
  EXPECT_EQ(held.mode, "connectivity_separation");
  EXPECT_LT((held.clf_target_m - pair_team().slot_goal(0)).norm(), 1e-9);
}

// Robot 0 arrives last, behind teammates 1 and 2 parked at their slots 0.3 m apart (closer than
// 2 d_min: no way between them); its own slot is beyond them. Only robot 0 moves (a single
// integrator driven by its command), the others stay parked and keep talking.
struct WedgeRun {
  bool reached = false;
  double min_teammate_distance_m = std::numeric_limits<double>::infinity();
  std::vector<Vec2> plan_m;  // the first plan round the teammates, from the trace
};

WedgeRun arrive_behind_two_parked_teammates() {
  TeamSpec team;
  team.formation_offsets_m = {Vec2(0.3, 0.0), Vec2(0.0, 0.15), Vec2(0.0, -0.15)};
  team.formation_edges = {{0, 1}, {0, 2}, {1, 2}};
  team.goal_m = Vec2(1.0, 0.0);
  team.robot_radius_m = 0.045;
  team.max_speed_mps = 0.2;
  team.communication_range_m = 1.2;
  ComposedParams params;
  params.robot_distance_m = 0.2;
  ComposedController c(0, team, params);
  const std::vector<Vec2> parked = {team.slot_goal(1), team.slot_goal(2)};
  Vec2 p(0.6, 0.0);
  WedgeRun run;
  Step s;
  s.sensed = parked;
  const double dt = 0.1;
  for (int k = 0; k <= 600 && !run.reached; ++k) {
    const double t = dt * k;
    s.inbox = {{1, t, parked[0], Vec2::Zero(), {}}, {2, t, parked[1], Vec2::Zero(), {}}};
    EXPECT_NE(s.run(c, t, p), StepStatus::InvalidInput);
    p += dt * s.out.command_mps;
    StepTrace trace;
    c.trace(trace);
    for (const auto& [name, value] : trace.values) {
      if (name == "teammate_plan_active" && value == 1.0 && run.plan_m.empty()) {
        run.plan_m = trace.path_m;
      }
    }
    for (const Vec2& q : parked) {
      run.min_teammate_distance_m = std::min(run.min_teammate_distance_m, (p - q).norm());
    }
    run.reached = (p - team.slot_goal(0)).norm() < 0.02;
  }
  return run;
}

TEST(Composed, AFormationMemberWedgedBehindParkedTeammatesPlansItsWayRoundThem) {
  // Heading straight for its slot, the freer-side waypoint it detoured to led it straight back
  // into the wedge; it now follows a path planned round the teammates it senses.
  const WedgeRun run = arrive_behind_two_parked_teammates();
  EXPECT_TRUE(run.reached);
  // The plan goes round a teammate, never between the two: past its first vertex (the robot's
  // own position, held closer) every vertex keeps d_min from both, less a 2 cm cell.
  ASSERT_GE(run.plan_m.size(), 3U);
  for (std::size_t k = 1; k < run.plan_m.size(); ++k) {
    for (const Vec2& q : {Vec2(1.0, 0.15), Vec2(1.0, -0.15)}) {
      EXPECT_GE((run.plan_m[k] - q).norm(), 0.2 - 0.02) << "vertex " << k;
    }
  }
  EXPECT_GT(std::abs(run.plan_m[run.plan_m.size() / 2].y()), 0.15);  // round the side
  EXPECT_GE(run.min_teammate_distance_m, 0.2 - 0.005);  // d_min, less the discrete step's overshoot
}

TEST(Composed, ARobotHeldWithinTheNominalToleranceOfItsSlotIsNotStalled) {
  // Robot 0 held still for 4 s, 3 cm short of its slot (ε_nom = 5 cm) or 8 cm short of it.
  const auto mode_after_4_s = [](double short_m) {
    ComposedController c(0, pair_team(), ComposedParams{});
    Step s;
    s.sensed = {Vec2(0.4, 0.0)};
    const Vec2 at = pair_team().slot_goal(0) - Vec2(short_m, 0.0);
    for (int k = 0; k <= 40; ++k) {
      s.inbox = {message_from_1(0.1 * k)};
      s.inbox.front().position_m = at + Vec2(0.4, 0.0);
      s.sensed = {at + Vec2(0.4, 0.0)};
      EXPECT_NE(s.run(c, 0.1 * k, at), StepStatus::InvalidInput);
    }
    return std::string(s.out.mode);
  };
  EXPECT_NE(mode_after_4_s(0.03), "connectivity_separation");
  EXPECT_EQ(mode_after_4_s(0.08), "connectivity_separation");  // stalled: the deadlock branch
}

// One robot, a square block exactly on the line to its goal: the plain CBF-QP stalls against
// it (u_nom anti-parallel to ∇h), the composed controller detects the stall and goes round.
sim::SimulationSpec blocked_spec() {
  sim::SimulationSpec spec;
  spec.name = "blocked";
  spec.dt_s = 0.1;
  spec.steps = 600;
  spec.starts = {Pose2{Vec2(-1.0, 0.0), 0.0}};
  spec.team.formation_offsets_m = {Vec2::Zero()};
  spec.team.goal_m = Vec2(1.0, 0.0);
  spec.team.robot_radius_m = 0.05;
  spec.team.max_speed_mps = 0.2;
  spec.obstacles.emplace_back(
      geometry::Polygon({{-0.2, -0.2}, {0.2, -0.2}, {0.2, 0.2}, {-0.2, 0.2}}), sim::Fixed{});
  spec.deadlock_duration_s = 5.0;
  return spec;
}

TEST(Composed, ResolvesTheSymmetricDeadlockThatStopsThePlainCbf) {
  const sim::SimulationSpec spec = blocked_spec();
  const auto run = [&](const std::string& name) {
    const sim::RunRecord record = sim::run_simulation(
        spec, [&](int robot, const TeamSpec& team) { return make_controller(name, robot, team); });
    return metrics::compute_metrics(spec, record, name);
  };
  const metrics::RunMetrics plain = run("distributed_cbf");
  EXPECT_TRUE(plain.deadlock);
  const metrics::RunMetrics composed = run("composed");
  EXPECT_FALSE(composed.deadlock);
  ASSERT_TRUE(composed.time_to_goal_s.has_value());
  EXPECT_EQ(composed.collisions, 0);
  EXPECT_GE(composed.min_robot_obstacle_distance_m, 0.0);
  bool detoured = false;
  for (const auto& [mode, fraction] : composed.mode_time_fraction) {
    detoured = detoured || (mode == "safety" && fraction > 0.0);
  }
  EXPECT_TRUE(detoured);
}

// A triangle of three robots whose tube cannot fit a 0.3 m gap even at ε_max (= ε_nom here:
// single file needs one edge of 0.7 m > d + ε = 0.45 m). The team must separate, pass one by one
// and re-form at the goal, not freeze at the entrance.
TEST(Composed, TeamThatCannotFitSeparatesAndRendezvous) {
  sim::SimulationSpec spec;
  spec.name = "cannot_fit";
  spec.dt_s = 0.1;
  spec.steps = 1500;
  spec.team.formation_offsets_m = {Vec2(0.35 / 3.0, 0.2), Vec2(0.35 / 3.0, -0.2),
                                   Vec2(-0.7 / 3.0, 0.0)};
  spec.team.formation_edges = {{0, 1}, {1, 2}, {2, 0}};
  spec.team.goal_m = Vec2(1.2, 0.0);
  spec.team.robot_radius_m = 0.045;
  spec.team.max_speed_mps = 0.2;
  spec.team.communication_range_m = 1.2;
  for (const Vec2& offset : spec.team.formation_offsets_m) {
    spec.starts.push_back(Pose2{Vec2(-1.2, 0.0) + offset, 0.0});
  }
  spec.obstacles.emplace_back(
      geometry::Polygon({{-0.3, 0.15}, {0.3, 0.15}, {0.3, 1.6}, {-0.3, 1.6}}), sim::Fixed{});
  spec.obstacles.emplace_back(
      geometry::Polygon({{-0.3, -1.6}, {0.3, -1.6}, {0.3, -0.15}, {-0.3, -0.15}}), sim::Fixed{});
  ComposedParams params;
  params.robot_distance_m = 0.1;
  params.tolerance_max_m = params.tolerance_nominal_m;
  const sim::RunRecord record = sim::run_simulation(spec, [&](int robot, const TeamSpec& team) {
    return std::make_unique<ComposedController>(robot, team, params);
  });
  const metrics::RunMetrics m = metrics::compute_metrics(spec, record, "composed");
  EXPECT_FALSE(m.deadlock);
  ASSERT_TRUE(m.time_to_goal_s.has_value());
  EXPECT_EQ(m.collisions, 0);
  EXPECT_LE(m.final_formation_error_m, 0.05);
  double separated = 0.0;  // formation rows off: a separation mode or safety
  for (const auto& [mode, fraction] : m.mode_time_fraction) {
    if (mode == "safety" || mode == "connectivity_separation" || mode == "separate_and_reach") {
      separated += fraction;
    }
  }
  EXPECT_GT(separated, 0.05);
}

}  // namespace
}  // namespace safeform::control

namespace safeform::control {
namespace {

// A lone robot with nothing in the way, heading for goals in 16 directions: the octagon, turned
// toward the answer, lets it go at v_max in every one (without the turn, 0.924 v_max along the
// faces' normals), and never faster.
TEST(Composed, ReachesVMaxInEveryDirection) {
  for (int k = 0; k < 16; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / 16.0;
    TeamSpec team;
    team.formation_offsets_m = {Vec2::Zero()};
    team.goal_m = 3.0 * Vec2(std::cos(angle), std::sin(angle));
    team.max_speed_mps = 0.2;
    ComposedController robot(0, team);
    AgentInput in;
    AgentOutput out;
    ASSERT_EQ(robot.step(in, out), StepStatus::Ok);
    EXPECT_GT(out.command_mps.norm(), 0.2 * (1.0 - 1e-6)) << "direction " << k;
    EXPECT_LE(out.command_mps.norm(), 0.2 * (1.0 + 1e-9)) << "direction " << k;
    EXPECT_NEAR(std::atan2(out.command_mps.y(), out.command_mps.x()),
                std::atan2(team.goal_m.y(), team.goal_m.x()), 1e-6);
  }
}

}  // namespace
}  // namespace safeform::control
