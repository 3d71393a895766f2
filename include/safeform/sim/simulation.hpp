#pragma once
/// @file
/// The closed loop: each step, every robot broadcasts, the network delivers, every controller
/// steps on its own AgentInput, and the world advances. Ground truth is recorded for the metrics.

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "safeform/comm/network.hpp"
#include "safeform/control/controller.hpp"
#include "safeform/perception/lidar.hpp"
#include "safeform/perception/tracker.hpp"
#include "safeform/sim/world.hpp"

namespace safeform::sim {

/// How robots perceive obstacles.
enum class Perception : std::uint8_t {
  Oracle,  ///< the true polygons within sensing range, with their true motion
  Lidar,   ///< each robot's own lidar scans, estimated by its own ObstacleTracker
};

/// Stable lower-case name: "oracle" or "lidar".
[[nodiscard]] std::string_view to_string(Perception perception);
/// The perception mode named `name` ("oracle" or "lidar"); nullopt for any other name.
[[nodiscard]] std::optional<Perception> parse_perception(std::string_view name);

/// What the simulator does where a robot would move into an obstacle or a teammate. Contacts are
/// counted either way (metrics).
enum class ContactModel : std::uint8_t {
  Block,  ///< static obstacles and teammates stop it at their surface; a mover pushes it
  Pass,   ///< it passes through
};

/// Stable lower-case name: "block" or "pass".
[[nodiscard]] std::string_view to_string(ContactModel contact);
/// The contact model named `name` ("block" or "pass"); nullopt for any other name.
[[nodiscard]] std::optional<ContactModel> parse_contact_model(std::string_view name);

/// When the goal counts as reached.
enum class GoalMode : std::uint8_t {
  Centre,     ///< the formation centre within goal_tolerance_m of the goal (the paper's)
  EverySlot,  ///< every robot within goal_tolerance_m of its own slot goal (swaps)
};

/// Stable lower-case name: "centre" or "every_slot".
[[nodiscard]] std::string_view to_string(GoalMode mode);
/// The goal mode named `name` ("centre" or "every_slot"); nullopt for any other name.
[[nodiscard]] std::optional<GoalMode> parse_goal_mode(std::string_view name);

/// A robot that stops responding mid-run: from `halt_at_s` on, its controller no longer runs, it
/// sends no messages or beacons and it stands still, an obstacle to the others.
struct RobotFault {
  int robot = 0;           ///< robot index
  double halt_at_s = 0.0;  ///< when it stops [s], ≥ 0
};

/// Everything one run needs.
struct SimulationSpec {
  std::string name;                                ///< scenario name, for reports
  double dt_s = 0.1;                               ///< control period [s], > 0
  std::uint64_t seed = 0;                          ///< seed of every random draw in the run
  int steps = 1000;                                ///< step limit, > 0
  Dynamics dynamics = Dynamics::SingleIntegrator;  ///< robot model
  UnicycleParams unicycle;                         ///< used when dynamics is Unicycle
  std::vector<Pose2> starts;                       ///< start pose of each robot (world frame)
  control::TeamSpec team;                          ///< formation, goal, radius, speed limit, R_c
  std::vector<MovingObstacle> obstacles;           ///< ground-truth obstacles
  /// R_s: obstacles (oracle) and robots closer than this are perceived [m], > 0
  double sensing_range_m = 1.5;
  perception::LidarParams lidar;      ///< the sensor, with Perception::Lidar
  perception::TrackerParams tracker;  ///< the estimator, with Perception::Lidar
  comm::NetworkParams network;        ///< network model (range defaults to team R_c if infinite)
  double goal_tolerance_m = 0.05;     ///< goal reached: formation centre this close [m], > 0
  GoalMode goal_mode = GoalMode::Centre;  ///< what goal_tolerance_m is measured on
  /// No progress: the run stops when the robots' mean remaining path length to their slot goals
  /// (straight-line distance where no path exists) has not shrunk by progress_m ...
  double progress_m = 0.05;
  double no_progress_s = 20.0;       ///< ... in this long, goal not reached [s], > 0
  double deadlock_speed_mps = 1e-3;  ///< deadlock: every robot slower than this ...
  double deadlock_duration_s = 5.0;  ///< ... for this long, goal not reached [s], > 0
  int trace_robot = -1;              ///< robot whose controller internals are recorded, or −1
  Perception perception = Perception::Oracle;  ///< how obstacles are perceived
  bool stop_at_goal = false;                   ///< end the run when the goal is reached ...
  /// ... and the team has settled there: every running robot within goal_tolerance_m of its slot
  /// goal (the formation re-formed), or at most this long after the goal was first reached [s],
  /// ≥ 0 (0: at once)
  double settle_s = 15.0;
  std::vector<RobotFault> faults;              ///< robots that stop responding, at most one each
  ContactModel contact = ContactModel::Block;  ///< what a contact does to the robots
  /// Threads the robots of a step are sensed and controlled on (0: one per hardware thread);
  /// the run is the same for any count.
  int threads = 1;

