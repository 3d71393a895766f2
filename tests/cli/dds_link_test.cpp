// The world–agent link over Cyclone DDS (apps/safeform/dds_link.hpp), in one process: every field
// of a controller's input and answer arrives as sent, and a RemoteController steps exactly as
// the controller its agent runs. Each test has a DDS domain of its own.
#include "dds_link.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "remote_controller.hpp"
#include "safeform/control/registry.hpp"

namespace safeform::app {
namespace {

using namespace std::chrono_literals;

control::TeamSpec pair_team() {
  control::TeamSpec team;
  team.formation_offsets_m = {Vec2(0.0, 0.0), Vec2(0.4, 0.0)};
  team.formation_edges = {{0, 1}};
  team.goal_m = Vec2(2.0, 0.0);
  team.communication_range_m = 1.0;
  return team;
}

TEST(DdsLink, EveryFieldOfASensingAndAStepArrivesAsSent) {
  const DdsParticipant world_side(79, 2);
  const DdsParticipant agent_side(79, 2);
  RobotLink world(world_side, 2, RobotLink::Side::World);
  RobotLink agent(agent_side, 2, RobotLink::Side::Agent);
  ASSERT_TRUE(world.wait_for_peer(5s));
  ASSERT_TRUE(agent.wait_for_peer(5s));

  const std::vector<control::ObstacleEstimate> obstacles{
      {geometry::Polygon({{0, 0}, {1, 0}, {1, 1}}), Vec2(0.1, -0.2), Vec2(0.01, 0.0), 0.03, 0.7},
      {geometry::Polygon({{2, 2}, {3, 2}, {3, 3}, {2, 3}}), Vec2::Zero(), Vec2::Zero(), 0.0, 1.0}};
  const std::vector<control::NeighborMessage> inbox{
      {1, 0.4, Vec2(0.5, 0.25), Vec2(0.1, 0.0), {1.5, -2.0, 3.25}, true, false, -0.01},
      {3, 0.3, Vec2(-1.0, 2.0), Vec2(0.0, -0.1), {}, false, true, 0.0}};
  const std::vector<control::Beacon> beacons{
      {1, 0.4, Vec2(0.5, 0.25), Vec2(0.1, 0.0), true, false, -0.01}};
  const std::vector<Vec2> sensed{Vec2(0.5, 0.25), Vec2(7.0, -1.0)};
  const std::vector<Vec2> scan{Vec2(0.9, 0.1), Vec2(0.95, 0.2), Vec2(1.0, 0.3)};
  control::AgentInput in;
  in.robot = 2;
  in.time_s = 0.5;
  in.self = {Vec2(0.125, -0.375), 0.3, Vec2(0.05, 0.01)};
  in.obstacles = obstacles;
  in.inbox = inbox;
  in.beacons = beacons;
  in.sensed_robots_m = sensed;
  in.scan_points_m = scan;
  world.publish_sensing(5, in);
  const std::optional<ReceivedSensing> got = agent.next_sensing(5s);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->step, 5);
  EXPECT_EQ(got->input.robot, 2);
  EXPECT_EQ(got->input.time_s, 0.5);
  EXPECT_EQ(got->input.self.position_m, in.self.position_m);
  EXPECT_EQ(got->input.self.heading_rad, 0.3);
  EXPECT_EQ(got->input.self.velocity_mps, in.self.velocity_mps);
  ASSERT_EQ(got->input.obstacles.size(), 2U);
  for (std::size_t o = 0; o < 2; ++o) {
    const control::ObstacleEstimate& a = got->input.obstacles[o];
    EXPECT_EQ(a.polygon.vertices(), obstacles[o].polygon.vertices());
    EXPECT_EQ(a.velocity_mps, obstacles[o].velocity_mps);
    EXPECT_EQ(a.acceleration_mps2, obstacles[o].acceleration_mps2);
    EXPECT_EQ(a.margin_m, obstacles[o].margin_m);
    EXPECT_EQ(a.confidence, obstacles[o].confidence);
  }
  ASSERT_EQ(got->input.inbox.size(), 2U);
  for (std::size_t m = 0; m < 2; ++m) {
    const control::NeighborMessage& a = got->input.inbox[m];
    EXPECT_EQ(a.sender, inbox[m].sender);
    EXPECT_EQ(a.stamp_s, inbox[m].stamp_s);
    EXPECT_EQ(a.position_m, inbox[m].position_m);
    EXPECT_EQ(a.velocity_mps, inbox[m].velocity_mps);
    EXPECT_EQ(a.payload, inbox[m].payload);
    EXPECT_EQ(a.escaping, inbox[m].escaping);
    EXPECT_EQ(a.yielding, inbox[m].yielding);
    EXPECT_EQ(a.escape_clearance_m, inbox[m].escape_clearance_m);
  }
  ASSERT_EQ(got->input.beacons.size(), 1U);
  EXPECT_EQ(got->input.beacons[0].position_m, beacons[0].position_m);
  EXPECT_EQ(got->input.beacons[0].escaping, true);
  EXPECT_EQ(got->input.beacons[0].escape_clearance_m, -0.01);
  EXPECT_EQ(std::vector<Vec2>(got->input.sensed_robots_m.begin(), got->input.sensed_robots_m.end()),
            sensed);
  EXPECT_EQ(std::vector<Vec2>(got->input.scan_points_m.begin(), got->input.scan_points_m.end()),
            scan);

