// The world–agent link over Cyclone DDS (apps/safeform/dds_link.hpp), in one process: every field
// of a controller's input and answer arrives as sent, with the serialized sizes worked out here
// by hand; a RemoteController steps exactly as the controller its agent runs, gives a restarted
// agent the step again and takes back a lost one that says hello. Each test has a DDS domain of
// its own, and the test process a network namespace of its own whose only interface is lo (where
// the kernel allows one), so that the same domains in tests of another build tree run at the same
// time are never heard.
#include "dds_link.hpp"

#include <gtest/gtest.h>
#include <net/if.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <thread>

#include "remote_controller.hpp"
#include "safeform/control/registry.hpp"

namespace safeform::app {
namespace {

using namespace std::chrono_literals;

// Before any DDS participant: a network namespace of this process's own with lo up. Where
// neither root nor a user namespace allows one, the tests run on the loopback configuration alone.
class OwnNetwork : public ::testing::Environment {
 public:
  void SetUp() override {
    if (unshare(CLONE_NEWNET) != 0 && unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0) return;
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    ASSERT_GE(fd, 0) << std::strerror(errno);
    ifreq request{};
    std::strncpy(request.ifr_name, "lo", IFNAMSIZ - 1);
    ASSERT_EQ(ioctl(fd, SIOCGIFFLAGS, &request), 0) << std::strerror(errno);
    request.ifr_flags = static_cast<short>(request.ifr_flags | IFF_UP);
    ASSERT_EQ(ioctl(fd, SIOCSIFFLAGS, &request), 0)
        << "lo cannot come up: " << std::strerror(errno);
    close(fd);
  }
};
// gtest owns the environment.
[[maybe_unused]] const ::testing::Environment* const g_own_network =
    ::testing::AddGlobalTestEnvironment(new OwnNetwork);  // NOLINT(cppcoreguidelines-owning-memory)

control::TeamSpec pair_team() {
  control::TeamSpec team;
  team.formation_offsets_m = {Vec2(0.0, 0.0), Vec2(0.4, 0.0)};
  team.formation_edges = {{0, 1}};
  team.goal_m = Vec2(2.0, 0.0);
  team.communication_range_m = 1.0;
  return team;
}

// An XCDR1 body's length: each primitive at the next multiple of its size (none: no padding).
struct CdrLength {
  std::size_t bytes = 0;
  void put(std::size_t size, std::size_t count = 1) {
    if (count > 0) bytes = (bytes + size - 1) / size * size + size * count;
  }
  void put_points(std::size_t count) {
    put(4);
    put(8, 2 * count);
  }
  void put_message(const control::NeighborMessage& m) {
    put(4);     // sender
    put(8, 5);  // stamp, position, velocity
    put(4);     // payload's length
    put(8, m.payload.size());
    put(1, 2);  // escaping, yielding
    put(8);     // escape clearance
  }
  [[nodiscard]] std::uint32_t with_header() const { return static_cast<std::uint32_t>(4 + bytes); }
};

std::uint32_t sensing_cdr_bytes(const control::AgentInput& in) {
  CdrLength c;
  c.put(4, 2);  // robot, step
  c.put(8, 6);  // time, position, heading, velocity
  c.put(4);     // obstacles' length
  for (const control::ObstacleEstimate& o : in.obstacles) {
    c.put_points(o.polygon.vertices().size());
    c.put(8, 6);  // velocity, acceleration, margin, confidence
  }
  for (const std::size_t refs : {in.inbox.size(), in.beacons.size()}) {
    c.put(4);
    for (std::size_t r = 0; r < refs; ++r) {
      c.put(4);  // sender
      c.put(8);  // stamp
    }
  }
  c.put(4);  // message_wait_us
  c.put_points(in.sensed_robots_m.size());
  c.put_points(in.scan_points_m.size());
  return c.with_header();
}

std::uint32_t team_message_cdr_bytes(const control::NeighborMessage& m) {
  CdrLength c;
  c.put(4);  // the sender, the key
  c.put_message(m);
  return c.with_header();
}

std::uint32_t step_cdr_bytes(const control::AgentOutput& out, std::size_t tolerances) {
  CdrLength c;
  c.put(4, 7);  // robot, step, sensing_bytes, the four message counts
  c.put(8, 6);  // cmd_vel
  c.put_message(out.outbox);
  c.put(4);  // the mode's length, then its characters and the terminating zero
  c.put(1, out.mode.size() + 1);
  c.put(1, 2);  // status, qp_status
  c.put(4, 2);  // iterations, rows
  c.put(8);     // safety slack
  c.put(4);     // tolerances' length
  for (std::size_t t = 0; t < tolerances; ++t) {
    c.put(4);
    c.put(8);
  }
  return c.with_header();
}

// Robot 2's sensing from the world, and the messages of robots 1 and 3 from their agents.
TEST(DdsLink, EveryFieldOfASensingAndAStepArrivesAsSent) {
  const DdsParticipant world_side(79, 3);
  const DdsParticipant agent_side(79, 3);
  const DdsParticipant senders_side(79, 3);
  TeamMessages team(agent_side, 1, 0.1);
  TeamMessages from1(senders_side, 1, 0.1);
  TeamMessages from3(senders_side, 1, 0.1);
  for (TeamMessages* t : {&team, &from1, &from3}) ASSERT_TRUE(t->wait_for_team(3, 5s));
  RobotLink world(world_side, 2, RobotLink::Side::World);
  RobotLink agent(agent_side, 2, RobotLink::Side::Agent);
  ASSERT_TRUE(agent.wait_for_peer(5s));  // then it says hello
  ASSERT_TRUE(world.wait_for_peer(5s));  // and the world has heard it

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
  from1.publish(inbox[0]);
  from3.publish(inbox[1]);
  world.publish_sensing(5, in, 5s);
  std::optional<ReceivedSensing> got = agent.next_sensing(5s);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->message_wait, 5s);
  const AgentWireReport report = team.gather(*got);
  EXPECT_EQ(report.messages_taken, 2U);
  EXPECT_EQ(report.message_bytes,
            team_message_cdr_bytes(inbox[0]) + team_message_cdr_bytes(inbox[1]));
  EXPECT_EQ(report.message_max_bytes, team_message_cdr_bytes(inbox[0]));
  EXPECT_EQ(report.messages_missing, 0U);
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
  EXPECT_EQ(got->input.beacons[0].sender, 1);
  EXPECT_EQ(got->input.beacons[0].stamp_s, 0.4);
  EXPECT_EQ(got->input.beacons[0].position_m, beacons[0].position_m);
  EXPECT_EQ(got->input.beacons[0].velocity_mps, beacons[0].velocity_mps);
  EXPECT_EQ(got->input.beacons[0].escaping, true);
  EXPECT_EQ(got->input.beacons[0].yielding, false);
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
  agent.publish_step(4, control::AgentOutput{}, control::StepStatus::Ok, {}, {});
  agent.publish_step(5, out, control::StepStatus::SafeFallback, {{1, 0.07}, {3, 0.2}},
                     {got->wire_bytes, 2, 100, 60, 1});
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

