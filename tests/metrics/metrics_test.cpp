#include "safeform/metrics/metrics.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>
#include <vector>

#include "safeform/geometry/signed_distance.hpp"

namespace safeform::metrics {
namespace {

sim::SimulationSpec two_robot_spec() {
  sim::SimulationSpec spec;
  spec.name = "hand";
  spec.dt_s = 0.1;
  spec.starts = {Pose2{}, Pose2{}};
  spec.team.formation_offsets_m = {Vec2(-0.2, 0.0), Vec2(0.2, 0.0)};
  spec.team.formation_edges = {{0, 1}};
  spec.team.goal_m = Vec2(1.0, 0.0);
  spec.team.robot_radius_m = 0.05;
  spec.obstacles.emplace_back(geometry::Polygon({{2, -0.5}, {3, -0.5}, {3, 0.5}, {2, 0.5}}),
                              sim::Fixed{});
  return spec;
}

sim::RobotSample at(double x, double solve_ms,
                    control::StepStatus status = control::StepStatus::Ok) {
  sim::RobotSample s;
  s.pose.position_m = Vec2(x, 0.0);
  s.point_m = s.pose.position_m;
  s.solve_time_s = solve_ms * 1e-3;
  s.perception_time_s = 0.5 * solve_ms * 1e-3;
  s.status = status;
  return s;
}

// Three instants worked out by hand (see the comments for each figure).
sim::RunRecord hand_record() {
  sim::RunRecord r;
  r.time_s = {0.0, 0.1, 0.2};
  r.samples = {{at(0.0, 1.0), at(0.4, 3.0)},                                     // error 0
               {at(0.5, 2.0, control::StepStatus::SafeFallback), at(1.0, 2.0)},  // error 0.1
               {at(0.78, 0.0), at(1.2, 0.0)}};  // error 0.02, centre (0.99, 0): goal
  r.samples[0][0].mode = "nominal";
  r.samples[0][1].mode = "slack";
  r.samples[1][0].mode = "nominal";
  r.samples[1][1].mode = "nominal";
  return r;
}

TEST(Metrics, HandComputedRun) {
  const RunMetrics m = compute_metrics(two_robot_spec(), hand_record(), "test");
  EXPECT_EQ(m.steps, 2);
  EXPECT_EQ(m.robots, 2);
  EXPECT_EQ(m.obstacles, 1);
  EXPECT_NEAR(m.final_formation_error_m, 0.02, 1e-12);
  EXPECT_NEAR(m.avg_formation_error_m, (0.0 + 0.1 + 0.02) / 3.0, 1e-12);
  EXPECT_TRUE(m.reached_goal);
  ASSERT_TRUE(m.time_to_goal_s);
  EXPECT_DOUBLE_EQ(*m.time_to_goal_s, 0.2);
  EXPECT_NEAR(m.min_robot_obstacle_distance_m, 0.8 - 0.05, 1e-12);  // robot 1 at x = 1.2
  EXPECT_NEAR(m.min_robot_robot_distance_m, 0.4 - 0.1, 1e-12);      // first instant
  EXPECT_EQ(m.collisions, 0);
  EXPECT_NEAR(m.avg_solve_time_ms, 2.0, 1e-12);  // (1 + 3 + 2 + 2) / 4
  EXPECT_NEAR(m.max_solve_time_ms, 3.0, 1e-12);
  EXPECT_NEAR(m.avg_step_solve_time_ms, 4.0, 1e-12);  // (4 + 4) / 2 steps
  EXPECT_NEAR(m.avg_perception_time_ms, 1.0, 1e-12);  // half of each solve time
  EXPECT_NEAR(m.max_perception_time_ms, 1.5, 1e-12);
  EXPECT_EQ(m.qp_fallbacks, 1);
  EXPECT_FALSE(m.deadlock);
  // Modes of the 4 robot-steps (the final instant has none): 3 nominal, 1 slack.
  ASSERT_EQ(m.mode_time_fraction.size(), 2U);
  EXPECT_EQ(m.mode_time_fraction[0].first, "nominal");
  EXPECT_DOUBLE_EQ(m.mode_time_fraction[0].second, 0.75);
  EXPECT_EQ(m.mode_time_fraction[1].first, "slack");
  EXPECT_DOUBLE_EQ(m.mode_time_fraction[1].second, 0.25);
}

// The same run instant by instant, worked out by hand: slot goals at x = 0.8 and 1.2, the block's
// face at x = 2, radius 0.05.
TEST(Metrics, HandComputedSeries) {
  RunTimeseries series;
  (void)compute_metrics(two_robot_spec(), hand_record(), "test", &series);
  ASSERT_EQ(series.instants.size(), 3U);
  const double goal[] = {0.8, 0.25, 0.01};  // the centre's distance from (1, 0)
  const double error[] = {0.0, 0.1, 0.02};
  const double pair[] = {0.3, 0.4, 0.32};  // ‖p_0 − p_1‖ − 2r
  const double clearance[][2] = {{1.95, 1.55}, {1.45, 0.95}, {1.17, 0.75}};
  for (std::size_t k = 0; k < 3; ++k) {
    const InstantFigures& f = series.instants[k];
    EXPECT_NEAR(f.goal_distance_m, goal[k], 1e-12) << k;
    EXPECT_NEAR(f.formation_error_m, error[k], 1e-12) << k;
    EXPECT_NEAR(f.min_robot_robot_distance_m, pair[k], 1e-12) << k;
    EXPECT_NEAR(f.min_robot_obstacle_distance_m, clearance[k][1], 1e-12) << k;
    EXPECT_EQ(f.min_static_obstacle_distance_m, f.min_robot_obstacle_distance_m) << k;
    EXPECT_EQ(f.contacts, 0) << k;
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_NEAR(series.obstacle_clearance_m[2 * k + i], clearance[k][i], 1e-12) << k << i;
    }
  }
}

// The goal is reached when the centre is (0.2 s, robot 0 still 0.1 m short of its slot), the
// team settles when every robot is within the tolerance of its slot (0.3 s).
TEST(Metrics, TheTeamSettlesWhenEveryRobotIsAtItsSlot) {
  sim::RunRecord r = hand_record();
  r.samples[2] = {at(0.7, 0.0), at(1.3, 0.0)};  // centre (1.0, 0): goal; 0.1 m off each slot
  r.time_s.push_back(0.3);
  r.samples.push_back({at(0.79, 0.0), at(1.24, 0.0)});  // 0.01 and 0.04 m off
  RunMetrics m = compute_metrics(two_robot_spec(), r, "test");
  ASSERT_TRUE(m.time_to_goal_s);
  EXPECT_DOUBLE_EQ(*m.time_to_goal_s, 0.2);
  ASSERT_TRUE(m.time_to_settle_s);
  EXPECT_DOUBLE_EQ(*m.time_to_settle_s, 0.3);
  r.samples[3][1] = at(1.26, 0.0);  // 0.06 m off: never settled
  m = compute_metrics(two_robot_spec(), r, "test");
  EXPECT_FALSE(m.time_to_settle_s);
  EXPECT_THAT(to_json(m), ::testing::HasSubstr("\"time_to_settle_s\": null"));
}

TEST(Metrics, CountsContactsPerInstantAndPair) {
  sim::RunRecord r = hand_record();
  r.samples[1] = {at(0.5, 0.0), at(0.58, 0.0)};  // 0.08 apart: −0.02
  r.samples[2] = {at(1.98, 0.0), at(2.5, 0.0)};  // robot 0 grazes, robot 1 inside the obstacle
  const RunMetrics m = compute_metrics(two_robot_spec(), r, "test");
  EXPECT_NEAR(m.min_robot_robot_distance_m, -0.02, 1e-12);
  EXPECT_NEAR(m.min_robot_obstacle_distance_m, -0.5 - 0.05, 1e-12);
  EXPECT_EQ(m.collisions, 3);  // the pair at 0.1 s, both robots with the obstacle at 0.2 s
  EXPECT_EQ(m.robot_contacts, 1);
  EXPECT_EQ(m.static_obstacle_contacts, 2);
  EXPECT_EQ(m.moving_obstacle_contacts, 0);
  EXPECT_NEAR(m.min_static_obstacle_distance_m, -0.5 - 0.05, 1e-12);
  EXPECT_FALSE(m.reached_goal);
  EXPECT_FALSE(m.time_to_goal_s);
}

// The robot pairs are read off a grid; a loop over every pair is the oracle. Random crowds, some
// packed (contacts, some blocked at a teammate's surface), some sparse (the closest pair far
// apart), moving from instant to instant.
TEST(Metrics, RobotPairFiguresEqualALoopOverEveryPair) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 2 + trial % 13 * 3;
    const double spread_m = trial % 3 == 0 ? 20.0 : 0.05 * n;
    sim::SimulationSpec spec = two_robot_spec();
    spec.starts.assign(static_cast<std::size_t>(n), Pose2{});
    spec.team.formation_offsets_m.clear();
    spec.team.formation_edges.clear();
    for (int i = 0; i < n; ++i) spec.team.formation_offsets_m.emplace_back(0.1 * i, 0.0);
    sim::RunRecord r;
    int expected_contacts = 0;
    double expected_min = std::numeric_limits<double>::infinity();
    std::vector<sim::RobotSample> robots(static_cast<std::size_t>(n));
    for (auto& robot : robots) {
      robot.pose.position_m = Vec2(-5.0 - spread_m * unit(rng), spread_m * unit(rng));
    }
    std::vector<double> instant_min;  // this instant's closest pair
    for (int k = 0; k < 6; ++k) {
      expected_min = std::numeric_limits<double>::infinity();
      for (auto& robot : robots) {
        robot.pose.position_m += Vec2(0.3 * unit(rng) - 0.15, 0.3 * unit(rng) - 0.15);
        robot.point_m = robot.pose.position_m;
        robot.blocked_by_robot = unit(rng) < 0.3;
        robot.blocked_depth_m = robot.blocked_by_robot ? 0.02 * unit(rng) : 0.0;
      }
      if (k % 2 == 1) {  // a pair left exactly touching, as ContactModel::Block leaves it
        robots[1].pose.position_m = robots[0].pose.position_m + Vec2(0.1, 0.0);
      }
      for (std::size_t i = 0; i < robots.size(); ++i) {
        for (std::size_t j = i + 1; j < robots.size(); ++j) {
          double d = (robots[i].pose.position_m - robots[j].pose.position_m).norm() - 0.1;
          if (robots[i].blocked_by_robot && robots[j].blocked_by_robot && d < 1e-6) {
            d = std::min(d, -std::max(robots[i].blocked_depth_m, robots[j].blocked_depth_m));
          }
          expected_min = std::min(expected_min, d);
          expected_contacts += d < 0.0 ? 1 : 0;
        }
      }
      r.time_s.push_back(0.1 * k);
      r.samples.push_back(robots);
      instant_min.push_back(expected_min);
    }
    RunTimeseries series;
    const RunMetrics m = compute_metrics(spec, r, "test", &series);
    for (std::size_t k = 0; k < instant_min.size(); ++k) {
      EXPECT_EQ(series.instants[k].min_robot_robot_distance_m, instant_min[k]) << trial;
    }
    EXPECT_EQ(m.robot_contacts, expected_contacts) << "trial " << trial;
    EXPECT_EQ(m.min_robot_robot_distance_m,
              *std::min_element(instant_min.begin(), instant_min.end()))
        << "trial " << trial;
  }
}