  // The answer: an older step's is dropped, the one asked for arrives whole.
  control::AgentOutput out;
  out.command_mps = Vec2(0.1, -0.05);
  out.outbox = {2, 0.5, Vec2::Zero(), Vec2::Zero(), {4.0, 5.0}, false, true, 0.0};
  out.mode = "slack";
  out.qp_status = qp::QpStatus::Infeasible;
  out.qp_iterations = 7;
  out.qp_rows = 23;
  out.safety_slack_m = 0.02;
  agent.publish_step(4, control::AgentOutput{}, control::StepStatus::Ok, {});
  agent.publish_step(5, out, control::StepStatus::SafeFallback, {{1, 0.07}, {3, 0.2}});
  const std::optional<ReceivedStep> answer = world.step_answer(5, 5s);
  ASSERT_TRUE(answer);
  EXPECT_EQ(answer->step, 5);
  EXPECT_EQ(answer->output.command_mps, out.command_mps);
  EXPECT_EQ(answer->output.outbox.payload, out.outbox.payload);
  EXPECT_TRUE(answer->output.outbox.yielding);
  EXPECT_EQ(answer->mode, "slack");
  EXPECT_EQ(answer->status, control::StepStatus::SafeFallback);
  EXPECT_EQ(answer->output.qp_status, qp::QpStatus::Infeasible);
  EXPECT_EQ(answer->output.qp_iterations, 7);
  EXPECT_EQ(answer->output.qp_rows, 23);
  EXPECT_EQ(answer->output.safety_slack_m, 0.02);
  EXPECT_EQ(answer->tolerances, (std::vector<std::pair<int, double>>{{1, 0.07}, {3, 0.2}}));
  EXPECT_FALSE(world.step_answer(6, 50ms));  // none came: a timeout, not a hang
}

// An agent thread runs a composed controller on what the link brings; the RemoteController's
// answers equal a second, local composed controller's on the same inputs, step after step.
TEST(DdsLink, ARemoteControllerStepsAsTheControllerItsAgentRuns) {
  const control::TeamSpec team = pair_team();
  const DdsParticipant world_side(80, 2);
  const DdsParticipant agent_side(80, 2);
  auto link = std::make_unique<RobotLink>(world_side, 0, RobotLink::Side::World);
  RobotLink agent_link(agent_side, 0, RobotLink::Side::Agent);
  ASSERT_TRUE(link->wait_for_peer(5s));
  int agent_steps = 0;
  std::thread agent([&] {
    const std::unique_ptr<control::Controller> controller =
        control::make_controller("composed", 0, team);
    control::AgentOutput out;
    while (std::optional<ReceivedSensing> s = agent_link.next_sensing(10s)) {
      if (s->step < 0) return;
      const control::StepStatus status = controller->step(s->input, out);
      agent_link.publish_step(s->step, out, status, formation_tolerances(*controller, team, 0));
      ++agent_steps;
    }
  });
  {
    RemoteController remote(std::move(link), control::make_controller("composed", 0, team), 10s);
    const std::unique_ptr<control::Controller> local =
        control::make_controller("composed", 0, team);
    EXPECT_EQ(remote.name(), "composed");
    const geometry::Polygon block({{0.6, 0.1}, {0.8, 0.1}, {0.8, 0.4}, {0.6, 0.4}});
    const std::vector<control::ObstacleEstimate> obstacles{{block}};
    Vec2 p = Vec2::Zero();
    control::AgentOutput from_remote;
    control::AgentOutput from_local;
    for (int k = 0; k < 40; ++k) {
      const std::vector<control::NeighborMessage> inbox{
          {1, 0.1 * k, p + Vec2(0.4, 0.0), Vec2::Zero(), from_local.outbox.payload}};
      const std::vector<Vec2> sensed{p + Vec2(0.4, 0.0)};
      control::AgentInput in;
      in.robot = 0;
      in.time_s = 0.1 * k;
      in.self.position_m = p;
      in.obstacles = obstacles;
      in.inbox = inbox;
      in.sensed_robots_m = sensed;
      const control::StepStatus a = remote.step(in, from_remote);
      const control::StepStatus b = local->step(in, from_local);
      ASSERT_EQ(a, b) << k;
      ASSERT_EQ(from_remote.command_mps, from_local.command_mps) << k;
      ASSERT_EQ(from_remote.mode, from_local.mode) << k;
      ASSERT_EQ(from_remote.outbox.payload, from_local.outbox.payload) << k;
      ASSERT_EQ(from_remote.safety_slack_m, from_local.safety_slack_m) << k;
      ASSERT_EQ(remote.formation_tolerance_m(1), local->formation_tolerance_m(1)) << k;
      p += 0.1 * from_local.command_mps;
    }
    EXPECT_GT(p.x(), 0.3);  // it moved toward the goal
  }                         // the RemoteController tells its agent the run is over
  agent.join();
  EXPECT_EQ(agent_steps, 40);
}

}  // namespace
}  // namespace safeform::app
