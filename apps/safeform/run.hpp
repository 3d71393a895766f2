#pragma once
/// @file
/// `safeform run` and `safeform validate`.

#include <filesystem>
#include <optional>
#include <string>

#include "safeform/sim/simulation.hpp"

namespace safeform::app {

/// Options of `safeform run`.
struct RunOptions {
  std::string scenario_path;              ///< scenario file
  std::optional<std::string> controller;  ///< overrides the scenario's controller
  std::string out_dir;                    ///< output folder; empty: out/<scenario name>
  std::optional<long long> steps;         ///< overrides the scenario's step limit
  std::optional<long long> seed;          ///< overrides the scenario's seed; ≥ 0 (the CLI checks)
  std::optional<long long> trace_robot;   ///< write this robot's controller internals
  std::optional<std::string> perception;  ///< overrides the scenario's perception mode
  /// moves each start by up to this much per axis [m], uniformly, drawn from the run's seed
  std::optional<double> start_jitter_m;
  /// threads the robots of a step run on (sim::SimulationSpec::threads): 0 one per hardware
  /// thread; the run is the same for any count
  std::optional<long long> threads;
  /// with lidar perception, record what every robot estimated every this many steps into
  /// estimates.csv (0: not at all)
  int estimates_every = 5;
  /// `safeform world`: every robot's controller runs in its agent process, reached over Cyclone
  /// DDS on this domain (docs/middleware.md); unset: in this process
  std::optional<int> dds_domain;
  /// `safeform world`: how long to wait for an agent to appear and for each of its answers [ms]
  int agent_timeout_ms = 30000;
  /// `safeform world`: "lockstep" (wait for every answer) or "realtime" (a step every dt of wall
  /// time; a command later than command_deadline_ms counts as lost)
  std::string clock = "lockstep";
  /// `safeform world --clock realtime`: how long after its step starts a command counts [ms];
  /// unset: half the control period
  std::optional<double> command_deadline_ms;
};

/// Writes `text` to `path`. @throws safeform::Error naming the file if it cannot be written.
void write_file(const std::filesystem::path& path, const std::string& text);

/// Creates `path` and its parents. @throws safeform::Error naming the folder on failure.
void create_folder(const std::filesystem::path& path);

/// Runs a scenario, prints the Table I summary and writes its run folder (run_folder_files, and
/// trace_robot<N>.jsonl with a trace robot).
/// @returns the process exit code (0).
/// @throws safeform::Error for invalid input (unreadable or invalid scenario, unknown controller).
int run_scenario(const RunOptions& options);

/// Checks a scenario file without running it; prints what it holds. @returns 0.
/// @throws safeform::Error naming the file, line and field of the first problem.
int validate_scenario(const std::string& path);

}  // namespace safeform::app