// The robot–obstacle figures skip shapes whose box is out of reach; every robot against every
// shape is the oracle (a static block and an oscillating one, robots around and inside them,
// some blocked at a surface, some halted).
TEST(Metrics, ObstacleFiguresEqualALoopOverEveryRobotAndShape) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    sim::SimulationSpec spec = two_robot_spec();  // a static block on x in [2, 3], y in [-0.5, 0.5]
    spec.obstacles.emplace_back(geometry::Polygon({{0, 1}, {0.5, 1}, {0.5, 1.4}, {0, 1.4}}),
                                sim::Oscillation{Vec2::UnitX(), 0.8, 4.0, 0.0});
    const int n = 2 + trial;
    spec.starts.assign(static_cast<std::size_t>(n), Pose2{});
    spec.team.formation_offsets_m.assign(static_cast<std::size_t>(n), Vec2::Zero());
    spec.team.formation_edges.clear();
    const double spread_m = trial % 2 == 0 ? 4.0 : 40.0;
    sim::RunRecord r;
    double expected_min = std::numeric_limits<double>::infinity();
    double expected_static_min = expected_min;
    long expected_static = 0;
    long expected_moving = 0;
    long expected_halted = 0;
    std::vector<double> expected_clearance;  // [k · n + i]
    std::vector<double> expected_instant_min;
    std::vector<int> expected_instant_contacts;
    for (int k = 0; k < 5; ++k) {
      const double t = 0.7 * k;
      std::vector<sim::RobotSample> robots(static_cast<std::size_t>(n));
      for (auto& robot : robots) {
        robot.pose.position_m = Vec2(spread_m * (unit(rng) - 0.3), spread_m * (unit(rng) - 0.5));
        if (unit(rng) < 0.3) robot.pose.position_m = Vec2(2.0 + unit(rng), unit(rng) - 0.5);
        robot.point_m = robot.pose.position_m;
        robot.blocked_by_static = unit(rng) < 0.3;
        robot.pushed_by_mover = unit(rng) < 0.3;
        robot.blocked_depth_m = 0.02 * unit(rng);
        robot.halted = unit(rng) < 0.1;
      }
      std::vector<double> clearance(static_cast<std::size_t>(n),
                                    std::numeric_limits<double>::infinity());
      int contacts = 0;
      for (const sim::MovingObstacle& o : spec.obstacles) {
        const geometry::Polygon shape = o.shape_at(t);
        for (std::size_t i = 0; i < robots.size(); ++i) {
          const sim::RobotSample& robot = robots[i];
          double d = geometry::signed_distance(shape, robot.pose.position_m).distance_m - 0.05;
          const bool blocked = o.is_static() ? robot.blocked_by_static : robot.pushed_by_mover;
          if (blocked && d < 1e-6) d = std::min(d, -robot.blocked_depth_m);
          if (!o.is_static() && robot.halted) {
            expected_halted += d < 0.0 ? 1 : 0;
            continue;
          }
          expected_min = std::min(expected_min, d);
          clearance[i] = std::min(clearance[i], d);
          contacts += d < 0.0 ? 1 : 0;
          if (o.is_static()) {
            expected_static_min = std::min(expected_static_min, d);
            expected_static += d < 0.0 ? 1 : 0;
          } else {
            expected_moving += d < 0.0 ? 1 : 0;
          }
        }
      }
      for (std::size_t i = 0; i < robots.size(); ++i) {  // and the robot pairs' (none blocked)
        for (std::size_t j = i + 1; j < robots.size(); ++j) {
          contacts += (robots[i].pose.position_m - robots[j].pose.position_m).norm() < 0.1 ? 1 : 0;
        }
      }
      expected_clearance.insert(expected_clearance.end(), clearance.begin(), clearance.end());
      expected_instant_min.push_back(*std::min_element(clearance.begin(), clearance.end()));
      expected_instant_contacts.push_back(contacts);
      r.time_s.push_back(t);
      r.samples.push_back(robots);
    }
    RunTimeseries series;
    const RunMetrics m = compute_metrics(spec, r, "test", &series);
    // The figures are the same with and without the series.
    EXPECT_EQ(to_json(m), to_json(compute_metrics(spec, r, "test"))) << trial;
    EXPECT_EQ(series.obstacle_clearance_m, expected_clearance) << trial;
    ASSERT_EQ(series.instants.size(), expected_instant_min.size());
    for (std::size_t k = 0; k < expected_instant_min.size(); ++k) {
      EXPECT_EQ(series.instants[k].min_robot_obstacle_distance_m, expected_instant_min[k]);
      EXPECT_EQ(series.instants[k].contacts, expected_instant_contacts[k]) << trial << " " << k;
    }
    EXPECT_EQ(m.min_robot_obstacle_distance_m, expected_min) << trial;
    EXPECT_EQ(m.min_static_obstacle_distance_m, expected_static_min) << trial;
    EXPECT_EQ(m.static_obstacle_contacts, expected_static) << trial;
    EXPECT_EQ(m.moving_obstacle_contacts, expected_moving) << trial;
    EXPECT_EQ(m.halted_robot_contacts, expected_halted) << trial;
  }
}

