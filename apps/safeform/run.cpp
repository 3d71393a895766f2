#include "run.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <thread>

#include "dds_link.hpp"
#include "remote_controller.hpp"
#include "run_folder.hpp"
#include "safeform/core/error.hpp"
#include "safeform/core/parallel.hpp"
#include "safeform/core/random.hpp"
#include "safeform/metrics/metrics.hpp"
#include "safeform/scenario/scenario.hpp"
#include "staged_folder.hpp"

namespace safeform::app {

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw Error(fmt::format("{}: cannot write", path.string()));
}

void create_folder(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) {
    throw Error(
        fmt::format("{}: cannot create the output folder: {}", path.string(), ec.message()));
  }
}

namespace {

/// The largest --start-jitter: far beyond any arena, short of positions that lose precision [m].
constexpr double kMaxStartJitterM = 1000.0;

/// Random stream of --start-jitter (apart from the simulator's streams of the same seed).
constexpr std::uint64_t kStartJitterStream = 0x6A6974;

// One JSON object per step: time, mode, status, the controller's named values, its QP rows, the
// obstacles it was given and the path it follows.
// Non-finite values (an empty level's +∞) are written as null.
std::string trace_jsonl(const sim::RunRecord& record, int robot) {
  const auto number = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  const auto points = [](const std::vector<Vec2>& points_m) {
    nlohmann::ordered_json array = nlohmann::ordered_json::array();
    for (const Vec2& p : points_m) array.push_back({p.x(), p.y()});
    return array;
  };
  std::string out;
  for (std::size_t k = 0; k < record.trace.size(); ++k) {
    const sim::RobotSample& sample = record.samples[k][static_cast<std::size_t>(robot)];
    nlohmann::ordered_json line;
    line["t_s"] = record.time_s[k];
    line["mode"] = sample.mode;
    line["status"] = control::to_string(sample.status);
    line["u_mps"] = {sample.command_mps.x(), sample.command_mps.y()};
    nlohmann::ordered_json values = nlohmann::ordered_json::object();
    for (const auto& [name, value] : record.trace[k].values) values[name] = number(value);
    line["values"] = values;
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (const control::TracedRow& row : record.trace[k].rows) {
      rows.push_back({{"row", row.label},
                      {"h", number(row.h)},
                      {"gate", row.gate},
                      {"multiplier", row.multiplier},
                      {"active", row.multiplier > 0.0}});
    }
    line["rows"] = rows;
    nlohmann::ordered_json obstacles = nlohmann::ordered_json::array();
    for (const control::ObstacleEstimate& o : record.trace[k].obstacles) {
      obstacles.push_back(
          {{"vertices_m", points(o.polygon.vertices())},
           {"velocity_mps", {o.velocity_mps.x(), o.velocity_mps.y()}},
           {"acceleration_mps2", {o.acceleration_mps2.x(), o.acceleration_mps2.y()}},
           {"margin_m", o.margin_m},
           {"confidence", o.confidence}});
    }
    line["obstacles"] = obstacles;
    line["path_m"] = points(record.trace[k].path_m);
    out += line.dump();
    out += '\n';
  }
  return out;
}

// metrics.json with a "middleware" object: the clock, the round trips' latency (p50, p99, max,
// over every answer of every agent), the late commands, the lost and rejoined agents, and the
// samples and bytes of the answered sensings and their answers as DDS carried them.
std::string with_middleware(const std::string& metrics_json, const std::string& clock,
                            const std::vector<RemoteController*>& agents, int lost_agents) {
  std::vector<double> round_trips;
  long late = 0;
  long rejoins = 0;
  WireCount sensing;
  WireCount step;
  WireCount message;
  long missing = 0;
  for (const RemoteController* agent : agents) {
    if (agent == nullptr) continue;
    const AgentTraffic& t = agent->traffic();
    round_trips.insert(round_trips.end(), t.round_trip_ms.begin(), t.round_trip_ms.end());
    late += t.late_commands;
    rejoins += t.rejoins;
    missing += t.messages_missing;
    sensing.merge(t.sensing);
    step.merge(t.step);
    message.merge(t.message);
  }
  const auto wire = [](const WireCount& c) {
    return nlohmann::ordered_json{
        {"samples", c.samples}, {"bytes", c.bytes}, {"max_bytes", c.max_bytes}};
  };
  std::sort(round_trips.begin(), round_trips.end());
  const auto quantile = [&](double q) {
    if (round_trips.empty()) return nlohmann::ordered_json();
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(round_trips.size())));
    return nlohmann::ordered_json(
        round_trips[std::min(round_trips.size() - 1, k == 0 ? 0 : k - 1)]);
  };
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(metrics_json);
  j["middleware"] = {
      {"transport", "cyclonedds"},
      {"clock", clock},
      {"answers", round_trips.size()},
      {"round_trip_ms", {{"p50", quantile(0.5)}, {"p99", quantile(0.99)}, {"max", quantile(1.0)}}},
      {"late_commands", late},
      {"lost_agents", lost_agents},
      {"rejoined_agents", rejoins},
      {"wire",
       {{"sensing", wire(sensing)},
        {"step", wire(step)},
        {"message", wire(message)},
        {"messages_missing", missing}}}};
  return j.dump(2) + "\n";
}

