// The safeform command-line tool.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "agent.hpp"
#include "campaign.hpp"
#include "demo.hpp"
#include "python_tools.hpp"
#include "run.hpp"
#include "safeform/core/error.hpp"
#include "table1.hpp"
#include "tree.hpp"

namespace {

/// A seed option's text: a decimal integer in [0, 2^63 − 1], as the scenario files' `seed`, checked
/// before CLI11 converts it (which would clamp a larger one).
const CLI::Validator seed_range(
    [](const std::string& text) -> std::string {
      long long value = 0;
      const char* end = text.data() + text.size();
      const auto [at, error] = std::from_chars(text.data(), end, value);
      if (error != std::errc() || at != end || value < 0) {
        return fmt::format("a seed is an integer in [0, {}], not '{}'",
                           std::numeric_limits<long long>::max(), text);
      }
      return {};
    },
    "SEED");

int run_cli(int argc, char** argv) {
  CLI::App app{"safeform: safe multi-robot formation control"};
  app.set_version_flag("--version", "safeform 0.1.0");
  app.require_subcommand(1);

  safeform::app::DemoOptions demo;
  CLI::App* demo_cmd = app.add_subcommand("demo", "Run the geometry and QP kernels on one robot");
  demo_cmd->add_option("--position", demo.position_m, "Robot position x y [m]")
      ->capture_default_str();
  demo_cmd->add_option("--goal", demo.goal_m, "Goal position x y [m]")->capture_default_str();
  demo_cmd->add_option("--max-speed", demo.max_speed_mps, "Speed bound |u|inf [m/s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  demo_cmd->add_option("--gamma", demo.gamma_per_s, "CBF class-K gain [1/s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  demo_cmd->add_option("--safety-margin", demo.safety_margin_m, "Obstacle clearance [m]")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();

  safeform::app::RunOptions run;
  CLI::App* run_cmd = app.add_subcommand("run", "Run a scenario and write its metrics");
  run_cmd->add_option("scenario", run.scenario_path, "Scenario file (YAML)")->required();
  run_cmd->add_option("--controller", run.controller, "Controller name (overrides the file)");
  run_cmd->add_option("--out", run.out_dir, "Output folder (default out/<scenario name>)");
  run_cmd->add_option("--steps", run.steps, "Step limit (overrides the file)");
  run_cmd->add_option("--seed", run.seed, "Seed (overrides the file)")->check(seed_range);
  run_cmd->add_option("--perception", run.perception,
                      "Perception mode, oracle or lidar (overrides the file)");
  run_cmd->add_option("--start-jitter", run.start_jitter_m,
                      "Move each start by a uniform draw of up to this many metres per axis, "
                      "from the run's seed (robustness sweeps)");
  run_cmd->add_option("--threads", run.threads,
                      "Threads the robots of each step run on, 0: one per core (default 1; the "
                      "run is the same for any count)");
  run_cmd
      ->add_option("--estimates-every", run.estimates_every,
                   "With lidar, record every robot's obstacle estimates into estimates.csv every "
                   "this many steps (0: not at all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  run_cmd->add_option("--trace", run.trace_robot,
                      "Write this robot's per-step controller internals to trace_robot<N>.jsonl");

  safeform::app::RunOptions world;
  int world_domain = 0;
  CLI::App* world_cmd = app.add_subcommand(
      "world",
      "Run a scenario's world with each robot's controller in its own agent process "
      "(Cyclone DDS, lockstep; docs/middleware.md)");
  world_cmd->add_option("scenario", world.scenario_path, "Scenario file (YAML)")->required();
  world_cmd->add_option("--domain", world_domain, "DDS domain id, 0..230")->required();
  world_cmd->add_option("--controller", world.controller, "Controller name (overrides the file)");
  world_cmd->add_option("--out", world.out_dir, "Output folder (default out/<scenario name>)");
  world_cmd->add_option("--steps", world.steps, "Step limit (overrides the file)");
  world_cmd->add_option("--seed", world.seed, "Seed (overrides the file)")->check(seed_range);
  world_cmd->add_option("--perception", world.perception,
                        "Perception mode, oracle or lidar (overrides the file)");
  world_cmd
      ->add_option("--clock", world.clock,
                   "lockstep: wait for every robot's answer; realtime: a step every dt of wall "
                   "time, a late command counts as lost")
      ->capture_default_str();
  world_cmd->add_option("--command-deadline", world.command_deadline_ms,
                        "With --clock realtime: how long after its step starts a command counts "
                        "[ms] (default half the control period)");
  world_cmd
      ->add_option("--agent-timeout", world.agent_timeout_ms,
                   "How long to wait for an agent to appear and for each answer [ms]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();

  safeform::app::AgentOptions agent;
  CLI::App* agent_cmd = app.add_subcommand(
      "agent", "One robot's controller as its own process, stepped by safeform world over DDS");
  agent_cmd->add_option("scenario", agent.scenario_path, "Scenario file (YAML)")->required();
  agent_cmd->add_option("--robot", agent.robot, "Which robot, 0..N-1")->required();
  agent_cmd->add_option("--domain", agent.domain, "DDS domain id, 0..230")->required();
  agent_cmd->add_option("--controller", agent.controller, "Controller name (overrides the file)");
  agent_cmd->add_option("--crash-at-step", agent.crash_at_step,
                        "Fault injection: kill this process (SIGKILL) on receiving this step");
  agent_cmd
      ->add_option("--timeout", agent.timeout_ms,
                   "How long to wait for the world and for each sensing [ms]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();

  safeform::app::LaunchOptions launch;
  CLI::App* launch_cmd = app.add_subcommand(
      "launch",
      "Start safeform world and one safeform agent per robot, supervise them, forward "
      "their output");
  launch_cmd->add_option("scenario", launch.scenario_path, "Scenario file (YAML)")->required();
  launch_cmd->add_option("--out", launch.out_dir, "The world's output folder");
  launch_cmd->add_option("--domain", launch.domain,
                         "DDS domain id, 0..230 (default: one from the process id)");
  launch_cmd->add_option("--controller", launch.controller, "Controller name (overrides the file)");
  launch_cmd->add_option("--perception", launch.perception,
                         "Perception mode, oracle or lidar (overrides the file)");
  launch_cmd->add_option("--steps", launch.steps, "Step limit (overrides the file)");
  launch_cmd->add_option("--seed", launch.seed, "Seed (overrides the file)")->check(seed_range);
  launch_cmd->add_option("--clock", launch.clock, "lockstep (default) or realtime: see world")
      ->capture_default_str();
  launch_cmd->add_option("--command-deadline", launch.command_deadline_ms,
                         "With --clock realtime: see world [ms]");
  launch_cmd->add_flag("--respawn", launch.respawn,
                       "Start an agent again (at most 3 times per robot) when it ends with an "
                       "error or a signal while the world runs; it rejoins the run");
  launch_cmd->add_option("--crash-agent", launch.crash_agent,
                         "Fault injection, ROBOT:STEP: that robot's first agent kills itself "
                         "(SIGKILL) on receiving that step (agent --crash-at-step)");
  launch_cmd
      ->add_option("--timeout", launch.timeout_ms,
                   "How long the world and the agents wait for each other [ms]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();

  safeform::app::Table1Options table1;
  CLI::App* table1_cmd =
      app.add_subcommand("table1", "Regenerate the paper's Table I: 5 scenarios x 4 controllers");
  table1_cmd->add_option("--out", table1.out_dir, "Output folder (default out/table1)");
  table1_cmd->add_option("--jobs", table1.jobs, "Parallel runs (default: one per hardware thread)");
  table1_cmd
      ->add_option("--controllers", table1.controllers,
                   "Controllers to run, comma-separated (default: all four)")
      ->delimiter(',');
  table1_cmd->add_option("--perception", table1.perception,
                         "Perception mode, oracle or lidar (default: as each file sets it, lidar)");
  table1_cmd->add_option("--scenarios", table1.scenario_dir,
                         "Folder with the table1_*.yaml files (default scenarios)");
  table1_cmd->add_flag("--plots", table1.plots,
                       "Add each run's figures and a comparison figure per scenario (safeform "
                       "plot)");

  safeform::app::CampaignCliOptions campaign;
  CLI::App* campaign_cmd = app.add_subcommand(
      "campaign", "Generate scenes of every class, run them in parallel, store results in SQLite");
  campaign_cmd->add_option("--runs", campaign.runs, "Scenes, dealt round-robin over the classes")
      ->capture_default_str();
  campaign_cmd->add_option("--seed", campaign.seed, "First seed of every class")
      ->check(seed_range)
      ->capture_default_str();
  campaign_cmd
      ->add_option("--classes", campaign.classes, "Scene classes, comma-separated (default: all)")
      ->delimiter(',');
  campaign_cmd
      ->add_option("--controllers", campaign.controllers,
                   "Controllers, comma-separated (default: composed)")
      ->delimiter(',');
  campaign_cmd->add_option("--perception", campaign.perception,
                           "Perception mode, oracle or lidar (default: the scenes', lidar)");
  campaign_cmd->add_option("--jobs", campaign.jobs,
                           "Parallel runs (default: one per hardware thread)");
  campaign_cmd->add_option("--out", campaign.out_dir, "Output folder")->capture_default_str();
  campaign_cmd->add_flag("--fail-on-contact", campaign.fail_on_contact,
                         "Exit 1 on any contact (or error) but with movers faster than the "
                         "robots (for CI)");
  campaign_cmd->add_option("--shard", campaign.shard,
                           "Run only the K-th of N disjoint slices of the scenes, K/N (for job "
                           "arrays; join them with 'campaign merge')");
  safeform::app::CampaignMergeOptions merge;
  CLI::App* merge_cmd = campaign_cmd->add_subcommand(
      "merge", "Join campaign folders (the shards of one campaign) into one");
  merge_cmd->add_option("folders", merge.inputs, "Campaign folders")->required();
  merge_cmd->add_option("--out", merge.out_dir, "Merged folder")->capture_default_str();
  merge_cmd->add_flag("--fail-on-contact", merge.fail_on_contact,
                      "Exit 1 on any contact (or error) but with movers faster than the robots");

  std::string plot_dir;
  std::string plot_out;
  std::string plot_formats;
  CLI::App* plot_cmd = app.add_subcommand(
      "plot", "The paper's figures (paths, distances, timing, modes) of a run folder, matplotlib");
  plot_cmd->add_option("run_dir", plot_dir, "Run folder (safeform run --out, or a table1 run)")
      ->required();
  plot_cmd->add_option("--out", plot_out, "Folder for the figures (default: the run folder)");
  plot_cmd->add_option("--formats", plot_formats, "Comma-separated file formats (default png,svg)");

  std::string replay_dir;
  std::string replay_out;
  CLI::App* replay_cmd = app.add_subcommand(
      "replay", "A self-contained replay.html that plays a run folder back in the browser");
  replay_cmd->add_option("run_dir", replay_dir, "Run folder (safeform run --out, or a table1 run)")
      ->required();
  replay_cmd->add_option("--out", replay_out, "Page to write (default RUN_DIR/replay.html)");

  std::string validate_path;
  CLI::App* validate_cmd =
      app.add_subcommand("validate", "Check a scenario file without running it");
  validate_cmd->add_option("scenario", validate_path, "Scenario file (YAML)")->required();

  std::string tree_path;
  bool tree_models = false;
  CLI::App* tree_cmd = app.add_subcommand(
      "tree", "Check a behavior-tree file (default: the built-in trees/formation.xml)");
  tree_cmd->add_option("file", tree_path, "Behavior-tree XML (BehaviorTree.CPP v4 format)");
  tree_cmd->add_flag("--models", tree_models,
                     "Print the TreeNodesModel of every composed-controller node (for Groot2)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every malformed option or argument is an invalid input.
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (demo_cmd->parsed()) return safeform::app::run_demo(demo);
  if (run_cmd->parsed()) return safeform::app::run_scenario(run);
  if (world_cmd->parsed()) {
    world.dds_domain = world_domain;
    return safeform::app::run_scenario(world);
  }
  if (agent_cmd->parsed()) return safeform::app::run_agent(agent);
  if (launch_cmd->parsed()) return safeform::app::run_launch(launch);
  if (table1_cmd->parsed()) return safeform::app::run_table1(table1);
  if (merge_cmd->parsed()) return safeform::app::merge_campaigns_cli(merge);
  if (campaign_cmd->parsed()) return safeform::app::run_campaign_cli(campaign);
  if (validate_cmd->parsed()) return safeform::app::validate_scenario(validate_path);
  if (plot_cmd->parsed()) {
    std::vector<std::string> args{plot_dir};
    if (!plot_out.empty()) args.insert(args.end(), {"--out", plot_out});
    if (!plot_formats.empty()) args.insert(args.end(), {"--formats", plot_formats});
    return safeform::app::run_python_tool("plot", args);
  }
  if (replay_cmd->parsed()) {
    std::vector<std::string> args{replay_dir};
    if (!replay_out.empty()) args.insert(args.end(), {"--out", replay_out});
    return safeform::app::run_python_tool("replay", args);
  }
  if (tree_cmd->parsed()) {
    return tree_models ? safeform::app::print_tree_models() : safeform::app::check_tree(tree_path);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_cli(argc, argv);
  } catch (const safeform::Error& error) {
    fmt::print(stderr, "safeform: error: {}\n", error.what());
    return 2;
  } catch (const std::exception& error) {
    fmt::print(stderr, "safeform: internal error: {}\n", error.what());
    return 3;
  }
}