  /// @throws safeform::Error naming the first inconsistent field.
  void validate() const;
};

/// The mode recorded for a robot that a RobotFault has halted.
inline constexpr std::string_view kHaltedMode = "halted";

/// Why a run ended.
enum class StopReason : std::uint8_t {
  StepLimit,    ///< the step limit was reached
  GoalReached,  ///< the goal was reached and stop_at_goal is set
  Deadlock,     ///< every robot stood still for deadlock_duration_s away from the goal
  NoProgress,   ///< the remaining path length did not shrink by progress_m in no_progress_s
};

/// Stable lower-case name, e.g. "goal_reached".
[[nodiscard]] std::string_view to_string(StopReason reason);

/// One robot at one recorded instant.
struct RobotSample {
  Pose2 pose;                        ///< body pose [m, rad]
  Vec2 point_m = Vec2::Zero();       ///< the point the controller steers [m]
  Vec2 command_mps = Vec2::Zero();   ///< command issued at this instant [m/s]
  Vec2 velocity_mps = Vec2::Zero();  ///< velocity the point then moved with [m/s]
  control::StepStatus status = control::StepStatus::Ok;  ///< controller outcome
  std::string_view mode;                                 ///< controller mode (static string)
  double solve_time_s = 0.0;                             ///< wall time of the controller step [s]
  double perception_time_s = 0.0;  ///< wall time of the robot's scan and obstacle estimation [s]
  double safety_slack_m = 0.0;     ///< slack the controller put on a safety constraint [m]
  bool halted = false;             ///< a RobotFault has stopped the robot
  /// Contacts ContactModel::Block resolved on the step that reached this state: the robot was
  /// stopped at a static obstacle's surface, pushed out by a mover, or stopped at a teammate's.
  bool blocked_by_static = false;
  bool pushed_by_mover = false;   ///< see blocked_by_static
  bool blocked_by_robot = false;  ///< see blocked_by_static
  double blocked_depth_m = 0.0;   ///< how deep the step would have taken it, deepest of those [m]

