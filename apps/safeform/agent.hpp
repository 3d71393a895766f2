#pragma once
/// @file
/// `safeform agent` and `safeform launch`: one robot's controller as its own process, and a run
/// of the world and one agent per robot over Cyclone DDS (docs/middleware.md).

#include <optional>
#include <string>

namespace safeform::app {

/// Options of `safeform agent`.
struct AgentOptions {
  std::string scenario_path;              ///< the scenario the world runs
  int robot = 0;                          ///< which robot this agent is
  int domain = 0;                         ///< DDS domain id, 0..230
  std::optional<std::string> controller;  ///< overrides the scenario's controller
  int timeout_ms = 30000;                 ///< how long to wait for the world and each sensing [ms]
  /// fault injection: the process kills itself (SIGKILL, a crash) on receiving this step
  std::optional<int> crash_at_step;
};

/// Runs robot `robot`'s controller on the sensing the world publishes, step by step, until the
/// world says the run is over. @returns 0.
/// @throws safeform::Error for a bad scenario or robot, or a world that does not appear or falls
///         silent for `timeout_ms`.
int run_agent(const AgentOptions& options);

/// Options of `safeform launch`.
struct LaunchOptions {
  std::string scenario_path;                  ///< scenario file
  std::string out_dir;                        ///< the world's run folder (default out/<name>)
  std::optional<int> domain;                  ///< DDS domain id; default: one from the process id
  std::optional<std::string> controller;      ///< overrides the scenario's controller
  std::optional<std::string> perception;      ///< overrides the scenario's perception
  std::optional<long long> steps;             ///< overrides the scenario's step limit
  std::optional<long long> seed;              ///< overrides the scenario's seed
  int timeout_ms = 30000;                     ///< the world's and agents' wait limit [ms]
  std::string clock = "lockstep";             ///< the world's --clock
  std::optional<double> command_deadline_ms;  ///< the world's --command-deadline [ms]
  /// start an agent again, up to kMaxRespawns times per robot, when it ends with an error or a
  /// signal while the world runs (it rejoins the run)
  bool respawn = false;
  /// fault injection, "ROBOT:STEP": that robot's first agent gets --crash-at-step STEP
  std::optional<std::string> crash_agent;
};

/// How many times `launch --respawn` starts one robot's agent again.
inline constexpr int kMaxRespawns = 3;

/// Starts `safeform world` and one `safeform agent` per robot on one domain, forwards their
/// output line by line with a "[world]" or "[robot I]" prefix, stops them all on Ctrl-C (or
/// SIGTERM) or when an agent fails (unless `respawn` starts it again), and waits for them. @returns
/// the world's exit status (130 after Ctrl-C, the failed agent's where one failed first).
/// @throws safeform::Error for a bad scenario or when a process cannot be started.
int run_launch(const LaunchOptions& options);

}  // namespace safeform::app