TEST(Metrics, JsonHasExactlyTheDocumentedKeys) {
  sim::RunRecord r = hand_record();
  r.samples[2] = {at(0.0, 0.0), at(0.4, 0.0)};
  const std::string json = to_json(compute_metrics(two_robot_spec(), r, "distributed_cbf"));
  const std::vector<std::string> keys{"scenario",
                                      "controller",
                                      "robots",
                                      "obstacles",
                                      "steps",
                                      "dt_s",
                                      "perception",
                                      "contact",
                                      "sensor",
                                      "max_outline_error_m",
                                      "max_velocity_error_mps",
                                      "reached_goal",
                                      "deadlock",
                                      "stop_reason",
                                      "goal_mode",
                                      "time_to_goal_s",
                                      "time_to_settle_s",
                                      "final_formation_error_m",
                                      "avg_formation_error_m",
                                      "min_robot_obstacle_distance_m",
                                      "min_robot_robot_distance_m",
                                      "min_static_obstacle_distance_m",
                                      "collisions",
                                      "static_obstacle_contacts",
                                      "moving_obstacle_contacts",
                                      "robot_contacts",
                                      "halted_robot_contacts",
                                      "avg_solve_time_ms",
                                      "max_solve_time_ms",
                                      "avg_step_solve_time_ms",
                                      "avg_perception_time_ms",
                                      "max_perception_time_ms",
                                      "qp_fallbacks",
                                      "slack_steps",
                                      "max_safety_slack_m",
                                      "messages",
                                      "sent",
                                      "lost",
                                      "avg_bytes",
                                      "max_bytes",
                                      "beacons_sent",
                                      "mode_time_fraction",
                                      "nominal",
                                      "slack"};
  std::size_t position = 0;
  for (const std::string& key : keys) {
    const std::size_t found = json.find("\"" + key + "\"", position);
    ASSERT_NE(found, std::string::npos) << key;
    position = found;
  }
  EXPECT_EQ(static_cast<std::size_t>(std::count(json.begin(), json.end(), ':')), keys.size());
  EXPECT_THAT(json, ::testing::HasSubstr("\"time_to_goal_s\": null"));
  EXPECT_THAT(json, ::testing::HasSubstr("\"controller\": \"distributed_cbf\""));
}

}  // namespace
}  // namespace safeform::metrics
