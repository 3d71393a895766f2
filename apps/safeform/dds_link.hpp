#pragma once
/// @file
/// One robot's link between the world process and its agent process over Cyclone DDS
/// (docs/middleware.md): the world publishes rt/robot<i>/sensing (everything the controller reads
/// this step, the teammates' messages the network delivers named, not copied), the agent takes
/// those messages from its teammates on rt/team/message (TeamMessages), answers on
/// rt/robot<i>/step (its command, message and status) and publishes the command on
/// rt/robot<i>/cmd_vel as a geometry_msgs/msg/Twist. An agent that has matched the world says
/// hello on rt/robot<i>/step (step kAgentHello), so that the world knows when a new or restarted
/// agent is ready. Every participant is confined to the loopback interface unless
/// CYCLONEDDS_URI says otherwise.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "safeform/control/controller.hpp"

namespace safeform::app {

/// The step of an agent's hello on rt/robot<i>/step.
inline constexpr int kAgentHello = -1;

/// Cyclone DDS configuration that keeps a run on this machine: the `lo` interface only, no
/// multicast, unicast discovery of up to `participants` processes on 127.0.0.1.
[[nodiscard]] std::string loopback_dds_config(int participants);

/// A DDS domain participant (RAII).
class DdsParticipant {
 public:
  /// Joins domain `domain` (0..230). Where CYCLONEDDS_URI is unset it is set first to
  /// loopback_dds_config(participants).
  /// @throws safeform::Error naming the domain when Cyclone DDS cannot create the participant.
  DdsParticipant(int domain, int participants);
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;
  /// The participant's entity handle.
  [[nodiscard]] int handle() const { return handle_; }

 private:
  int handle_;
};

/// A message the network delivers: the one robot `sender` sent at instant `stamp_s` [s].
struct MessageRef {
  int sender = 0;        ///< robot index
  double stamp_s = 0.0;  ///< the sending step's instant [s]
};

/// What an agent received for one step: the step's index and the controller's input, with the
/// storage its spans point into. The inbox and beacons are filled by TeamMessages::gather.
struct ReceivedSensing {
  int step = 0;                  ///< step index; −1: the run is over
  std::uint32_t wire_bytes = 0;  ///< the sample's serialized size as taken (CDR and header)
  control::AgentInput input;     ///< points into the vectors below
  std::vector<control::ObstacleEstimate> obstacles;  ///< AgentInput::obstacles
  std::vector<MessageRef> inbox_refs;                ///< the inbox's messages, in order
  std::vector<MessageRef> beacon_refs;               ///< the beacons' messages, in order
  std::chrono::microseconds message_wait{0};    ///< how long to wait for a message not yet come
  std::vector<control::NeighborMessage> inbox;  ///< AgentInput::inbox
  std::vector<control::Beacon> beacons;         ///< AgentInput::beacons
  std::vector<Vec2> sensed_robots_m;            ///< AgentInput::sensed_robots_m
  std::vector<Vec2> scan_points_m;              ///< AgentInput::scan_points_m
};

/// What an agent reports with an answer about the DDS traffic it took.
struct AgentWireReport {
  std::uint32_t sensing_bytes = 0;      ///< the answered sensing's size as taken [bytes]
  std::uint32_t messages_taken = 0;     ///< teammates' messages taken since the last answer
  std::uint32_t message_bytes = 0;      ///< their sizes summed [bytes]
  std::uint32_t message_max_bytes = 0;  ///< the largest [bytes]
  std::uint32_t messages_missing = 0;   ///< this step's inbox and beacons not come in time
};

/// What the world received for one step of one robot.
struct ReceivedStep {
  int step = 0;                  ///< the step it answers; kAgentHello: an agent's hello
  std::uint32_t wire_bytes = 0;  ///< the sample's serialized size as taken (CDR and header)
  AgentWireReport report;        ///< the agent's traffic, as it reported it
  control::AgentOutput output;   ///< mode points into `mode`
  std::string mode;              ///< the controller's mode name
  control::StepStatus status = control::StepStatus::Ok;  ///< the step's outcome
  /// (formation neighbour, tolerance [m]) as the controller keeps them after the step.
  std::vector<std::pair<int, double>> tolerances;
};

/// One robot's two topics, seen from one side (the world or the agent).
class RobotLink {
 public:
  /// Which side of the link this process is.
  enum class Side { World, Agent };
  /// Creates robot `robot`'s topics, writer and reader on `participant` for `side`.
  /// @throws safeform::Error when Cyclone DDS refuses one.
  RobotLink(const DdsParticipant& participant, int robot, Side side);
  ~RobotLink();
  RobotLink(const RobotLink&) = delete;
  RobotLink& operator=(const RobotLink&) = delete;

