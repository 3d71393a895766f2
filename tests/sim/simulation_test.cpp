#include "safeform/sim/simulation.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "safeform/control/composed.hpp"
#include "safeform/control/registry.hpp"
#include "safeform/core/error.hpp"
#include "safeform/geometry/signed_distance.hpp"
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

// Each formation edge's tolerances at each instant are what the two ends' controllers hold: the
// traced robot's trace names its own; a controller without tolerances records NaN, as does the
// final instant.
TEST(Simulation, RecordsEachEdgesTolerancesAsItsControllersHoldThem) {
  SimulationSpec spec = square_team();
  spec.steps = 120;
  spec.perception = Perception::Lidar;
  spec.trace_robot = 2;
  const RunRecord composed = run_simulation(spec, by_name("composed"));
  const std::size_t edges = spec.team.formation_edges.size();
  ASSERT_EQ(composed.edge_tolerances.size(), composed.samples.size() * edges);
  int checked = 0;
  bool raised = false;
  for (std::size_t k = 0; k + 1 < composed.samples.size(); ++k) {
    for (std::size_t e = 0; e < edges; ++e) {
      const auto [i, j] = spec.team.formation_edges[e];
      const EdgeTolerance& tolerance = composed.edge_tolerances[k * edges + e];
      raised = raised || tolerance.by_first_m > control::ComposedParams{}.tolerance_nominal_m;
      if (i != 2 && j != 2) continue;
      const int other = i == 2 ? j : i;
      const double mine = i == 2 ? tolerance.by_first_m : tolerance.by_second_m;
      const auto& values = composed.trace[k].values;
      const auto traced = std::find_if(values.begin(), values.end(), [&](const auto& v) {
        return v.first == fmt::format("tolerance_{}_m", other);
      });
      ASSERT_NE(traced, values.end());
      EXPECT_EQ(mine, traced->second) << k;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
  EXPECT_TRUE(raised);  // the tube widened somewhere: not a constant
  for (std::size_t e = 0; e < edges; ++e) {
    EXPECT_TRUE(
        std::isnan(composed.edge_tolerances[composed.edge_tolerances.size() - 1 - e].by_first_m));
  }
  spec.trace_robot = -1;
  const RunRecord filter = run_simulation(spec, by_name("distributed_cbf"));
  for (const EdgeTolerance& t : filter.edge_tolerances) {
    ASSERT_TRUE(std::isnan(t.by_first_m) && std::isnan(t.by_second_m));
  }
}

// Simulation::halt stops a robot from the next step on, as a RobotFault at that instant would.
TEST(Simulation, HaltStopsARobotFromTheNextStepAsAFaultWould) {
  SimulationSpec spec = square_team();
  spec.steps = 40;
  Simulation halted(spec, by_name("composed"));
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(halted.step());
  halted.halt(1);
  while (halted.step()) {
  }
  spec.faults = {{1, 1.0}};  // the same robot at the same instant, as a scenario's fault
  const RunRecord faulted = run_simulation(spec, by_name("composed"));
  const RunRecord& record = halted.record();
  ASSERT_EQ(record.samples.size(), faulted.samples.size());
  for (std::size_t k = 0; k < record.samples.size(); ++k) {
    for (std::size_t i = 0; i < record.samples[k].size(); ++i) {
      ASSERT_EQ(record.samples[k][i].pose.position_m, faulted.samples[k][i].pose.position_m)
          << k << " " << i;
      ASSERT_EQ(record.samples[k][i].halted, faulted.samples[k][i].halted) << k << " " << i;
    }
  }
  // After 10 steps the next is step 10, at t = 1.0 s: halted there, and still from then on.
  EXPECT_FALSE(record.samples[9][1].halted);
  EXPECT_TRUE(record.samples[10][1].halted);
  EXPECT_EQ(record.samples[10][1].pose.position_m, record.samples[39][1].pose.position_m);
  EXPECT_NE(record.samples[9][0].pose.position_m, record.samples[39][0].pose.position_m);
}

// resume undoes halt from the next step on: halted in between, moving again after; undone before
// any step, the run is the unhalted one exactly. A scenario's fault is never undone.
TEST(Simulation, ResumeUndoesAHaltFromTheNextStepButNotAFault) {
  SimulationSpec spec = square_team();
  spec.steps = 40;
  const RunRecord free_run = run_simulation(spec, by_name("composed"));
  Simulation undone(spec, by_name("composed"));
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(undone.step());
  undone.halt(1);
  EXPECT_TRUE(undone.resume(1));
  while (undone.step()) {
  }
  ASSERT_EQ(undone.record().samples.size(), free_run.samples.size());
  for (std::size_t k = 0; k < free_run.samples.size(); ++k) {
    for (std::size_t i = 0; i < free_run.samples[k].size(); ++i) {
      ASSERT_EQ(undone.record().samples[k][i].pose.position_m,
                free_run.samples[k][i].pose.position_m)
          << k << " " << i;
    }
  }

  Simulation paused(spec, by_name("composed"));
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(paused.step());
  paused.halt(1);
  for (int k = 10; k < 25; ++k) ASSERT_TRUE(paused.step());
  EXPECT_TRUE(paused.resume(1));
  while (paused.step()) {
  }
  const RunRecord& record = paused.record();
  EXPECT_FALSE(record.samples[9][1].halted);
  for (std::size_t k = 10; k < 25; ++k) EXPECT_TRUE(record.samples[k][1].halted) << k;
  for (std::size_t k = 25; k < record.samples.size(); ++k) {
    EXPECT_FALSE(record.samples[k][1].halted) << k;
  }
  EXPECT_EQ(record.samples[10][1].pose.position_m, record.samples[25][1].pose.position_m);
  EXPECT_NE(record.samples[25][1].pose.position_m, record.samples[39][1].pose.position_m);

  spec.faults = {{2, 1.0}};
  Simulation faulted(spec, by_name("composed"));
  for (int k = 0; k < 15; ++k) ASSERT_TRUE(faulted.step());
  EXPECT_FALSE(faulted.resume(2));
  while (faulted.step()) {
  }
  EXPECT_TRUE(faulted.record().samples[39][2].halted);
}

// goal_distance_m is what the goal test compares with the tolerance: the centre's distance, or
// with every_slot the farthest robot's from its slot; halted robots do not count.
TEST(Simulation, GoalDistanceIsWhatTheGoalTestCompares) {
  SimulationSpec spec = square_team();
  std::vector<RobotSample> robots(static_cast<std::size_t>(spec.team.size()));
  for (int i = 0; i < spec.team.size(); ++i) {
    robots[static_cast<std::size_t>(i)].point_m = spec.team.slot_goal(i) + Vec2(0.3, 0.0);
  }
  robots[1].point_m += Vec2(0.0, 0.4);  // from its slot: (0.3, 0.4), 0.5 m
  const double n = spec.team.size();
  EXPECT_NEAR(goal_distance_m(spec, robots), Vec2(0.3, 0.4 / n).norm(), 1e-12);
  spec.goal_mode = GoalMode::EverySlot;
  EXPECT_NEAR(goal_distance_m(spec, robots), 0.5, 1e-12);
  spec.goal_tolerance_m = 0.5 + 1e-9;
  EXPECT_TRUE(goal_reached(spec, robots));
  spec.goal_tolerance_m = 0.5 - 1e-9;
  EXPECT_FALSE(goal_reached(spec, robots));
  robots[1].halted = true;
  EXPECT_NEAR(goal_distance_m(spec, robots), 0.3, 1e-12);
  for (RobotSample& r : robots) r.halted = true;
  EXPECT_EQ(goal_distance_m(spec, robots), std::numeric_limits<double>::infinity());
}

// The robots of a step on 3 threads give the run of 1 thread, bit for bit: each robot senses and
// decides from the step's state and messages only (lidar, composed, with a trace and lossy links).
TEST(Simulation, ThreadsGiveTheSameRunAsOneThread) {
  SimulationSpec spec = square_team();
  spec.steps = 150;
  spec.perception = Perception::Lidar;
  spec.network.drop_probability = 0.2;
  spec.trace_robot = 2;
  const RunRecord one = run_simulation(spec, by_name("composed"));
  spec.threads = 3;
  const RunRecord three = run_simulation(spec, by_name("composed"));
  ASSERT_EQ(one.samples.size(), three.samples.size());
  for (std::size_t k = 0; k < one.samples.size(); ++k) {
    for (std::size_t i = 0; i < one.samples[k].size(); ++i) {
      const RobotSample& a = one.samples[k][i];
      const RobotSample& b = three.samples[k][i];
      ASSERT_EQ(a.pose.position_m, b.pose.position_m) << k << " " << i;
      ASSERT_EQ(a.pose.heading_rad, b.pose.heading_rad) << k << " " << i;
      ASSERT_EQ(a.command_mps, b.command_mps) << k << " " << i;
      ASSERT_EQ(a.mode, b.mode) << k << " " << i;
      ASSERT_EQ(a.status, b.status) << k << " " << i;
      ASSERT_EQ(a.safety_slack_m, b.safety_slack_m) << k << " " << i;
    }
  }
  ASSERT_EQ(one.trace.size(), three.trace.size());
  for (std::size_t k = 0; k < one.trace.size(); ++k) {
    ASSERT_EQ(one.trace[k].obstacles.size(), three.trace[k].obstacles.size()) << k;
  }
  EXPECT_EQ(one.max_outline_error_m, three.max_outline_error_m);
  EXPECT_EQ(one.max_velocity_error_mps, three.max_velocity_error_mps);
  EXPECT_EQ(one.messages_lost, three.messages_lost);
  EXPECT_EQ(one.stop, three.stop);
  spec.threads = -1;
  EXPECT_THROW(spec.validate(), Error);
}

// Stepping a Simulation by hand is run_simulation: the same samples, stop and counts; step()
// after the end does nothing; the record holds every step and the final state.
TEST(Simulation, SteppingByHandIsRunSimulation) {
  SimulationSpec spec = square_team();
  spec.obstacles.clear();
  spec.stop_at_goal = true;
  spec.steps = 2000;
  const RunRecord whole = run_simulation(spec, by_name("composed"));
  Simulation simulation(spec, by_name("composed"));
  int steps = 0;
  while (simulation.step()) {
    ++steps;
    ASSERT_EQ(simulation.steps_done(), steps);
    ASSERT_EQ(simulation.record().samples.size(), static_cast<std::size_t>(steps));
  }
  EXPECT_EQ(simulation.steps_done(), steps + 1);
  EXPECT_FALSE(simulation.step());
  EXPECT_EQ(simulation.steps_done(), steps + 1);
  const RunRecord stepped = simulation.take_record();
  EXPECT_EQ(stepped.stop, StopReason::GoalReached);
  ASSERT_EQ(stepped.samples.size(), static_cast<std::size_t>(steps) + 2);
  ASSERT_EQ(stepped.samples.size(), whole.samples.size());
  EXPECT_EQ(stepped.time_s, whole.time_s);
  for (std::size_t k = 0; k < whole.samples.size(); ++k) {
    for (std::size_t i = 0; i < whole.samples[k].size(); ++i) {
      ASSERT_EQ(stepped.samples[k][i].pose.position_m, whole.samples[k][i].pose.position_m) << k;
      ASSERT_EQ(stepped.samples[k][i].mode, whole.samples[k][i].mode) << k;
    }
  }
  EXPECT_EQ(stepped.messages_sent, whole.messages_sent);
  EXPECT_EQ(stepped.messages_delivered, whole.messages_delivered);
  EXPECT_FALSE(simulation.step());
  spec.steps = 0;
  EXPECT_THROW(Simulation(spec, by_name("composed")), Error);
}

// The observer sees every running robot's every step with what it sensed and was given, and
// that is enough to replay a robot's cycle: a fresh tracker and controller fed robot 1's scans,
// teammates and inputs give the commands of the run (lidar, lossy links, a robot halted).
TEST(Simulation, ObserverSeesEnoughToReplayARobotsCycle) {
  SimulationSpec spec = square_team();
  spec.steps = 120;
  spec.perception = Perception::Lidar;
  spec.network.drop_probability = 0.2;
  spec.faults = {{.robot = 3, .halt_at_s = 5.0}};
  struct Seen {
    double time_s;
    perception::Scan scan;
    std::vector<geometry::Disc> teammates;
    control::RobotState self;
    std::vector<control::NeighborMessage> inbox;
    std::vector<control::Beacon> beacons;
    std::vector<Vec2> sensed;
  };
  std::vector<Seen> robot1;
  std::vector<int> views_per_robot(4, 0);
  Simulation simulation(spec, by_name("composed"));
  simulation.set_observer([&](const RobotStepView& view) {
    ++views_per_robot[static_cast<std::size_t>(view.robot)];
    ASSERT_NE(view.scan, nullptr);
    ASSERT_NE(view.input, nullptr);
    EXPECT_EQ(view.input->robot, view.robot);
    EXPECT_EQ(view.input->time_s, view.time_s);
    if (view.robot != 1) return;
    robot1.push_back({view.time_s,
                      *view.scan,
                      {view.teammates.begin(), view.teammates.end()},
                      view.input->self,
                      {view.input->inbox.begin(), view.input->inbox.end()},
                      {view.input->beacons.begin(), view.input->beacons.end()},
                      {view.input->sensed_robots_m.begin(), view.input->sensed_robots_m.end()}});
  });
  while (simulation.step()) {
  }
  const RunRecord record = simulation.take_record();
  EXPECT_EQ(views_per_robot, (std::vector<int>{120, 120, 120, 50}));
  perception::ObstacleTracker tracker(spec.tracker, spec.lidar.range_noise_m);
  const std::unique_ptr<control::Controller> controller = by_name("composed")(1, spec.team);
  control::AgentOutput out;
  std::vector<control::ObstacleEstimate> perceived;
  std::vector<Vec2> points;
  ASSERT_EQ(robot1.size(), 120U);
  for (std::size_t k = 0; k < robot1.size(); ++k) {
    const Seen& seen = robot1[k];
    tracker.update(seen.scan, seen.teammates, seen.time_s);
    perceived.clear();
    for (const perception::EstimatedObstacle& e : tracker.estimates()) {
      perceived.push_back(
          {e.polygon, e.velocity_mps, e.acceleration_mps2, e.margin_m, e.confidence});
    }
    points.clear();
    for (std::size_t b = 0; b < seen.scan.ranges_m.size(); ++b) {
      if (seen.scan.hit(b)) points.push_back(seen.scan.point_m(b));
    }
    control::AgentInput in;
    in.robot = 1;
    in.time_s = seen.time_s;
    in.self = seen.self;
    in.obstacles = perceived;
    in.inbox = seen.inbox;
    in.beacons = seen.beacons;
    in.sensed_robots_m = seen.sensed;
    in.scan_points_m = points;
    (void)controller->step(in, out);
    ASSERT_EQ(out.command_mps, record.samples[k][1].command_mps) << k;
  }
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

// A team whose centre starts at its goal, each robot 0.15 m short of its slot: the goal is
// reached at once, and stop_at_goal waits until every robot is within goal_tolerance_m of its
// slot (the formation re-formed), or settle_s.
TEST(Simulation, AStopAtTheGoalWaitsForTheTeamToSettle) {
  SimulationSpec spec = square_team();
  spec.obstacles.clear();
  spec.stop_at_goal = true;
  spec.starts.clear();
  for (const Vec2& offset : spec.team.formation_offsets_m) {
    spec.starts.push_back(Pose2{.position_m = spec.team.goal_m + 0.25 * offset});
  }
  const auto run = [&](double settle_s) {
    spec.settle_s = settle_s;
    const RunRecord record = run_simulation(spec, by_name("composed"));
    EXPECT_EQ(record.stop, StopReason::GoalReached);
    return std::pair{record, metrics::compute_metrics(spec, record, "composed")};
  };
  const auto [waited, waited_metrics] = run(15.0);
  ASSERT_TRUE(waited_metrics.time_to_goal_s);
  EXPECT_EQ(*waited_metrics.time_to_goal_s, 0.0);
  ASSERT_TRUE(waited_metrics.time_to_settle_s);
  EXPECT_GT(*waited_metrics.time_to_settle_s, 0.5);  // 0.15 m at 0.2 m/s at best
  EXPECT_NEAR(*waited_metrics.time_to_settle_s, waited.time_s.back(), 1e-12);
  EXPECT_TRUE(settled_at_goal(spec, waited.samples.back()));
  EXPECT_LT(waited_metrics.final_formation_error_m, 2.0 * spec.goal_tolerance_m);

  const auto [at_once, at_once_metrics] = run(0.0);
  EXPECT_NEAR(at_once.time_s.back(), 0.1, 1e-12);  // the first instant judged
  EXPECT_FALSE(settled_at_goal(spec, at_once.samples.back()));
  EXPECT_GT(at_once_metrics.final_formation_error_m, 0.2);

  const auto [bounded, bounded_metrics] = run(0.3);
  EXPECT_NEAR(bounded.time_s.back(), at_once.time_s.back() + 0.3, 1e-9);
  EXPECT_FALSE(bounded_metrics.time_to_settle_s);

  spec.settle_s = -1.0;
  EXPECT_THROW(spec.validate(), Error);
}

// Offsets need not be centred on the formation's reference point: the goal is reached where the
// robots' mean reaches the mean of their slot goals (crowds_2 of the oracle campaign, 75 robots
// of a 9-wide grid, stood in formation 0.10 m from goal_m and ended in a deadlock). And a robot a
// fault has halted is left out (dead_robot_1: seven robots at their slots, a "deadlock").
TEST(Simulation, AFormationWhoseOffsetsAreNotCentredOrThatLostARobotReachesItsGoal) {
  SimulationSpec spec = square_team();
  spec.obstacles.clear();
  const Vec2 shift(0.3, 0.2);
  for (Vec2& offset : spec.team.formation_offsets_m) offset += shift;
  std::vector<RobotSample> robots(4);
  for (int i = 0; i < 4; ++i) robots[static_cast<std::size_t>(i)].point_m = spec.team.slot_goal(i);
  EXPECT_TRUE(goal_reached(spec, robots));
  for (RobotSample& r : robots) r.point_m -= shift;  // the robots' mean at goal_m
  EXPECT_FALSE(goal_reached(spec, robots));
  for (RobotSample& r : robots) r.point_m += Vec2(shift.x() - 0.049, shift.y());
  EXPECT_TRUE(goal_reached(spec, robots));  // 0.049 m short of the slots' mean
  for (RobotSample& r : robots) r.point_m -= Vec2(0.002, 0.0);
  EXPECT_FALSE(goal_reached(spec, robots));  // 0.051 m short
  // A robot halted by a fault, far from its slot, does not hold the others' goal back.
  for (int i = 0; i < 4; ++i) robots[static_cast<std::size_t>(i)].point_m = spec.team.slot_goal(i);
  robots[0].point_m = Vec2(-3.0, 0.0);
  EXPECT_FALSE(goal_reached(spec, robots));
  robots[0].halted = true;
  EXPECT_TRUE(goal_reached(spec, robots));
  for (RobotSample& r : robots) r.halted = true;
  EXPECT_FALSE(goal_reached(spec, robots));  // no robot is left to reach it

  spec.stop_at_goal = true;
  spec.steps = 2000;
  const RunRecord record = run_simulation(spec, by_name("composed"));
  EXPECT_EQ(record.stop, StopReason::GoalReached);
  EXPECT_TRUE(metrics::compute_metrics(spec, record, "composed").reached_goal);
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

// Three robots in a row, 0.3 m apart and already at their slots; only robots 0 and 1 are graph
// neighbours. Robot 0 sees robot 2 with its lidar.
SimulationSpec three_in_a_row() {
  SimulationSpec spec;
  spec.name = "three_in_a_row";
  spec.dt_s = 0.1;
  spec.steps = 20;
  spec.team.formation_offsets_m = {{-0.3, 0.0}, {0.0, 0.0}, {0.0, 0.3}};
  spec.team.formation_edges = {{0, 1}};
  spec.team.robot_radius_m = 0.045;
  spec.team.communication_range_m = 1.0;
  for (const Vec2& offset : spec.team.formation_offsets_m) {
    spec.starts.push_back(Pose2{.position_m = offset, .heading_rad = 0.0});
  }
  spec.team.goal_m = Vec2(-0.1, 0.1);  // the centre: at the goal from the start
  spec.perception = Perception::Lidar;
  spec.trace_robot = 0;
  return spec;
}

// Obstacle rows in robot 0's last traced step.
int traced_obstacle_rows(const RunRecord& record) {
  int rows = 0;
  for (const control::TracedRow& row : record.trace.back().rows) {
    rows += row.label.rfind("safety obstacle", 0) == 0 ? 1 : 0;
  }
  return rows;
}

TEST(Simulation, BeaconsRemoveEveryHeardTeammateFromTheScan) {
  SimulationSpec spec = three_in_a_row();
  const RunRecord with = run_simulation(spec, by_name("composed"));
  EXPECT_EQ(traced_obstacle_rows(with), 0);  // robot 2 is heard, so it is no obstacle
  EXPECT_EQ(with.beacons_sent, 3L * spec.steps);
  spec.network.beacons = false;  // the paper's setting: only graph neighbours are removed
  const RunRecord without = run_simulation(spec, by_name("composed"));
  EXPECT_GT(traced_obstacle_rows(without), 0);
  EXPECT_EQ(without.beacons_sent, 0);
}

// Robot 2 stands 1.24 m from robot 0: beyond R_c (1 m), so unheard, but within the sensing range
// (1.5 m). With beacons on it is a teammate to robot 0's tracker and leaves no estimate; in the
// paper's setting it is seen as an obstacle.
TEST(Simulation, ASensedTeammateBeyondEarshotIsNoObstacle) {
  SimulationSpec spec = three_in_a_row();
  spec.team.formation_offsets_m[2] = Vec2(0.0, 1.2);
  spec.starts[2].position_m = spec.team.formation_offsets_m[2];
  spec.team.goal_m = Vec2(-0.1, 0.4);
  ASSERT_GT((spec.starts[2].position_m - spec.starts[0].position_m).norm(),
            spec.team.communication_range_m);
  ASSERT_LT((spec.starts[2].position_m - spec.starts[0].position_m).norm(), spec.sensing_range_m);
  const auto estimates_at_robot_2 = [](const SimulationSpec& run) {
    int near = 0;
    int sensed = 0;
    Simulation simulation(run, by_name("composed"));
    simulation.set_observer([&](const RobotStepView& view) {
      if (view.robot != 0) return;
      const Vec2 robot2 = view.input->sensed_robots_m.back();
      sensed += view.input->sensed_robots_m.size() == 2 ? 1 : 0;
      for (const control::ObstacleEstimate& e : view.input->obstacles) {
        near += geometry::signed_distance(e.polygon, robot2).distance_m < 0.1 ? 1 : 0;
      }
    });
    while (simulation.step()) {
    }
    EXPECT_EQ(sensed, run.steps);  // robot 0 senses both teammates every step
    return near;
  };
  EXPECT_EQ(estimates_at_robot_2(spec), 0);
  spec.network.beacons = false;
  EXPECT_GT(estimates_at_robot_2(spec), 0);
}

TEST(Simulation, AHaltedRobotStandsStillAndFallsSilent) {
  SimulationSpec spec = square_team();
  spec.steps = 100;
  spec.faults = {{2, 3.0}};
  const RunRecord record = run_simulation(spec, by_name("composed"));
  const auto halt_step = static_cast<std::size_t>(std::lround(3.0 / spec.dt_s));
  const Vec2 stopped = record.samples[halt_step][2].pose.position_m;
  for (std::size_t k = halt_step; k < record.samples.size(); ++k) {
    EXPECT_EQ(record.samples[k][2].pose.position_m, stopped);
    EXPECT_TRUE(record.samples[k][2].halted);
    if (k + 1 < record.samples.size()) {
      EXPECT_EQ(record.samples[k][2].mode, kHaltedMode);
    }
  }
  EXPECT_FALSE(record.samples[halt_step - 1][2].halted);
  EXPECT_NE(record.samples[halt_step - 1][2].pose.position_m, stopped);  // it moved before
  // Four robots send every step until robot 2 stops at step 30.
  EXPECT_EQ(record.messages_sent, 4L * 30 + 3L * (spec.steps - 30));
  EXPECT_EQ(record.beacons_sent, record.messages_sent);
}

// A controller that commands a fixed velocity, whatever it senses.
class Driver final : public control::Controller {
 public:
  explicit Driver(Vec2 velocity_mps) : velocity_mps_(std::move(velocity_mps)) {}
  control::StepStatus step(const control::AgentInput&, control::AgentOutput& out) override {
    out.command_mps = velocity_mps_;
    return control::StepStatus::Ok;
  }
  void reset() override {}
  [[nodiscard]] std::string_view name() const override { return "driver"; }

 private:
  Vec2 velocity_mps_;
};

// Robots that drive at fixed velocities (one per robot) from `starts`, 0.1 s steps.
SimulationSpec drivers(std::vector<Vec2> starts, int steps) {
  SimulationSpec spec;
  spec.name = "drivers";
  spec.steps = steps;
  spec.team.robot_radius_m = 0.05;
  spec.team.max_speed_mps = 0.2;
  for (const Vec2& p : starts) {
    spec.team.formation_offsets_m.push_back(p);
    spec.starts.push_back(Pose2{.position_m = p, .heading_rad = 0.0});
  }
  spec.team.goal_m = Vec2(10.0, 10.0);
  return spec;
}
ControllerFactory driving(std::vector<Vec2> velocities) {
  return [velocities](int robot, const control::TeamSpec&) -> std::unique_ptr<control::Controller> {
    return std::make_unique<Driver>(velocities[static_cast<std::size_t>(robot)]);
  };
}

TEST(Simulation, EverySlotProgressCountsOneStragglerInFull) {
  // Three robots sit at their slots; the fourth creeps toward its slot 1 m away at 4 mm/s: 8 cm
  // in 20 s, more than progress_m for the team's sum, a fourth of it for the mean.
  SimulationSpec spec = drivers({{0.0, 0.0}, {0.5, 0.0}, {0.0, 0.5}, {0.5, 0.5}}, 300);
  spec.team.goal_m = Vec2::Zero();
  spec.team.formation_offsets_m[3] = Vec2(1.5, 0.5);
  spec.progress_m = 0.05;
  spec.no_progress_s = 20.0;
  const ControllerFactory creep = driving({Vec2::Zero(), Vec2::Zero(), Vec2::Zero(), {0.004, 0.0}});
  spec.goal_mode = GoalMode::EverySlot;
  const RunRecord every = run_simulation(spec, creep);
  EXPECT_NE(every.stop, StopReason::NoProgress);
  EXPECT_EQ(every.samples.size(), static_cast<std::size_t>(spec.steps) + 1);
  spec.goal_mode = GoalMode::Centre;
  spec.team.goal_m = Vec2(5.0, 5.0);  // far, so that the centre's goal is not reached either
  const RunRecord centre = run_simulation(spec, creep);
  EXPECT_EQ(centre.stop, StopReason::NoProgress);
}
const geometry::Polygon kWall({{0.3, -1.0}, {0.5, -1.0}, {0.5, 1.0}, {0.3, 1.0}});

// A controller that stands still and counts the scan points it was given.
class ScanCounter final : public control::Controller {
 public:
  ScanCounter(bool reads, std::size_t* points) : reads_(reads), points_(points) {}
  control::StepStatus step(const control::AgentInput& in, control::AgentOutput& out) override {
    *points_ += in.scan_points_m.size();
    out.command_mps.setZero();
    return control::StepStatus::Ok;
  }
  void reset() override {}
  [[nodiscard]] std::string_view name() const override { return "scan_counter"; }
  [[nodiscard]] bool reads_scan_points() const override { return reads_; }

 private:
  bool reads_;
  std::size_t* points_;
};

TEST(Simulation, ARobotScansOnlyWhereItsPerceptionOrItsControllerNeedsTheScan) {
  SimulationSpec spec = drivers({Vec2::Zero()}, 5);
  spec.obstacles.emplace_back(kWall, Fixed{});
  const auto points_given = [&](Perception perception, bool reads) {
    spec.perception = perception;
    std::size_t points = 0;
    (void)run_simulation(spec, [&](int, const control::TeamSpec&) {
      return std::make_unique<ScanCounter>(reads, &points);
    });
    return points;
  };
  EXPECT_EQ(points_given(Perception::Oracle, false), 0U);  // no scan is cast
  EXPECT_GT(points_given(Perception::Oracle, true), 0U);   // the wall's returns
  EXPECT_GT(points_given(Perception::Lidar, false), 0U);
}

TEST(Simulation, BlockStopsARobotAtAWallAndStillCountsTheContact) {
  SimulationSpec spec = drivers({Vec2::Zero()}, 30);  // 0.6 m at 0.2 m/s: into the wall at 0.3
  spec.obstacles.emplace_back(kWall, Fixed{});
  const RunRecord record = run_simulation(spec, driving({Vec2(0.2, 0.0)}));
  double deepest_x = 0.0;
  for (const auto& instant : record.samples) {
    deepest_x = std::max(deepest_x, instant[0].pose.position_m.x());
  }
  EXPECT_NEAR(deepest_x, 0.25, 1e-9);  // at the surface, never in it
  const metrics::RunMetrics m = metrics::compute_metrics(spec, record, "driver");
  EXPECT_EQ(m.contact, "block");
  // States 13 to 30 are blocked contacts (step 13 would have reached 0.26 m), and the deepest is
  // what a step from the surface would reach: 0.02 m in.
  EXPECT_EQ(m.static_obstacle_contacts, 30 - 13 + 1);
  EXPECT_NEAR(m.min_static_obstacle_distance_m, -0.02, 1e-9);

  spec.contact = ContactModel::Pass;
  const RunRecord passing = run_simulation(spec, driving({Vec2(0.2, 0.0)}));
  EXPECT_NEAR(passing.samples.back()[0].pose.position_m.x(), 0.6, 1e-9);  // through it
  EXPECT_GT(metrics::compute_metrics(spec, passing, "driver").static_obstacle_contacts, 0);
}

TEST(Simulation, BlockLetsAMoverPushARobot) {
  // A block sweeps over a robot that stands still: the robot is pushed ahead of it.
  SimulationSpec spec = drivers({Vec2(0.0, 0.0)}, 30);
  spec.obstacles.emplace_back(
      geometry::Polygon({{-0.4, -0.2}, {-0.2, -0.2}, {-0.2, 0.2}, {-0.4, 0.2}}),
      ConstantVelocity{Vec2(0.1, 0.0)});
  const RunRecord record = run_simulation(spec, driving({Vec2::Zero()}));
  const Vec2 last = record.samples.back()[0].pose.position_m;
  // The block's front face reaches −0.2 + 0.1·3 = 0.1 m: the robot stands 0.05 m ahead of it.
  EXPECT_NEAR(last.x(), 0.15, 1e-6);
  EXPECT_NEAR(last.y(), 0.0, 1e-9);
  EXPECT_TRUE(record.samples.back()[0].pushed_by_mover);
  const metrics::RunMetrics m = metrics::compute_metrics(spec, record, "driver");
  EXPECT_GT(m.moving_obstacle_contacts, 0);
  EXPECT_EQ(m.static_obstacle_contacts, 0);
}

TEST(Simulation, BlockStopsTeammatesAtEachOthersSurface) {
  // Two robots drive head-on: they stop touching, each where the other blocks it.
  SimulationSpec spec = drivers({Vec2(-0.3, 0.0), Vec2(0.3, 0.0)}, 30);
  const RunRecord record = run_simulation(spec, driving({Vec2(0.2, 0.0), Vec2(-0.2, 0.0)}));
  const auto& last = record.samples.back();
  EXPECT_NEAR((last[0].pose.position_m - last[1].pose.position_m).norm(), 0.1, 1e-9);
  EXPECT_NEAR(last[0].pose.position_m.x(), -0.05, 1e-9);
  const metrics::RunMetrics m = metrics::compute_metrics(spec, record, "driver");
  EXPECT_GT(m.robot_contacts, 0);
  EXPECT_LT(m.min_robot_robot_distance_m, 0.0);
}

TEST(Simulation, UnicycleControllersKeepTheirBodyClearNotOnlyTheirPoint) {
  // A unicycle's controller steers a point ℓ ahead of the body: it is given the radius r + ℓ of
  // the disc around that point that holds the body.
  SimulationSpec spec = drivers({Vec2::Zero()}, 2);
  double given_radius_m = 0.0;
  const auto recording = [&](int, const control::TeamSpec& team) {
    given_radius_m = team.robot_radius_m;
    return std::make_unique<Driver>(Vec2::Zero());
  };
  (void)run_simulation(spec, recording);
  EXPECT_DOUBLE_EQ(given_radius_m, 0.05);
  spec.dynamics = Dynamics::Unicycle;
  (void)run_simulation(spec, recording);
  EXPECT_DOUBLE_EQ(given_radius_m, 0.05 + spec.unicycle.projection_distance_m);
}

TEST(Simulation, RejectsInvalidFaults) {
  SimulationSpec spec = square_team();
  spec.faults = {{4, 1.0}};
  EXPECT_THROW(spec.validate(), Error);
  spec.faults = {{1, -1.0}};
  EXPECT_THROW(spec.validate(), Error);
  spec.faults = {{1, 1.0}, {1, 2.0}};
  EXPECT_THROW(spec.validate(), Error);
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
