#pragma once
/// @file
/// The decentralisation contract: what one robot's controller may read (AgentInput) and what it
/// writes (AgentOutput) each control step. Nothing else reaches a controller; control/ never
/// includes sim/.

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "safeform/core/types.hpp"
#include "safeform/geometry/polygon.hpp"
#include "safeform/qp/dense_qp.hpp"

namespace safeform::control {

/// One obstacle as the robot perceives it (world frame).
struct ObstacleEstimate {
  geometry::Polygon polygon;              ///< estimated outline, counter-clockwise [m]
  Vec2 velocity_mps = Vec2::Zero();       ///< estimated translational velocity [m/s]
  Vec2 acceleration_mps2 = Vec2::Zero();  ///< estimated translational acceleration [m/s²]
  double margin_m = 0.0;                  ///< uncertainty inflation to add to clearances [m], ≥ 0
  double confidence = 1.0;                ///< in [0, 1]
};

/// A message a robot broadcasts to its graph neighbours each step.
struct NeighborMessage {
  int sender = -1;                   ///< robot index of the sender
  double stamp_s = 0.0;              ///< sender's time when it was sent [s]
  Vec2 position_m = Vec2::Zero();    ///< sender's position [m]
  Vec2 velocity_mps = Vec2::Zero();  ///< sender's last command [m/s]
  std::vector<double> payload;       ///< controller-specific fields
  bool escaping = false;             ///< the sender is escaping a moving obstacle and asks for room
  bool yielding = false;             ///< the sender makes room for an escaping teammate
  /// While escaping, the sender's smallest moving-obstacle barrier value [m] (< 0): of two
  /// escaping teammates, the one with the smaller value has the right of way.
  double escape_clearance_m = 0.0;
};

/// What every robot broadcasts each step to every teammate within R_c, graph neighbour or not:
/// enough to know a teammate as a teammate (its lidar returns are removed from the scan).
struct Beacon {
  int sender = -1;                   ///< robot index of the sender
  double stamp_s = 0.0;              ///< sender's time when it was sent [s]
  Vec2 position_m = Vec2::Zero();    ///< sender's position [m]
  Vec2 velocity_mps = Vec2::Zero();  ///< sender's last velocity [m/s]
  bool escaping = false;             ///< the sender is escaping a moving obstacle and asks for room
  bool yielding = false;             ///< the sender makes room for an escaping teammate
  /// While escaping, the sender's smallest moving-obstacle barrier value [m] (< 0): of two
  /// escaping teammates, the one with the smaller value has the right of way.
  double escape_clearance_m = 0.0;

  /// The beacon that goes with `message`: its sender, stamp, state and flags.
  [[nodiscard]] static Beacon of(const NeighborMessage& message) {
    return {message.sender,   message.stamp_s,  message.position_m,        message.velocity_mps,
            message.escaping, message.yielding, message.escape_clearance_m};
  }
  /// The sender's position extrapolated with its velocity to `time_s` [m].
  [[nodiscard]] Vec2 position_at(double time_s) const {
    return position_m + (time_s - stamp_s) * velocity_mps;
  }
};

/// The robot's own state.
struct RobotState {
  Vec2 position_m = Vec2::Zero();    ///< position of the controlled point [m]
  double heading_rad = 0.0;          ///< heading (meaningful for unicycles) [rad]
  Vec2 velocity_mps = Vec2::Zero();  ///< velocity applied over the last step [m/s]
};

/// Static knowledge every robot of the team has: its slot in the formation and the goal.
struct TeamSpec {
  std::vector<Vec2>
      formation_offsets_m;  ///< offset of each robot's slot from the formation centre [m]
  std::vector<std::pair<int, int>> formation_edges;  ///< undirected formation / communication graph
  Vec2 goal_m = Vec2::Zero();                        ///< goal of the formation centre [m]
  double robot_radius_m = 0.05;                      ///< footprint radius of every robot [m], > 0
  double max_speed_mps = 0.2;                        ///< speed limit ‖u‖ ≤ v_max [m/s], > 0
  double communication_range_m = 1.0;                ///< R_c [m], > 0
  /// Static obstacles known in advance (the scenario's `map:`), possibly wrong: a prior for
  /// guidance that what the robot senses corrects, never used as a safety constraint.
  std::vector<geometry::Polygon> prior_map;

  /// The goal of robot i: the goal plus its formation offset.
  [[nodiscard]] Vec2 slot_goal(int robot) const {
    return goal_m + formation_offsets_m.at(static_cast<std::size_t>(robot));
  }
  /// Number of robots.
  [[nodiscard]] int size() const { return static_cast<int>(formation_offsets_m.size()); }
};

/// Everything one controller step may read.
struct AgentInput {
  int robot = 0;                                ///< this robot's index
  double time_s = 0.0;                          ///< current time [s]
  RobotState self;                              ///< own state
  std::span<const ObstacleEstimate> obstacles;  ///< perceived obstacles within sensing range
  std::span<const NeighborMessage> inbox;       ///< messages received this step
  /// Beacons heard this step from teammates within R_c (empty with `communication.beacons: false`).
  std::span<const Beacon> beacons;
  /// Centres of the other robots the robot senses within sensing range [m] (true positions until
  /// the perception issue lands). Collision avoidance reads these, not the inbox: a teammate that
  /// is not a graph neighbour must still be avoided.
  std::span<const Vec2> sensed_robots_m;
  /// Hit points of the robot's own range scan this step, obstacles and teammates alike (world
  /// frame) [m]: the raw points for controllers that work on them (rigid_elastic). Filled in both
  /// perception modes.
  std::span<const Vec2> scan_points_m;
  /// A nominal velocity from the caller [m/s], in place of the controller's own goal-seeking one:
  /// the controller is then a safety filter of it (a Robotarium script's dxi). Only controllers
  /// whose takes_nominal() is true accept one; the others return InvalidInput. The simulator
  /// leaves it unset.
  std::optional<Vec2> nominal_mps;
};

/// What a controller step returns besides its status.
struct AgentOutput {
  Vec2 command_mps = Vec2::Zero();  ///< velocity command u_i [m/s]
  NeighborMessage outbox;  ///< message to broadcast (sender/stamp/position filled by caller;
                           ///< the controller sets escaping and yielding)
  std::string_view mode = "nominal";              ///< active behaviour, for logs
  qp::QpStatus qp_status = qp::QpStatus::NotRun;  ///< outcome of this step's QP
  /// Active-set changes of this step's QP (distributed_cbf: rows whose line it projected onto).
  int qp_iterations = 0;
  int qp_rows = 0;  ///< rows in this step's QP
  /// Largest slack this step's QP put on a safety constraint it softened (0: none) [m].
  double safety_slack_m = 0.0;
};

/// Outcome of one controller step.
enum class StepStatus : std::uint8_t {
  Ok,            ///< the QP solved; command_mps is its answer
  SafeFallback,  ///< the QP could not be solved; command_mps is the documented fallback
  InvalidInput,  ///< the input was unusable (non-finite state); command_mps is zero
};

/// Stable lower-case name, e.g. "safe_fallback".
[[nodiscard]] std::string_view to_string(StepStatus status);

}  // namespace safeform::control
