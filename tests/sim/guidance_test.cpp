// Guidance (docs/planning.md) and the run's goal and no-progress stops, end to end.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "safeform/control/composed.hpp"
#include "safeform/metrics/metrics.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::sim {
namespace {

geometry::Polygon box(double x0, double y0, double x1, double y1) {
  return geometry::Polygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

// A U opening toward the robot (−x), 1.2 m wide and 0.9 m deep, walls 0.12 m thick.
geometry::Polygon u_trap() {
  return geometry::Polygon({{-0.4, -0.6},
                            {0.5, -0.6},
                            {0.5, 0.6},
                            {-0.4, 0.6},
                            {-0.4, 0.48},
                            {0.38, 0.48},
                            {0.38, -0.48},
                            {-0.4, -0.48}});
}

// One robot at (−1.5, 0) heading for (1.5, 0), oracle perception.
SimulationSpec lone_robot() {
  SimulationSpec spec;
  spec.name = "lone_robot";
  spec.steps = 1500;
  spec.team.formation_offsets_m = {Vec2::Zero()};
  spec.team.goal_m = Vec2(1.5, 0.0);
  spec.team.robot_radius_m = 0.045;
  spec.starts = {Pose2{.position_m = Vec2(-1.5, 0.0), .heading_rad = 0.0}};
  spec.stop_at_goal = true;
  return spec;
}

ControllerFactory composed_with_tree(const std::string& tree) {
  return [tree](int robot, const control::TeamSpec& team) {
    control::ComposedParams params;
    params.tree_file = std::string(SAFEFORM_TREE_DIR) + "/" + tree;
    return std::make_unique<control::ComposedController>(robot, team, params);
  };
}

metrics::RunMetrics run(const SimulationSpec& spec, const std::string& tree) {
  return metrics::compute_metrics(spec, run_simulation(spec, composed_with_tree(tree)), "composed");
}

TEST(Guidance, TheFormationTreeLeavesAUTrapThatTheStraightLineLawCannot) {
  SimulationSpec spec = lone_robot();
  spec.obstacles.emplace_back(u_trap(), Fixed{});
  const metrics::RunMetrics guided = run(spec, "formation.xml");
  EXPECT_TRUE(guided.reached_goal);
  EXPECT_EQ(guided.stop_reason, "goal_reached");
  EXPECT_EQ(guided.collisions, 0);
  const metrics::RunMetrics straight = run(spec, "straight_line.xml");
  EXPECT_FALSE(straight.reached_goal);
  EXPECT_EQ(straight.stop_reason, "no_progress");
  EXPECT_TRUE(straight.failed());
}

TEST(Guidance, TheTraceRecordsThePathWhileTheRobotFollowsOne) {
  SimulationSpec spec = lone_robot();
  spec.obstacles.emplace_back(u_trap(), Fixed{});
  spec.trace_robot = 0;
  const RunRecord record = run_simulation(spec, composed_with_tree("formation.xml"));
  ASSERT_EQ(record.trace.size() + 1, record.time_s.size());  // no step from the final state
  // The straight line crosses the U from the first step; the path leaves it round one side.
  const std::vector<Vec2>& path = record.trace.front().path_m;
  ASSERT_GE(path.size(), 2U);
  EXPECT_LT((path.back() - spec.team.goal_m).norm(), 1e-9);
  const bool round_the_u = std::any_of(path.begin(), path.end(), [](const Vec2& p) {
    return std::abs(p.y()) > 0.6 && p.x() > -0.4 && p.x() < 0.5;
  });
  EXPECT_TRUE(round_the_u);
  // Past the U, with the goal in sight, it keeps the straight-line law and no path.
  EXPECT_TRUE(record.trace.back().path_m.empty());
}

TEST(Guidance, AFormationStalledOnItsWayRoundATrapDetoursAlongThePathNotIntoTheTrap) {
  // The campaign's traps_12 (oracle): a triangle of three robots, a U 1.71 m wide and 0.85 m deep
  // opening toward it, the goal behind it. Stalled at the U's mouth while its path went round
  // the top, a robot detoured toward the heading that saw most of the straight line to its slot
  // free, which crossed the U's back wall: into the U, where the team stalled until no_progress
  // (t = 32 s). A detour now judges the headings by the line to the path's waypoint.
  SimulationSpec spec;
  spec.name = "trap_triangle";
  spec.steps = 1535;
  spec.seed = 12;
  spec.stop_at_goal = true;
  spec.team.formation_offsets_m = {Vec2(0.1922, 0.0), Vec2(-0.0961, 0.1665),
                                   Vec2(-0.0961, -0.1665)};
  spec.team.formation_edges = {{0, 1}, {1, 2}, {2, 0}};
  spec.team.goal_m = Vec2(1.8372, 0.1556);
  spec.team.robot_radius_m = 0.045;
  spec.team.communication_range_m = 1.2;
  spec.starts = {Pose2{.position_m = Vec2(-1.6450, 0.1853), .heading_rad = 0.0},
                 Pose2{.position_m = Vec2(-1.9333, 0.3518), .heading_rad = 0.0},
                 Pose2{.position_m = Vec2(-1.9333, 0.0189), .heading_rad = 0.0}};
  spec.obstacles.emplace_back(geometry::Polygon({{-0.2797, -0.6976},
                                                 {0.5718, -0.6976},
                                                 {0.5718, 1.0087},
                                                 {-0.2797, 1.0087},
                                                 {-0.2797, 0.9055},
                                                 {0.4686, 0.9055},
                                                 {0.4686, -0.5944},
                                                 {-0.2797, -0.5944}}),
                              Fixed{});
  const ControllerFactory factory = [](int robot, const control::TeamSpec& team) {
    control::ComposedParams params;
    params.tree_file = std::string(SAFEFORM_TREE_DIR) + "/formation.xml";
    params.robot_distance_m = 0.1;
    return std::make_unique<control::ComposedController>(robot, team, params);
  };
  const metrics::RunMetrics m =
      metrics::compute_metrics(spec, run_simulation(spec, factory), "composed");
  EXPECT_TRUE(m.reached_goal);
  EXPECT_EQ(m.stop_reason, "goal_reached");
  EXPECT_EQ(m.collisions, 0);
}

TEST(Guidance, APriorMapWithAMissingAndAnExtraObstacleIsCorrectedBySensing) {
  SimulationSpec spec = lone_robot();
  spec.obstacles.emplace_back(u_trap(), Fixed{});    // missing from the map
  spec.team.prior_map = {box(0.9, -0.8, 1.0, 0.8)};  // not in the world
  const metrics::RunMetrics m = run(spec, "formation.xml");
  EXPECT_TRUE(m.reached_goal);
  EXPECT_EQ(m.collisions, 0);
}

control::AgentInput input_at(const Vec2& position_m, double time_s,
                             std::span<const control::ObstacleEstimate> obstacles) {
  control::AgentInput in;
  in.time_s = time_s;
  in.self.position_m = position_m;
  in.obstacles = obstacles;
  return in;
}

control::TeamSpec lone_team() {
  control::TeamSpec team;
  team.formation_offsets_m = {Vec2::Zero()};
  team.goal_m = Vec2(1.0, 0.0);
  team.robot_radius_m = 0.045;
  return team;
}

TEST(Guidance, AnExtraPriorObstacleIsClearedOnceItIsInViewAndNotSeen) {
  control::TeamSpec team = lone_team();
  team.prior_map = {box(0.3, -0.5, 0.4, 0.5)};
  control::ComposedController robot(0, team);
  control::AgentOutput out;
  (void)robot.step(input_at({-2.0, 0.0}, 0.0, {}), out);
  EXPECT_TRUE(robot.map().blocked_at({0.3, 0.0}));  // 2.3 m away: kept
  EXPECT_TRUE(robot.path().active());               // and planned round
  (void)robot.step(input_at({-0.3, 0.0}, 0.1, {}), out);
  EXPECT_FALSE(robot.map().blocked_at({0.3, 0.0}));  // 0.6 m away and nothing seen there
  (void)robot.step(input_at({-0.3, 0.0}, 0.2, {}), out);
  EXPECT_FALSE(robot.path().active());  // the straight line is clear again
  EXPECT_EQ(robot.clf_target_m(), team.goal_m);
}

// A wall the robot cannot see this step stays on its map: behind a teammate (lidar runs inside a
// U trap erased the U's back wall where teammates hid it, and planned through it), or behind an
// obstacle it perceives, here one estimated moving, which is not marked itself.
TEST(Guidance, AWallHiddenBehindATeammateOrAnotherObstacleStaysOnTheMap) {
  control::TeamSpec team = lone_team();
  team.prior_map = {box(0.3, -0.5, 0.4, 0.5)};
  control::ComposedController robot(0, team);
  control::AgentOutput out;
  control::AgentInput in = input_at({-0.3, 0.0}, 0.0, {});
  const std::vector<Vec2> teammate{Vec2(0.0, 0.0)};
  in.sensed_robots_m = teammate;
  (void)robot.step(in, out);  // the map is made and the prior marked: nothing is cleared yet
  in.time_s = 0.1;
  (void)robot.step(in, out);
  EXPECT_TRUE(robot.map().blocked_at({0.3, 0.0}));   // behind the teammate
  EXPECT_FALSE(robot.map().blocked_at({0.3, 0.4}));  // seen past it, and nothing there

  control::ComposedController other(0, team);
  const std::vector<control::ObstacleEstimate> mover{
      {box(-0.05, -0.1, 0.05, 0.1), Vec2(0.0, 0.1), Vec2::Zero(), 0.0, 1.0}};
  (void)other.step(input_at({-0.3, 0.0}, 0.0, mover), out);
  (void)other.step(input_at({-0.3, 0.0}, 0.1, mover), out);
  EXPECT_TRUE(other.map().blocked_at({0.3, 0.0}));  // behind the mover
  EXPECT_FALSE(other.map().blocked_at({0.3, 0.45}));
}

TEST(Guidance, ReplansWhenTheMapChanges) {
  control::ComposedController robot(0, lone_team());
  control::AgentOutput out;
  // A wall open at its top end: the path goes over it.
  std::vector<control::ObstacleEstimate> seen{{box(-0.05, -1.5, 0.05, 0.4)}};
  (void)robot.step(input_at({-0.5, 0.0}, 0.0, seen), out);
  ASSERT_TRUE(robot.path().active());
  double highest = -1e9;
  for (const Vec2& p : robot.path().path().points_m) highest = std::max(highest, p.y());
  EXPECT_GT(highest, 0.4);
  // It turns out to close the top and open at the bottom (what is not seen within
  // map_clear_range_m is forgotten): once replanned, the path goes under.
  seen = {{box(-0.05, -0.4, 0.05, 1.5)}};
  double lowest = 1e9;
  for (int k = 1; k <= 30; ++k) {
    (void)robot.step(input_at({-0.5, 0.0}, 0.1 * k, seen), out);
  }
  ASSERT_TRUE(robot.path().active());
  for (const Vec2& p : robot.path().path().points_m) lowest = std::min(lowest, p.y());
  EXPECT_LT(lowest, -0.4);
}

TEST(Simulation, AGoalEnclosedByWallsStopsWithNoProgress) {
  SimulationSpec spec = lone_robot();
  spec.no_progress_s = 10.0;
  for (const geometry::Polygon& wall : {box(1.0, -0.5, 2.0, -0.4), box(1.0, 0.4, 2.0, 0.5),
                                        box(1.0, -0.4, 1.1, 0.4), box(1.9, -0.4, 2.0, 0.4)}) {
    spec.obstacles.emplace_back(wall, Fixed{});
  }
  const metrics::RunMetrics m = run(spec, "formation.xml");
  EXPECT_EQ(m.stop_reason, "no_progress");
  EXPECT_FALSE(m.reached_goal);
  EXPECT_EQ(m.collisions, 0);
  EXPECT_LT(m.steps, spec.steps);
}

// A robot that has reached its goal and is then pushed off it by a block crossing the goal
// slowly (0.3 m at 0.02 m/s: it stands off the goal for longer than no_progress_s) has not failed:
// the run goes on to its step limit, and reports the goal reached.
TEST(Simulation, ARunThatReachedItsGoalDoesNotStopForNoProgressWhenPushedOff) {
  SimulationSpec spec = lone_robot();
  spec.stop_at_goal = false;
  spec.no_progress_s = 10.0;
  spec.steps = 900;
  spec.obstacles.emplace_back(box(1.35, -1.35, 1.65, -1.05),
                              WaypointLoop{{Vec2(0.0, 0.0), Vec2(0.0, 2.4)}, 0.02});
  const RunRecord record = run_simulation(spec, composed_with_tree("formation.xml"));
  const metrics::RunMetrics m = metrics::compute_metrics(spec, record, "composed");
  ASSERT_TRUE(m.time_to_goal_s.has_value());
  double longest_off_s = 0.0;
  double off_since_s = -1.0;
  for (std::size_t k = 0; k < record.time_s.size(); ++k) {
    const double t = record.time_s[k];
    const bool off =
        (record.samples[k][0].pose.position_m - spec.team.goal_m).norm() > spec.goal_tolerance_m;
    if (t < *m.time_to_goal_s || !off) {
      off_since_s = -1.0;
      continue;
    }
    if (off_since_s < 0.0) off_since_s = t;
    longest_off_s = std::max(longest_off_s, t - off_since_s);
  }
  EXPECT_GT(longest_off_s, spec.no_progress_s);  // it was pushed off for that long
  EXPECT_EQ(m.stop_reason, "step_limit");
  EXPECT_EQ(m.steps, spec.steps);
  EXPECT_EQ(m.collisions, 0);
}

TEST(Simulation, EverySlotCountsTheGoalOnlyWhenEachRobotIsAtItsSlot) {
  // An antipodal swap of two robots: the centre is at the goal from the start.
  SimulationSpec spec = lone_robot();
  spec.team.formation_offsets_m = {{0.5, 0.0}, {-0.5, 0.0}};
  spec.team.formation_edges = {{0, 1}};
  spec.team.goal_m = Vec2::Zero();
  spec.starts = {Pose2{.position_m = Vec2(-0.5, 0.0)}, Pose2{.position_m = Vec2(0.5, 0.0)}};
  spec.steps = 50;
  spec.stop_at_goal = false;
  const metrics::RunMetrics centre = run(spec, "formation.xml");
  ASSERT_TRUE(centre.time_to_goal_s.has_value());
  EXPECT_EQ(*centre.time_to_goal_s, 0.0);
  spec.goal_mode = GoalMode::EverySlot;
  spec.steps = 1500;
  spec.stop_at_goal = true;
  const metrics::RunMetrics every = run(spec, "formation.xml");
  EXPECT_EQ(every.goal_mode, "every_slot");
  ASSERT_TRUE(every.time_to_goal_s.has_value());
  EXPECT_GT(*every.time_to_goal_s, 1.0 / 0.2);  // each robot covers 1 m at ≤ 0.2 m/s
  EXPECT_EQ(every.stop_reason, "goal_reached");
  EXPECT_EQ(every.collisions, 0);
}

}  // namespace
}  // namespace safeform::sim
