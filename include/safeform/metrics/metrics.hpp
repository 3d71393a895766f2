#pragma once
/// @file
/// The paper's Table I figures, computed from a recorded run against ground truth
/// (definitions in docs/metrics.md).

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "safeform/sim/simulation.hpp"

namespace safeform::metrics {

/// Table I figures of one run; the fields are the keys of metrics.json.
struct RunMetrics {
  std::string scenario;               ///< scenario name
  std::string controller;             ///< controller name
  std::string perception = "oracle";  ///< how robots saw obstacles: oracle or lidar
  std::string contact = "block";      ///< the simulator's contact model: block or pass
  /// Lidar only: the sensor (beams, field of view, range, noise σ, dropout probability).
  std::optional<perception::LidarParams> sensor;
  /// Lidar only: the largest distance an estimated obstacle piece reached outside the truth [m].
  std::optional<double> max_outline_error_m;
  /// Lidar only: the largest velocity error of a moving estimate [m/s].
  std::optional<double> max_velocity_error_mps;
  int robots = 0;             ///< team size
  int obstacles = 0;          ///< obstacles in the world
  int steps = 0;              ///< control steps executed
  double dt_s = 0.0;          ///< control period [s]
  bool reached_goal = false;  ///< formation centre came within the goal tolerance
  bool deadlock = false;      ///< the run stopped on a detected deadlock
  /// Why the run ended: step_limit, goal_reached, deadlock or no_progress (sim::StopReason).
  std::string stop_reason = "step_limit";
  std::string goal_mode = "centre";  ///< what reached_goal measures: centre or every_slot
  /// The run ended without reaching the goal on a deadlock or for lack of progress (Table I: Fail).
  [[nodiscard]] bool failed() const { return deadlock || stop_reason == "no_progress"; }
  std::optional<double> time_to_goal_s;  ///< first time the goal was reached [s]
  /// first time, from time_to_goal_s on, that every running robot was within goal_tolerance_m of
  /// its slot goal (the formation re-formed at the goal) [s]
  std::optional<double> time_to_settle_s;
  double final_formation_error_m = 0.0;        ///< formation error at the last instant [m]
  double avg_formation_error_m = 0.0;          ///< mean formation error over all instants [m]
  double min_robot_obstacle_distance_m = 0.0;  ///< min sd(p_i, P) − r over time [m]; < 0: collision
  double min_robot_robot_distance_m = 0.0;  ///< min ‖p_i − p_j‖ − 2r over time [m]; < 0: collision
  int collisions = 0;  ///< (instant, pair) contacts, robot–robot and robot–obstacle
  int static_obstacle_contacts = 0;  ///< of those, with an obstacle that never moves
  int moving_obstacle_contacts = 0;  ///< of those, with a moving obstacle
  int robot_contacts = 0;            ///< of those, robot–robot
  /// Contacts of a moving obstacle with a robot halted by a fault (it cannot act): counted here,
  /// not in collisions.
  int halted_robot_contacts = 0;
  /// min sd(p_i, P) − r over time and the static obstacles only [m]; +∞ without one.
  double min_static_obstacle_distance_m = 0.0;
  double avg_solve_time_ms = 0.0;       ///< mean controller step wall time per robot per step [ms]
  double max_solve_time_ms = 0.0;       ///< largest controller step wall time [ms]
  double avg_step_solve_time_ms = 0.0;  ///< mean over steps of the robots' summed step times [ms]
  double avg_perception_time_ms =
      0.0;  ///< mean scan-and-estimation wall time per robot per step [ms]
  double max_perception_time_ms = 0.0;  ///< largest scan-and-estimation wall time [ms]
  int qp_fallbacks = 0;                 ///< controller steps that returned SafeFallback
  int slack_steps = 0;                  ///< controller steps that softened a safety constraint
  double max_safety_slack_m = 0.0;      ///< the largest such slack [m]
  long messages_sent = 0;               ///< messages the robots sent
  long messages_lost = 0;               ///< of those, dropped or out of range
  long beacons_sent = 0;                ///< beacons the robots sent (communication.beacons)
  double avg_message_bytes = 0.0;       ///< mean message size [bytes]
  long max_message_bytes = 0;           ///< largest message [bytes]
  /// Fraction of robot-steps spent in each controller mode (trajectory.csv's mode), by name,
  /// sorted; the fractions sum to 1.
  std::vector<std::pair<std::string, double>> mode_time_fraction;
};

/// Formation error at one instant: mean over formation edges (i, j) of
/// | ‖p_i − p_j‖ − ‖o_i − o_j‖ | with o the formation offsets [m]; 0 without edges.
[[nodiscard]] double formation_error(const control::TeamSpec& team,
                                     const std::vector<sim::RobotSample>& robots);

/// The team's figures at one recorded instant (timeseries.csv, docs/metrics.md): the run's minima
/// are the minima of these over its instants.
struct InstantFigures {
  double min_robot_obstacle_distance_m = 0.0;   ///< as RunMetrics's, at this instant; +∞: none
  double min_static_obstacle_distance_m = 0.0;  ///< as RunMetrics's, at this instant; +∞: none
  double min_robot_robot_distance_m = 0.0;      ///< as RunMetrics's, at this instant; +∞: none
  double formation_error_m = 0.0;               ///< formation_error at this instant [m]
  double goal_distance_m = 0.0;                 ///< sim::goal_distance_m at this instant [m]
  int contacts = 0;  ///< (pair) contacts at this instant, counted as RunMetrics::collisions
};

/// A run's figures instant by instant.
struct RunTimeseries {
  std::vector<InstantFigures> instants;  ///< one per recorded instant
  /// Robot i's clearance at instant k, at [k · robots + i]: sd(p_i, P) − r to the nearest
  /// obstacle, measured as min_robot_obstacle_distance_m (a halted robot's to the static ones
  /// only); +∞ with none [m].
  std::vector<double> obstacle_clearance_m;
};

/// All figures of a run, and its figures instant by instant into `series` when given. Robot
/// positions are body positions (pose.position_m); obstacles are at their true pose at each
/// instant.
[[nodiscard]] RunMetrics compute_metrics(const sim::SimulationSpec& spec,
                                         const sim::RunRecord& record, std::string_view controller,
                                         RunTimeseries* series = nullptr);

/// metrics.json text (2-space indent); time_to_goal_s is null when the goal was not reached, and
/// time_to_settle_s when the team did not settle there.
[[nodiscard]] std::string to_json(const RunMetrics& metrics);

}  // namespace safeform::metrics