  // The sizes as taken: XCDR1, every primitive aligned to its own size from the body's start,
  // after the 4-byte encapsulation header, counted here field by field.
  EXPECT_EQ(got->wire_bytes, sensing_cdr_bytes(in));
  EXPECT_EQ(answer->report.sensing_bytes, got->wire_bytes);
  EXPECT_EQ(answer->report.messages_taken, 2U);
  EXPECT_EQ(answer->report.message_bytes, 100U);
  EXPECT_EQ(answer->report.message_max_bytes, 60U);
  EXPECT_EQ(answer->report.messages_missing, 1U);
  EXPECT_EQ(answer->wire_bytes, step_cdr_bytes(out, 2));

  // The next step (kept 1 step after their stamps): robot 1's message of 0.4 s is still there,
  // robot 3's of 0.3 s has been forgotten, and its message of 0.5 s never comes; the two are
  // left out after the wait and counted missing.
  const std::vector<control::NeighborMessage> next_inbox{
      inbox[0], inbox[1], {3, 0.5, Vec2::Zero(), Vec2::Zero(), {}, false, false, 0.0}};
  in.time_s = 0.6;
  in.inbox = next_inbox;
  in.beacons = {};
  world.publish_sensing(6, in, 20ms);
  got = agent.next_sensing(5s);
  ASSERT_TRUE(got);
  const AgentWireReport late = team.gather(*got);
  EXPECT_EQ(late.messages_taken, 0U);
  EXPECT_EQ(late.messages_missing, 2U);
  ASSERT_EQ(got->input.inbox.size(), 1U);
  EXPECT_EQ(got->input.inbox[0].sender, 1);
  EXPECT_EQ(got->input.inbox[0].stamp_s, 0.4);
  EXPECT_EQ(got->input.inbox[0].payload, inbox[0].payload);
}

// An agent thread runs a composed controller on what the link brings; the RemoteController's
// answers equal a second, local composed controller's on the same inputs, step after step.
TEST(DdsLink, ARemoteControllerStepsAsTheControllerItsAgentRuns) {
  const control::TeamSpec team = pair_team();
  const DdsParticipant world_side(80, 2);
  const DdsParticipant agent_side(80, 2);
  TeamMessages agent_team(agent_side, 1, 0.1);
  TeamMessages from1(world_side, 1, 0.1);  // robot 1's agent, as far as robot 0 can tell
  ASSERT_TRUE(agent_team.wait_for_team(2, 5s));
  ASSERT_TRUE(from1.wait_for_team(2, 5s));
  auto link = std::make_unique<RobotLink>(world_side, 0, RobotLink::Side::World);
  RobotLink agent_link(agent_side, 0, RobotLink::Side::Agent);
  ASSERT_TRUE(agent_link.wait_for_peer(5s));
  ASSERT_TRUE(link->wait_for_peer(5s));
  int agent_steps = 0;
  long messages_missing = 0;
  std::thread agent([&] {
    const std::unique_ptr<control::Controller> controller =
        control::make_controller("composed", 0, team);
    control::AgentOutput out;
    while (std::optional<ReceivedSensing> s = agent_link.next_sensing(10s)) {
      if (s->step < 0) return;
      agent_team.publish(own_message(0, s->input, out));
      AgentWireReport report = agent_team.gather(*s);
      messages_missing += report.messages_missing;
      report.sensing_bytes = s->wire_bytes;
      const control::StepStatus status = controller->step(s->input, out);
      agent_link.publish_step(s->step, out, status, formation_tolerances(*controller, team, 0),
                              report);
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
      from1.publish(inbox[0]);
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
  EXPECT_EQ(messages_missing, 0);
}

// Serves `link` as robot 0's agent with a fresh composed controller: answers every sensing until
// step `stop` (left unanswered, as by a process that died on it) or the run's end; returns the
// steps it answered.
int serve(RobotLink& link, const control::TeamSpec& team, int stop) {
  const std::unique_ptr<control::Controller> controller =
      control::make_controller("composed", 0, team);
  control::AgentOutput out;
  int answered = 0;
  while (std::optional<ReceivedSensing> s = link.next_sensing(10s)) {
    if (s->step < 0 || s->step == stop) break;
    const control::StepStatus status = controller->step(s->input, out);
    link.publish_step(s->step, out, status, formation_tolerances(*controller, team, 0),
                      {s->wire_bytes});
    ++answered;
  }
  return answered;
}

control::AgentInput still_input(int k) {
  control::AgentInput in;
  in.robot = 0;
  in.time_s = 0.1 * k;
  return in;
}

// Agent A answers steps 0–4 and dies on step 5 before its reader is known to be gone; agent B
// says hello while the world waits, gets step 5 again and answers 5–7, then goes away: the
// robot's agent is lost at step 8. Agent C says hello: the controller rejoins at step 9 and C
// answers from there to the end.
TEST(DdsLink, ARestartedAgentGetsTheStepAgainAndALostOneRejoins) {
  const control::TeamSpec team = pair_team();
  const DdsParticipant world_side(81, 4);
  const DdsParticipant a_side(81, 4);
  const DdsParticipant b_side(81, 4);
  const DdsParticipant c_side(81, 4);
  auto link = std::make_unique<RobotLink>(world_side, 0, RobotLink::Side::World);
  auto a_link = std::make_unique<RobotLink>(a_side, 0, RobotLink::Side::Agent);
  ASSERT_TRUE(a_link->wait_for_peer(5s));
  ASSERT_TRUE(link->wait_for_peer(5s));
  int a_steps = 0;
  int b_steps = 0;
  int c_steps = 0;
  std::thread a([&] { a_steps = serve(*a_link, team, 5); });
  std::thread b([&] {
    a.join();  // A has taken step 5 and left it unanswered; its link stays a while
    RobotLink b_link(b_side, 0, RobotLink::Side::Agent);
    if (b_link.wait_for_peer(5s)) b_steps = serve(b_link, team, 8);
    a_link.reset();
  });
  std::thread c;
  {
    RemoteController remote(std::move(link), control::make_controller("composed", 0, team), 10s);
    control::AgentOutput out;
    for (int k = 0; k < 8; ++k) {
      ASSERT_NE(remote.step(still_input(k), out), control::StepStatus::InvalidInput) << k;
      ASSERT_FALSE(remote.lost()) << k;
    }
    EXPECT_EQ(remote.traffic().rejoins, 1);
    (void)remote.step(still_input(8), out);
    b.join();
    ASSERT_TRUE(remote.lost());
    EXPECT_EQ(remote.lost_at_step(), 8);
    EXPECT_FALSE(remote.rejoin(9));  // no agent has said hello
    c = std::thread([&] {
      RobotLink c_link(c_side, 0, RobotLink::Side::Agent);
      if (c_link.wait_for_peer(5s)) c_steps = serve(c_link, team, -2);
    });
    bool back = false;
    for (int tries = 0; tries < 500 && !back; ++tries) {
      back = remote.rejoin(9);
      if (!back) std::this_thread::sleep_for(10ms);
    }
    ASSERT_TRUE(back);
    EXPECT_FALSE(remote.lost());
    for (int k = 9; k < 12; ++k) {
      ASSERT_NE(remote.step(still_input(k), out), control::StepStatus::InvalidInput) << k;
      ASSERT_FALSE(remote.lost()) << k;
    }
    EXPECT_EQ(remote.traffic().rejoins, 2);
    EXPECT_EQ(remote.traffic().round_trip_ms.size(), 11U);
    EXPECT_EQ(remote.traffic().step.samples, 11);
    EXPECT_EQ(remote.traffic().sensing.samples, 11);
    EXPECT_EQ(remote.traffic().sensing.bytes, 11 * sensing_cdr_bytes(still_input(0)));
  }  // the run is over: C is told
  c.join();
  EXPECT_EQ(a_steps, 5);
  EXPECT_EQ(b_steps, 3);
  EXPECT_EQ(c_steps, 3);
}

}  // namespace
}  // namespace safeform::app