void print_summary(const metrics::RunMetrics& m) {
  const std::string time_to_goal =
      m.failed() ? "Fail" : (m.time_to_goal_s ? fmt::format("{:.1f}", *m.time_to_goal_s) : "NR");
  const auto distance = [](double d) {
    return std::isfinite(d) ? fmt::format("{:.3f}", d) : std::string("-");
  };
  fmt::print("{} / {}: {} robots, {} obstacles, {} steps of {} s ({} perception)\n", m.scenario,
             m.controller, m.robots, m.obstacles, m.steps, m.dt_s, m.perception);
  fmt::print("{:>18} {:>16} {:>14} {:>11} {:>11} {:>15} {:>15}\n", "Time-to-goal (s)",
             "Final form. (m)", "Avg form. (m)", "Min d_ro", "Min d_rr", "Avg solve (ms)",
             "Max solve (ms)");
  fmt::print("{:>18} {:>16.3f} {:>14.3f} {:>11} {:>11} {:>15.4f} {:>15.4f}\n", time_to_goal,
             m.final_formation_error_m, m.avg_formation_error_m,
             distance(m.min_robot_obstacle_distance_m), distance(m.min_robot_robot_distance_m),
             m.avg_solve_time_ms, m.max_solve_time_ms);
  fmt::print("collisions {}, qp_fallbacks {}, stop {}\n", m.collisions, m.qp_fallbacks,
             m.stop_reason);
  fmt::print("perception (scan and estimation) per robot-step: avg {:.4f} ms, max {:.3f} ms\n",
             m.avg_perception_time_ms, m.max_perception_time_ms);
}

}  // namespace

