#pragma once
/// @file
/// The behavior-tree nodes of the composed controller (trees/formation.xml): predicates that read
/// one robot's local situation and mode actions that configure its control step. They talk to
/// the controller through a ComposedStepContext; `register_composed_nodes` adds them to a
/// behavior::Factory (the CLI uses it with a null context to print models and check trees).

#include <cstdint>
#include <limits>
#include <span>
#include <string_view>

#include "safeform/behavior/factory.hpp"
#include "safeform/core/types.hpp"

namespace safeform::control {

/// The operating modes of Fig. 2 / Algorithm 1.
enum class ComposedMode : std::uint8_t {
  Stop,                    ///< StopMission: at the goal; zero nominal velocity
  Safety,                  ///< SafetyQP: only H1 (obstacles, robots)
  ConnectivitySeparation,  ///< ConnectivityAwareSeparation: H1 + H2, detour if stalled
  SeparateAndReach,        ///< SeparateAndReach: H1 only, detour if stalled, rendezvous at goal
  Slack,                   ///< SlackModeQP: tolerances ε_ij raised toward ε_max
  Recovery,                ///< RecoveryModeQP: tolerances lowered back to ε_nom
  Nominal,                 ///< NominalModeQP: H1 + H2 + H3 at the current tolerances
};

/// Stable lower-case name, e.g. "separate_and_reach" (trajectory.csv, metrics.json).
[[nodiscard]] std::string_view to_string(ComposedMode mode);

/// Every mode, in the order above.
inline constexpr ComposedMode kComposedModes[] = {ComposedMode::Stop,
                                                  ComposedMode::Safety,
                                                  ComposedMode::ConnectivitySeparation,
                                                  ComposedMode::SeparateAndReach,
                                                  ComposedMode::Slack,
                                                  ComposedMode::Recovery,
                                                  ComposedMode::Nominal};

/// How the formation tolerances move this step.
enum class TolerancePolicy : std::uint8_t {
  Hold,   ///< ε_ij unchanged
  Raise,  ///< pressed edges move toward ε_max at `tolerance_rate_mps`
  Lower,  ///< every edge moves toward ε_nom at `tolerance_rate_mps`
};

/// The keep-right rule (docs/composed.md#keep-right): a teammate within `range_m`, not behind the
/// robot, whose closest approach (at its beacon velocity, against the robot at its own speed along
/// u_nom) comes within `lookahead_s` and `miss_distance_m` turns the robot's u_nom and CLF target
/// to the right (for a formation member, only a teammate coming within 60° of head-on), by
/// `gain_rad` per unit of summed weight, (1 − t/lookahead)(1 − miss/miss_distance) each, at most
/// `max_turn_rad`; the CLF then aims `horizon_s` of v_max along the turned heading. Not within
/// `range_m` of the goal, and not while following a path.
struct KeepRight {
  bool active = false;           ///< the rule applies this step
  double range_m = 1.0;          ///< how far teammates count [m], > 0
  double lookahead_s = 5.0;      ///< how soon a closest approach counts [s], > 0
  double miss_distance_m = 0.2;  ///< how close a closest approach counts [m], > 0
  double gain_rad = 2.0;         ///< turn per unit of summed weight [rad], ≥ 0
  double max_turn_rad = 1.0;     ///< largest turn [rad], in [0, π/2]
  double horizon_s = 2.0;        ///< the turned CLF target's distance over v_max [s], > 0
};

/// What the mode actions decide for one step.
struct ModeDecision {
  ComposedMode mode = ComposedMode::Nominal;          ///< the selected mode
  bool connectivity_level = true;                     ///< H2 rows active
  bool formation_level = true;                        ///< H3 rows active
  TolerancePolicy tolerance = TolerancePolicy::Hold;  ///< how ε_ij moves
  double tolerance_rate_mps = 0.0;                    ///< |ε̇| for Raise / Lower [m/s]
  bool recovery_gain = false;                         ///< use γ_f,rec instead of γ_f,base for H3
  bool stop = false;                                  ///< nominal velocity zero
  bool detour_allowed = false;  ///< a stalled robot may take the tangential detour
  bool clf = false;             ///< the goal CLF row is in the QP
  double clf_rate_per_s = 0.0;  ///< α of the CLF row
  /// u_nom and the CLF track the planned path's next waypoint instead of the slot goal.
  bool follow_path = false;
  KeepRight keep_right;  ///< the keep-right rule for oncoming teammates (off unless a node sets it)
};

/// A graph neighbour as the robot last heard it.
struct LinkState {
  Vec2 offset_m = Vec2::Zero();               ///< p_j − p_i, with p_j extrapolated to now [m]
  Vec2 relative_velocity_mps = Vec2::Zero();  ///< v_j − v_i [m/s]
  double age_s = std::numeric_limits<double>::infinity();  ///< age of its last message [s]
};

/// One robot's local situation, filled by the controller before each tick, and the decision the
/// tree writes back.
struct ComposedStepContext {
  double time_s = 0.0;           ///< current time [s]
  double goal_distance_m = 0.0;  ///< ‖p_i − slot goal‖ [m]
  double obstacle_clearance_m = std::numeric_limits<double>::infinity();  ///< min obstacle h [m]
  double robot_clearance_m = std::numeric_limits<double>::infinity();  ///< min ‖p_ij‖ − d_min [m]
  double communication_range_m = 1.0;                                  ///< R_c [m]
  std::span<const LinkState> links;                                    ///< one per graph neighbour
  double time_without_progress_s = 0.0;  ///< time since the goal distance last shrank [s]
  double last_formation_slack = 0.0;     ///< δ₃ of the previous step
  double tolerance_excess_m = 0.0;       ///< max over edges of ε_ij − ε_nom [m]
  bool neighbor_pressed = false;         ///< a neighbour reports an obstacle pressing on it
  bool self_pressed = false;             ///< written by the proximity predicate
  /// The straight line to the slot goal crosses an obstacle of the robot's map (inflated).
  bool goal_occluded = false;
  bool path_available = false;  ///< the robot's map has a path to its slot goal this step
  ModeDecision decision;        ///< written by the actions
};

/// Adds every composed-controller node to `factory`. With a null `context` the nodes can be
/// loaded and listed but not ticked.
void register_composed_nodes(behavior::Factory& factory, ComposedStepContext* context);

/// The built-in default tree, trees/formation.xml, as embedded at build time.
[[nodiscard]] std::string_view default_formation_tree_xml();

}  // namespace safeform::control
