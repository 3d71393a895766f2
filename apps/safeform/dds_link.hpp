#pragma once
/// @file
/// One robot's link between the world process and its agent process over Cyclone DDS
/// (docs/middleware.md): the world publishes rt/robot<i>/sensing (everything the controller reads
/// this step), the agent answers on rt/robot<i>/step (its command, message and status) and
/// publishes the command on rt/robot<i>/cmd_vel as a geometry_msgs/msg/Twist. An agent that has
/// matched the world says hello on rt/robot<i>/step (step kAgentHello), so that the world knows
/// when a new or restarted agent is ready. Every participant is confined to the loopback
/// interface unless CYCLONEDDS_URI says otherwise.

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

/// What an agent received for one step: the step's index and the controller's input, with the
/// storage its spans point into.
struct ReceivedSensing {
  int step = 0;                  ///< step index; −1: the run is over
  std::uint32_t wire_bytes = 0;  ///< the sample's serialized size as taken (CDR and header)
  control::AgentInput input;     ///< points into the vectors below
  std::vector<control::ObstacleEstimate> obstacles;  ///< AgentInput::obstacles
  std::vector<control::NeighborMessage> inbox;       ///< AgentInput::inbox
  std::vector<control::Beacon> beacons;              ///< AgentInput::beacons
  std::vector<Vec2> sensed_robots_m;                 ///< AgentInput::sensed_robots_m
  std::vector<Vec2> scan_points_m;                   ///< AgentInput::scan_points_m
};

/// What the world received for one step of one robot.
struct ReceivedStep {
  int step = 0;                          ///< the step it answers; kAgentHello: an agent's hello
  std::uint32_t wire_bytes = 0;          ///< the sample's serialized size as taken (CDR and header)
  std::uint32_t sensing_wire_bytes = 0;  ///< the answered sensing's, as the agent took it
  control::AgentOutput output;           ///< mode points into `mode`
  std::string mode;                      ///< the controller's mode name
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
  /// World side: publishes the sensing of `step` (−1 with an empty input: the run is over).
  void publish_sensing(int step, const control::AgentInput& input);
  /// Agent side: the next sensing, or nullopt after `timeout`.
  [[nodiscard]] std::optional<ReceivedSensing> next_sensing(std::chrono::milliseconds timeout);
  /// Agent side: publishes the controller's answer to `step`, which answers a sensing of
  /// `sensing_wire_bytes` (ReceivedSensing::wire_bytes).
  void publish_step(int step, const control::AgentOutput& output, control::StepStatus status,
                    const std::vector<std::pair<int, double>>& tolerances,
                    std::uint32_t sensing_wire_bytes);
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

}  // namespace safeform::app