int run_scenario(const RunOptions& options) {
  scenario::Scenario s = scenario::load_scenario(options.scenario_path);
  scenario::apply_overrides(s,
                            {.controller = options.controller,
                             .perception = options.perception,
                             .seed = options.seed,
                             .steps = options.steps,
                             .threads = options.threads},
                            "--");
  if (options.start_jitter_m) {
    if (!(*options.start_jitter_m >= 0.0) || !(*options.start_jitter_m <= kMaxStartJitterM)) {
      throw Error(fmt::format("--start-jitter must be a distance in [0, {}] m (got {})",
                              kMaxStartJitterM, *options.start_jitter_m));
    }
    Rng rng = Rng::derive(s.simulation.seed, kStartJitterStream);
    for (Pose2& start : s.simulation.starts) {
      const double jitter = *options.start_jitter_m;
      start.position_m += Vec2(rng.uniform(-jitter, jitter), rng.uniform(-jitter, jitter));
    }
    if (const std::optional<scenario::StartProblem> problem =
            scenario::find_start_problem(s.simulation)) {
      throw Error(fmt::format("{}: --start-jitter {} m (seed {}): {}", options.scenario_path,
                              *options.start_jitter_m, s.simulation.seed, problem->message));
    }
  }
  if (options.trace_robot) {
    const auto robots = static_cast<long long>(s.simulation.starts.size());
    if (*options.trace_robot < 0 || *options.trace_robot >= robots) {
      throw Error(fmt::format("--trace {}: no such robot (the scenario has robots 0..{})",
                              *options.trace_robot, robots - 1));
    }
    s.simulation.trace_robot = static_cast<int>(*options.trace_robot);
  }
  s.simulation.validate();
  sim::ControllerFactory make = scenario::controller_factory(s);
  std::unique_ptr<DdsParticipant> participant;
  // safeform world: each robot's remote controller, to halt the robots whose agents are lost.
  std::vector<RemoteController*> remotes(static_cast<std::size_t>(s.simulation.team.size()));
  RealtimeClock clock;
  const bool realtime = options.clock == "realtime";
  if (options.clock != "lockstep" && !realtime) {
    throw Error(fmt::format("--clock must be lockstep or realtime (got '{}')", options.clock));
  }
  if (options.dds_domain) {
    if (options.trace_robot) {
      throw Error(
          "--trace is not available with safeform world: the controllers run in the agents");
    }
    participant =
        std::make_unique<DdsParticipant>(*options.dds_domain, s.simulation.team.size() + 1);
    const std::chrono::milliseconds timeout(options.agent_timeout_ms);
    if (realtime) {
      clock.dt_s = s.simulation.dt_s;
      const double deadline_ms = options.command_deadline_ms.value_or(500.0 * s.simulation.dt_s);
      if (!(deadline_ms > 0.0) || !(deadline_ms <= 1e3 * s.simulation.dt_s)) {
        throw Error(
            fmt::format("--command-deadline must be in (0, {}] ms, within the control "
                        "period (got {})",
                        1e3 * s.simulation.dt_s, deadline_ms));
      }
      clock.deadline = std::chrono::microseconds(std::llround(1e3 * deadline_ms));
    }
    // Every robot's round trip at once (the run is the same for any thread count): an agent
    // waits for its teammates' messages of the step, which they send on their own sensings.
    s.simulation.threads = s.simulation.team.size();
    const RealtimeClock* paced = realtime ? &clock : nullptr;
    make = [&participant, &remotes, timeout, paced, local = std::move(make)](
               int robot, const control::TeamSpec& team) {
      auto link = std::make_unique<RobotLink>(*participant, robot, RobotLink::Side::World);
      if (!link->wait_for_peer(timeout)) {
        throw Error(
            fmt::format("robot {}'s agent did not appear within {} ms (safeform agent "
                        "SCENARIO --robot {} --domain D, or safeform launch)",
                        robot, timeout.count(), robot));
      }
      auto remote =
          std::make_unique<RemoteController>(std::move(link), local(robot, team), timeout, paced);
      remotes[static_cast<std::size_t>(robot)] = remote.get();
      return remote;
    };
  }
  // Claimed before the run, so that a second run on the same folder fails before it starts.
  StagedFolder out(options.out_dir.empty() ? std::filesystem::path("out") / s.simulation.name
                                           : std::filesystem::path(options.out_dir));
  const bool terminal = isatty(fileno(stderr)) != 0;
  const auto start = std::chrono::steady_clock::now();
  const auto progress = [&](int done, int total) {
    if (!terminal || done % 50 != 0) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed > 1.0) fmt::print(stderr, "\rstep {}/{} ({:.1f} s)", done, total, elapsed);
  };
  EstimateRecorder estimates(
      s.simulation.team.size(), s.simulation.steps,
      s.simulation.perception == sim::Perception::Lidar ? options.estimates_every : 0,
      s.simulation.dt_s);
  sim::Simulation simulation(s.simulation, make);
  if (sim::StepObserver observer = estimates.observer()) simulation.set_observer(observer);
  int lost_agents = 0;
  std::vector<std::uint8_t> halted(remotes.size(), 0);
  std::vector<int> rejoins_seen(remotes.size(), 0);
  clock.start = std::chrono::steady_clock::now();
  for (bool more = true; more;) {
    if (realtime) std::this_thread::sleep_until(clock.step_start(simulation.steps_done()));
    more = simulation.step();
    progress(simulation.steps_done(), s.simulation.steps);
    const int next = simulation.steps_done();
    for (std::size_t i = 0; i < remotes.size(); ++i) {
      if (remotes[i] == nullptr) continue;
      if (halted[i] != 0 && remotes[i]->rejoin(next) && simulation.resume(static_cast<int>(i))) {
        fmt::print("robot {}'s agent rejoined at step {} (t = {:.1f} s): the robot runs again\n", i,
                   next, next * s.simulation.dt_s);
        std::fflush(stdout);
        halted[i] = 0;
      } else if (halted[i] == 0 && remotes[i]->lost()) {
        fmt::print(
            "robot {}'s agent was lost at step {} (t = {:.1f} s): the robot is halted until an "
            "agent says hello\n",
            i, remotes[i]->lost_at_step(), remotes[i]->lost_at_step() * s.simulation.dt_s);
        simulation.halt(static_cast<int>(i));
        halted[i] = 1;
        std::fflush(stdout);
        ++lost_agents;
      } else if (remotes[i]->traffic().rejoins > rejoins_seen[i]) {
        fmt::print(
            "robot {}'s agent was restarted at step {} (t = {:.1f} s): the new agent answered it, "
            "the robot did not stop\n",
            i, next - 1, (next - 1) * s.simulation.dt_s);
        std::fflush(stdout);
      }
      rejoins_seen[i] = remotes[i]->traffic().rejoins;
    }
  }
  const sim::RunRecord record = simulation.take_record();
  if (terminal) fmt::print(stderr, "\r\033[K");
  RunFolderFiles files =
      run_folder_files(s, record, s.simulation.threads,
                       s.simulation.perception == sim::Perception::Lidar ? &estimates : nullptr);
  const metrics::RunMetrics& m = files.metrics;
  if (options.dds_domain) {
    for (auto& [name, text] : files.files) {
      if (name == "metrics.json") text = with_middleware(text, options.clock, remotes, lost_agents);
    }
  }

  std::vector<std::string> written;
  if (options.trace_robot) {
    written.push_back(fmt::format("trace_robot{}.jsonl", *options.trace_robot));
    out.write(written.back(), trace_jsonl(record, static_cast<int>(*options.trace_robot)));
  }
  for (const auto& [name, text] : files.files) {
    out.write(name, text);
    written.push_back(name);
  }
  out.commit();
  print_summary(m);
  fmt::print("wrote {} to {}\n", fmt::join(written, ", "), out.folder().string());
  return 0;
}

int validate_scenario(const std::string& path) {
  const scenario::Scenario s = scenario::load_scenario(path);
  scenario::check_runnable(s);
  fmt::print("{}: valid: scenario '{}', {} robots, {} obstacles, {} steps of {} s, controller {}\n",
             path, s.simulation.name, s.simulation.team.size(), s.simulation.obstacles.size(),
             s.simulation.steps, s.simulation.dt_s, s.controller);
  return 0;
}

}  // namespace safeform::app
