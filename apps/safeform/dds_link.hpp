#pragma once
/// @file
/// One robot's link between the world process and its agent process over Cyclone DDS
/// (docs/middleware.md): the world publishes rt/robot<i>/sensing (everything the controller reads
/// this step), the agent answers on rt/robot<i>/step (its command, message and status) and
/// publishes the command on rt/robot<i>/cmd_vel as a geometry_msgs/msg/Twist. Every participant
/// is confined to the loopback interface unless CYCLONEDDS_URI says otherwise.

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "safeform/control/controller.hpp"

namespace safeform::app {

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
  int step = 0;                                      ///< step index; −1: the run is over
  control::AgentInput input;                         ///< points into the vectors below
  std::vector<control::ObstacleEstimate> obstacles;  ///< AgentInput::obstacles
  std::vector<control::NeighborMessage> inbox;       ///< AgentInput::inbox
  std::vector<control::Beacon> beacons;              ///< AgentInput::beacons
  std::vector<Vec2> sensed_robots_m;                 ///< AgentInput::sensed_robots_m
  std::vector<Vec2> scan_points_m;                   ///< AgentInput::scan_points_m
};

/// What the world received for one step of one robot.
struct ReceivedStep {
  int step = 0;                                          ///< the step it answers
  control::AgentOutput output;                           ///< mode points into `mode`
  std::string mode;                                      ///< the controller's mode name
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

  /// Waits until the other side's reader and writer are matched; false on timeout.
  [[nodiscard]] bool wait_for_peer(std::chrono::milliseconds timeout);
  /// Whether the other side's reader is still matched (its process is there).
  [[nodiscard]] bool peer_present() const;
  /// World side: publishes the sensing of `step` (−1 with an empty input: the run is over).
  void publish_sensing(int step, const control::AgentInput& input);
  /// Agent side: the next sensing, or nullopt after `timeout`.
  [[nodiscard]] std::optional<ReceivedSensing> next_sensing(std::chrono::milliseconds timeout);
  /// Agent side: publishes the controller's answer to `step`.
  void publish_step(int step, const control::AgentOutput& output, control::StepStatus status,
                    const std::vector<std::pair<int, double>>& tolerances);
  /// World side: the answer to `step` (earlier ones are dropped), or nullopt after `timeout` or as
  /// soon as the agent's reader is gone (its process ended).
  [[nodiscard]] std::optional<ReceivedStep> step_answer(int step,
                                                        std::chrono::milliseconds timeout);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace safeform::app