  /// Waits until the other side's reader and writer are matched; false on timeout. The agent
  /// side then says hello; the world side waits (within the same timeout) for that hello.
  [[nodiscard]] bool wait_for_peer(std::chrono::milliseconds timeout);
  /// Whether the other side's reader is still matched (its process is there).
  [[nodiscard]] bool peer_present() const;
  /// World side: publishes the sensing of `step` (−1 with an empty input: the run is over). The
  /// inbox and beacons go as references (sender, stamp); the agent waits up to `message_wait`
  /// for a message not yet come.
  void publish_sensing(int step, const control::AgentInput& input,
                       std::chrono::microseconds message_wait = {});
  /// Agent side: the next sensing, or nullopt after `timeout`.
  [[nodiscard]] std::optional<ReceivedSensing> next_sensing(std::chrono::milliseconds timeout);
  /// Agent side: publishes the controller's answer to `step`, with what the agent took from DDS.
  void publish_step(int step, const control::AgentOutput& output, control::StepStatus status,
                    const std::vector<std::pair<int, double>>& tolerances,
                    const AgentWireReport& report);
  /// World side: the answer to `step`, or an agent's hello (step kAgentHello: a new agent that
  /// has not seen this step's sensing), whichever comes first; answers to other steps are
  /// dropped. nullopt once `deadline` has passed (what is taken later is left for the next
  /// call), or as soon as the agent's reader is gone (its process ended).
  [[nodiscard]] std::optional<ReceivedStep> step_answer(
      int step, std::chrono::steady_clock::time_point deadline);
  /// step_answer(step, now + timeout).
  [[nodiscard]] std::optional<ReceivedStep> step_answer(int step,
                                                        std::chrono::milliseconds timeout) {
    return step_answer(step, std::chrono::steady_clock::now() + timeout);
  }
  /// World side, without waiting: takes what has arrived; true when an agent's hello was there
  /// (answers are dropped).
  [[nodiscard]] bool take_hello();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The team's messages as one agent sees them on rt/team/message: it publishes its own robot's
/// and keeps every teammate's for as long as the network's delay may still deliver it.
class TeamMessages {
 public:
  /// Joins rt/team/message; a message is kept `keep_steps` steps of `dt_s` after its stamp (the
  /// network's delay and one more).
  /// @throws safeform::Error when Cyclone DDS refuses the topic, writer or reader.
  TeamMessages(const DdsParticipant& participant, int keep_steps, double dt_s);
  ~TeamMessages();
  TeamMessages(const TeamMessages&) = delete;
  TeamMessages& operator=(const TeamMessages&) = delete;

  /// Waits until the topic's writer and reader are matched with `agents` agents' (this one's
  /// own included); false after `limit`.
  [[nodiscard]] bool wait_for_team(int agents, std::chrono::milliseconds limit);
  /// Publishes the robot's message of this step to the team.
  void publish(const control::NeighborMessage& message);
  /// Fills `sensing`'s inbox and beacons with the messages its references name, in their order,
  /// waiting up to sensing.message_wait for those not yet taken; one that has not come by then
  /// is left out (counted missing). Points sensing.input's inbox and beacons at them. @returns
  /// the messages taken since the last call, their bytes, and the missing ones.
  AgentWireReport gather(ReceivedSensing& sensing);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The message robot `robot` sends on the sensing `in` (its instant, position and velocity)
/// after the answer `last` (its outbox): the message the simulator's network carries for it.
[[nodiscard]] control::NeighborMessage own_message(int robot, const control::AgentInput& in,
                                                   const control::AgentOutput& last);

}  // namespace safeform::app
