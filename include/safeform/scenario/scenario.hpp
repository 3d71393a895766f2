#pragma once
/// @file
/// Scenario files (YAML, docs/scenario-format.md): one file describes a whole run. Every problem
/// is reported as `FILE:LINE: FIELD: message`.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "safeform/control/registry.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::scenario {

/// A loaded, validated scenario.
struct Scenario {
  sim::SimulationSpec simulation;         ///< the run
  control::ControllerConfig controllers;  ///< parameter block of every controller
  std::string controller = "composed";    ///< controller used unless the caller picks one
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

/// Builds the scenario's controller (its `controller`, or `override_name` when not empty) for
/// each robot, with the scenario's parameter blocks.
/// @throws safeform::Error for an unknown controller name, before any run starts.
[[nodiscard]] sim::ControllerFactory controller_factory(const Scenario& scenario,
                                                        std::string_view override_name = {});

/// Parses and validates scenario text; `source` names it in messages (a file path).
/// @throws safeform::Error "SOURCE:LINE: FIELD: message" for the first problem found.
[[nodiscard]] Scenario parse_scenario(std::string_view yaml_text, std::string_view source);

/// Reads, parses and validates a scenario file.
/// @throws safeform::Error if the file cannot be read, or as parse_scenario.
[[nodiscard]] Scenario load_scenario(const std::filesystem::path& file);

}  // namespace safeform::scenario