  /// The mode as trajectory.csv writes it: "final" at the final state, which has none.
  [[nodiscard]] std::string_view mode_label() const { return mode.empty() ? "final" : mode; }
};

/// One formation edge (i, j) at one recorded instant: the tolerance ε each end's controller keeps
/// the pair's distance within (Controller::formation_tolerance_m) [m]; NaN where it keeps none,
/// where that robot is halted, and at the final instant.
struct EdgeTolerance {
  double by_first_m = std::numeric_limits<double>::quiet_NaN();   ///< robot i's, toward j
  double by_second_m = std::numeric_limits<double>::quiet_NaN();  ///< robot j's, toward i
};

/// The recorded run: samples[k][i] is robot i at time_s[k]. The last instant is the final state,
/// with no command.
struct RunRecord {
  std::vector<double> time_s;
  std::vector<std::vector<RobotSample>> samples;
  /// The formation edges' tolerances: instant k, edge e of team.formation_edges at
  /// [k · edges + e].
  std::vector<EdgeTolerance> edge_tolerances;
  StopReason stop = StopReason::StepLimit;
  long messages_delivered = 0;  ///< by the network
  long messages_lost = 0;       ///< dropped or out of range
  /// Bytes of every message sent (54-byte header: sender, stamp, position, velocity, two flags,
  /// escape clearance; then 8 bytes per payload value), summed, and the largest.
  long long message_bytes_sent = 0;
  long messages_sent = 0;      ///< messages the robots sent (one per robot per step)
  long beacons_sent = 0;       ///< beacons the robots sent (one per robot per step, if on)
  long max_message_bytes = 0;  ///< largest message [bytes]
  /// Controller internals of spec.trace_robot, one per step (trace[k] belongs to time_s[k]).
  std::vector<control::StepTrace> trace;
  /// Lidar only: the largest distance by which an estimated obstacle piece reached outside every
  /// true obstacle (a phantom or a stale memory) [m].
  double max_outline_error_m = 0.0;
  /// Lidar only: the largest error of a moving estimate's velocity against the true obstacle
  /// nearest to it [m/s].
  double max_velocity_error_mps = 0.0;
};

/// The team as the controllers are given it (ControllerFactory's team): spec.team, with unicycles
/// the robot radius grown by the look-ahead ℓ, since the controllers steer the point ℓ ahead.
[[nodiscard]] control::TeamSpec steered_team(const SimulationSpec& spec);

/// Builds one robot's controller: (robot index, team) → controller. With SimulationSpec::threads
/// > 1, a Simulation calls it for different robots concurrently.
using ControllerFactory =
    std::function<std::unique_ptr<control::Controller>(int robot, const control::TeamSpec& team)>;

/// Called after each step with (steps done, step limit).
using ProgressCallback = std::function<void(int, int)>;

/// What one robot sensed and was given on one step: enough to replay its own cycle (its tracker
/// and its controller) without the simulator, for benchmarks and recorded runs.
struct RobotStepView {
  int robot = 0;        ///< robot index
  double time_s = 0.0;  ///< the step's instant [s]
  /// Its lidar scan this step, or null when it does not scan (oracle perception and a controller
  /// that reads no raw points).
  const perception::Scan* scan = nullptr;
  /// With lidar: the teammates its tracker removed from the scan, at the positions their
  /// messages and beacons gave.
  std::span<const geometry::Disc> teammates;
  /// What its controller was given this step (the obstacles are its tracker's estimates, or the
  /// truth with the oracle).
  const control::AgentInput* input = nullptr;
};

/// Called for every running robot on every step, after its controller's step, on the thread that
/// ran it: with SimulationSpec::threads > 1, calls for different robots come concurrently.
using StepObserver = std::function<void(const RobotStepView&)>;

/// A run in progress, one step at a time (run_simulation steps one to its end). Each step goes
/// through the loop's stages in order, each on its own:
///   1. broadcast: every running robot sends its message (and the bytes are counted);
///   2. exchange: the network delivers messages and beacons (the beacons' range queries on the
///      run's threads);
///   3. observe: the obstacles' shapes and motion at this instant;
///   4. sense and control: each robot scans and estimates (or is given the true obstacles),
///      finds its nearby teammates and steps its controller, on SimulationSpec::threads threads
///      (each robot reads only this step's state and messages and writes only its own outputs,
///      so the run is the same for any thread count);
///   5. advance: commands saturated at v_max, the dynamics, ContactModel::Block;
///   6. record: the step's samples;
///   7. judge: goal, progress and deadlock on the state just reached.
class Simulation {
 public:
  /// Builds every robot's controller with `make` and the network, trackers and sensors.
  /// @throws safeform::Error if the spec is invalid.
  Simulation(const SimulationSpec& spec, const ControllerFactory& make);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  /// Runs one step; false once the run has ended (a stop reason or the step limit), after which
  /// step() does nothing. An exception from a controller is rethrown here (the lowest robot
  /// index's, whatever the thread count).
  bool step();
  /// Halts `robot` from the next step on, as a RobotFault would: its controller no longer runs,
  /// it sends no messages or beacons and stands still, an obstacle to the others (a robot whose
  /// controller was lost mid-run).
  void halt(int robot);
  /// Undoes halt() from the next step on: the robot's controller runs again (a restarted one,
  /// where the factory's object stands for another process) and, with lidar, its tracker starts
  /// afresh, as a restarted robot's perception would. False, and nothing changes, where a
  /// scenario RobotFault has halted the robot by now: a fault is not undone.
  bool resume(int robot);
  /// Sets the observer of every robot's step from the next step on (an empty one: none).
  void set_observer(StepObserver observer);
  /// Steps done so far.
  [[nodiscard]] int steps_done() const;
  /// The run recorded so far; complete (with the final state) once step() has returned false.
  [[nodiscard]] const RunRecord& record() const;
  /// Moves the record out; the Simulation is then spent.
  [[nodiscard]] RunRecord take_record();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Runs the loop. With Perception::Oracle each robot receives the true polygons within sensing
/// range, with their true velocities and accelerations; with Perception::Lidar it receives what
/// its own tracker estimated from its own scans (other robots' discs block the beams; returns of
/// the teammates it heard, at the positions their messages and beacons give, are ignored). Either
/// way it senses the true controlled points of the other robots within sensing range.
/// @throws safeform::Error if the spec is invalid.
/// `observer`, when set, sees every robot's step (Simulation::set_observer).
[[nodiscard]] RunRecord run_simulation(const SimulationSpec& spec, const ControllerFactory& make,
                                       const ProgressCallback& progress = {},
                                       const StepObserver& observer = {});

/// True when the controlled points at one instant of the robots still running (not halted by a
/// fault) reach the goal as spec.goal_mode says; false when every robot has halted.
[[nodiscard]] bool goal_reached(const SimulationSpec& spec, const std::vector<RobotSample>& robots);

/// True when every robot still running is within spec.goal_tolerance_m of its own slot goal (the
/// goal of goal mode every_slot, whatever spec.goal_mode says): the team has settled at the goal,
/// its formation re-formed. False when every robot has halted.
[[nodiscard]] bool settled_at_goal(const SimulationSpec& spec,
                                   const std::vector<RobotSample>& robots);

/// What goal_reached compares with spec.goal_tolerance_m at one instant [m]: with goal mode centre,
/// the distance of the running robots' mean controlled point from the mean of their slot goals;
/// with every_slot, the largest distance of a running robot from its slot goal. +∞ when every
/// robot has halted.
[[nodiscard]] double goal_distance_m(const SimulationSpec& spec,
                                     const std::vector<RobotSample>& robots);

}  // namespace safeform::sim
