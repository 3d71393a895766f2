#pragma once
/// @file
/// Scenario files (YAML, docs/scenario-format.md): one file describes a whole run. Every problem
/// is reported as `FILE:LINE: FIELD: message`.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "safeform/control/registry.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::scenario {

/// The most steps a scenario may run.
inline constexpr long long kMaxSteps = 1'000'000;
/// The most robot-steps (robots × (steps + 1)) a scenario may record: about 0.7 GB of trajectory.
inline constexpr long long kMaxRobotSteps = 5'000'000;
/// The largest magnitude of a scenario's positions [m], velocities [m/s] and directions: far
/// beyond any arena, well short of where double arithmetic loses the millimetre.
inline constexpr double kMaxCoordinate = 1e6;
/// The most robots a scenario may have (its start checks compare every pair).
inline constexpr std::size_t kMaxRobots = 10'000;
/// The most formation edges.
inline constexpr std::size_t kMaxFormationEdges = 100'000;
/// The most vertices of one polygon (obstacle or map) or waypoint loop.
inline constexpr std::size_t kMaxPolygonVertices = 2'000;
/// The most vertices of all of a scenario's polygons together.
inline constexpr std::size_t kMaxScenarioVertices = 100'000;
/// The longest a scenario `name` may be; it names the output folder, so it is a plain file name of
/// the POSIX portable characters A–Z a–z 0–9 . _ -, not starting with '.'.
inline constexpr std::size_t kMaxNameLength = 100;

/// A loaded, validated scenario.
struct Scenario {
  sim::SimulationSpec simulation;         ///< the run
  control::ControllerConfig controllers;  ///< parameter block of every controller
  std::string controller = "composed";    ///< controller used unless the caller picks one
  /// Per controller with a parameter block, the "FILE:LINE: FIELD" that an error building it
  /// names: composed's `tree_file` where one is set, else the block.
  std::map<std::string, std::string, std::less<>> controller_locations;
};

/// Why a run may not start as given: a robot inside or touching an obstacle, or overlapping
/// another robot.
struct StartProblem {
  int robot = 0;        ///< the first robot with a problem
  std::string message;  ///< what is wrong, naming the robot and the obstacle or robot
};

/// The first start-state problem of `spec` (positions at t = 0), or nullopt when every robot is
/// clear of the obstacles and of the other robots. Scenario files are checked with it, and so are
/// starts moved after loading (`safeform run --start-jitter`).
[[nodiscard]] std::optional<StartProblem> find_start_problem(const sim::SimulationSpec& spec);

/// Why `robots` robots cannot run `steps` steps (more than kMaxRobotSteps samples to record), or
/// nullopt. Scenario files are checked with it, and so is `safeform run --steps`.
[[nodiscard]] std::optional<std::string> recording_problem(std::size_t robots, long long steps);

/// The perception mode `name` names ("oracle" or "lidar"), given as option `option`
/// ("--perception" from the CLI).
/// @throws safeform::Error naming the option, the name and the modes allowed.
[[nodiscard]] sim::Perception perception_named(std::string_view name, std::string_view option);

/// The most threads a run may ask for: more than any machine this runs on.
inline constexpr long long kMaxThreads = 1024;

/// What a run may change of a loaded scenario: the options of `safeform run` and the arguments
/// of the Python package's `simulate`.
struct RunOverrides {
  std::optional<std::string> controller = std::nullopt;  ///< a controller name (checked later)
  std::optional<std::string> perception = std::nullopt;  ///< "oracle" or "lidar"
  std::optional<long long> seed = std::nullopt;          ///< random seed, ≥ 0
  /// step limit, in [1, kMaxSteps] and within kMaxRobotSteps recorded robot-steps
  std::optional<long long> steps = std::nullopt;
  /// threads of a step (sim::SimulationSpec::threads), in [0, kMaxThreads]; 0: one per core
  std::optional<long long> threads = std::nullopt;
};

/// Applies `overrides` to `scenario`. Errors name each option as `option_prefix` and its name
/// ("--steps" from the CLI, "steps" from Python).
/// @throws safeform::Error for a value out of its range or an unknown perception mode.
void apply_overrides(Scenario& scenario, const RunOverrides& overrides,
                     std::string_view option_prefix);

/// Builds the scenario's controller (its `controller`, or `override_name` when not empty) for
/// each robot, with the scenario's parameter blocks.
/// @throws safeform::Error for an unknown controller name, before any run starts.
[[nodiscard]] sim::ControllerFactory controller_factory(const Scenario& scenario,
                                                        std::string_view override_name = {});

/// Everything `safeform run` checks before its first step, so that a scenario that passes runs:
/// the simulation spec, and every robot's controller (the scenario's, or `override_name` when not
/// empty) built with its behavior tree. `safeform validate` is this check.
/// @throws safeform::Error, "FILE:LINE: FIELD: message" where the problem has a line.
void check_runnable(const Scenario& scenario, std::string_view override_name = {});

/// Parses and validates scenario text; `source` names it in messages (a file path).
/// @throws safeform::Error "SOURCE:LINE: FIELD: message" for the first problem found.
[[nodiscard]] Scenario parse_scenario(std::string_view yaml_text, std::string_view source);

/// Reads, parses and validates a scenario file.
/// @throws safeform::Error if the file cannot be read, or as parse_scenario.
[[nodiscard]] Scenario load_scenario(const std::filesystem::path& file);

}  // namespace safeform::scenario
