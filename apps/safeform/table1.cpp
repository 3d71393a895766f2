#include "table1.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <optional>
#include <system_error>

#include "python_tools.hpp"
#include "run.hpp"
#include "run_folder.hpp"
#include "safeform/core/error.hpp"
#include "safeform/core/parallel.hpp"
#include "safeform/metrics/metrics.hpp"
#include "safeform/scenario/scenario.hpp"

namespace safeform::app {
namespace {

/// One row of the paper's Table I: time-to-goal, final and average formation error, min d_ro,
/// min d_rr, average and max solve time. No time means "Fail" (every cell a dash); a time of
/// −1 means "NR".
struct PaperRow {
  std::optional<double> time_to_goal_s;
  std::array<double, 6> values;
};

struct TableScenario {
  const char* file;   // scenarios/<file>.yaml
  const char* label;  // the paper's row label
};

constexpr std::array<TableScenario, 5> kScenarios{{{"table1_o2_n4", "O=2, N=4"},
                                                   {"table1_o4_n4", "O=4, N=4"},
                                                   {"table1_o6_n4", "O=6, N=4"},
                                                   {"table1_o2_n8", "O=2, N=8"},
                                                   {"table1_o2_n20", "O=2, N=20"}}};

/// The paper's order of the controllers within a scenario, with its names.
constexpr std::array<std::pair<const char*, const char*>, 4> kControllers{{
    {"distributed_mpc", "Dist. MPC [18]"},
    {"distributed_cbf", "Dist. CBF [8]"},
    {"composed", "CBF-CLF-QP [ours]"},
    {"rigid_elastic", "Rigid/Elastic CBF-QP [4]"},
}};

constexpr double kNotReached = -1.0;

/// With lidar, each run records its robots' estimates every this many steps (estimates.csv).
constexpr int kEstimatesEverySteps = 5;

/// Table I of the paper, [scenario][controller] in the orders above.
PaperRow paper_row(std::size_t scenario, std::size_t controller) {
  static const std::array<std::array<PaperRow, 4>, 5> paper{{
      {{{62.2, {0, 0.269, 0, 0.036, 440.6, 772.7}},
        {62.0, {0.004, 0.191, -0.116, 0.118, 35.0, 73.8}},
        {57.0, {0.153, 0.464, 0, 0.076, 51.5, 181.5}},
        {45.1, {0.006, 0.491, -0.173, 0.152, 57.0, 103.7}}}},
      {{{56.5, {0, 0.227, 0, 0.009, 480.4, 1094.7}},
        {kNotReached, {0.971, 0.506, -0.116, 0.094, 35.8, 69.9}},
        {75.0, {0.150, 1.226, 0, 0.008, 56.0, 162.0}},
        {87.6, {0.061, 0.505, -0.194, 0.200, 60.4, 97.9}}}},
      {{{54.4, {0.001, 0.220, 0, 0.036, 562.4, 1109.9}},
        {kNotReached, {2.766, 1.753, -0.182, 0.100, 41.0, 75.8}},
        {71.3, {0.149, 0.476, 0, 0.179, 59.2, 193.8}},
        {std::nullopt, {}}}},
      {{{82.5, {0, 0.252, 0, 0.004, 1581.3, 277810.0}},
        {kNotReached, {3.910, 1.815, -0.256, 0.031, 87.7, 139.6}},
        {94.6, {0.191, 0.862, 0.011, 0.010, 119.7, 301.1}},
        {std::nullopt, {}}}},
      {{{79.6, {0, 0.399, 0, 0.001, 7411.5, 9569.7}},
        {kNotReached, {5.120, 2.231, -0.277, 0.002, 346.7, 518.4}},
        {98.0, {1.721, 1.941, 0, 0, 538.7, 770.2}},
        {std::nullopt, {}}}},
  }};
  return paper.at(scenario).at(controller);
}

struct Job {
  std::size_t scenario;
  std::size_t controller;  // index into kControllers
};

/// The seven cells of one row, as text: ours, or the paper's with `paper`.
std::array<std::string, 7> cells(const metrics::RunMetrics& m) {
  std::array<std::string, 7> out;
  if (m.failed()) {
    out.fill("–");
    out[0] = "Fail";
    return out;
  }
  out[0] = m.time_to_goal_s ? fmt::format("{:.1f}", *m.time_to_goal_s) : "NR";
  const auto distance = [](double d) {
    return std::isfinite(d) ? fmt::format("{:.3f}", d) : std::string("–");
  };
  out[1] = fmt::format("{:.3f}", m.final_formation_error_m);
  out[2] = fmt::format("{:.3f}", m.avg_formation_error_m);
  out[3] = distance(m.min_robot_obstacle_distance_m);
  out[4] = distance(m.min_robot_robot_distance_m);
  out[5] = fmt::format("{:.4f}", m.avg_solve_time_ms);
  out[6] = fmt::format("{:.3f}", m.max_solve_time_ms);
  return out;
}

std::array<std::string, 7> paper_cells(const PaperRow& row) {
  std::array<std::string, 7> out;
  if (!row.time_to_goal_s) {
    out.fill("–");
    out[0] = "Fail";
    return out;
  }
  out[0] = *row.time_to_goal_s == kNotReached ? "NR" : fmt::format("{:.1f}", *row.time_to_goal_s);
  const std::array<int, 6> digits{3, 3, 3, 3, 1, 1};
  for (std::size_t k = 0; k < 6; ++k) out[k + 1] = fmt::format("{:.{}f}", row.values[k], digits[k]);
  return out;
}

}  // namespace

int run_table1(const Table1Options& options) {
  // Controllers, in the paper's order.
  std::vector<std::size_t> chosen;
  for (const std::string& name : options.controllers) {
    const auto it = std::find_if(kControllers.begin(), kControllers.end(),
                                 [&](const auto& c) { return name == c.first; });
    if (it == kControllers.end()) {
      std::vector<std::string> names;
      names.reserve(kControllers.size());
      for (const auto& c : kControllers) names.emplace_back(c.first);
      throw Error(fmt::format("--controllers: unknown controller '{}' (Table I has: {})", name,
                              fmt::join(names, ", ")));
    }
    const auto index = static_cast<std::size_t>(it - kControllers.begin());
    if (std::find(chosen.begin(), chosen.end(), index) == chosen.end()) chosen.push_back(index);
  }
  if (chosen.empty()) chosen = {0, 1, 2, 3};
  std::sort(chosen.begin(), chosen.end());
  if (options.jobs < 0) throw Error("--jobs must be >= 0");
  std::optional<sim::Perception> perception;
  if (!options.perception.empty()) {
    perception = scenario::perception_named(options.perception, "--perception");
  }

  // Scenarios, loaded up front so that a bad file fails before any run.
  std::vector<scenario::Scenario> scenarios;
  for (const TableScenario& s : kScenarios) {
    const std::filesystem::path path =
        std::filesystem::path(options.scenario_dir) / fmt::format("{}.yaml", s.file);
    if (std::error_code missing; !std::filesystem::exists(path, missing)) {
      throw Error(fmt::format("{}: Table I scenario file not found (--scenarios names the folder)",
                              path.string()));
    }
    scenarios.push_back(scenario::load_scenario(path));
    if (perception) scenarios.back().simulation.perception = *perception;
  }
  const std::filesystem::path out = options.out_dir;
  create_folder(out);

  std::vector<Job> jobs;
  for (std::size_t s = 0; s < kScenarios.size(); ++s) {
    for (const std::size_t c : chosen) jobs.push_back({s, c});
  }
  std::vector<metrics::RunMetrics> results(jobs.size());
  std::vector<std::string> failures(jobs.size());
  int done = 0;
  std::mutex print;
  const auto start = std::chrono::steady_clock::now();
  parallel_for(jobs.size(), options.jobs, [&](std::size_t j) {
    const Job& job = jobs[j];
    const char* controller = kControllers[job.controller].first;
    try {
      scenario::Scenario s = scenarios[job.scenario];
      s.controller = controller;
      EstimateRecorder estimates(
          s.simulation.team.size(), s.simulation.steps,
          s.simulation.perception == sim::Perception::Lidar ? kEstimatesEverySteps : 0,
          s.simulation.dt_s);
      const sim::RunRecord record = sim::run_simulation(
          s.simulation, scenario::controller_factory(s), {}, estimates.observer());
      RunFolderFiles files = run_folder_files(
          s, record, 1, s.simulation.perception == sim::Perception::Lidar ? &estimates : nullptr);
      results[j] = files.metrics;
      const std::filesystem::path dir = out / kScenarios[job.scenario].file / controller;
      create_folder(dir);
      for (const auto& [name, text] : files.files) write_file(dir / name, text);
    } catch (const std::exception& e) {
      failures[j] = e.what();
    }
    const std::lock_guard lock(print);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fmt::print(stderr, "[{:>2}/{}] {:>6.1f} s  {} / {}\n", ++done, jobs.size(), elapsed,
               kScenarios[job.scenario].file, controller);
  });
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    if (!failures[j].empty()) {
      throw Error(fmt::format("{} / {}: {}", kScenarios[jobs[j].scenario].file,
                              kControllers[jobs[j].controller].first, failures[j]));
    }
  }

  // The table: our value, then the paper's in brackets.
  std::string md =
      "| Scenario | Controller | Time-to-goal (s) | Final form. error (m) | Avg form. error (m) | "
      "Min d_ro (m) | Min d_rr (m) | Avg solve time (ms) | Max solve time (ms) | collisions | "
      "qp_fallbacks |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::string csv =
      "scenario,controller,perception,time_to_goal_s,final_formation_error_m,avg_formation_error_m,"
      "min_d_ro_m,min_d_rr_m,avg_solve_time_ms,max_solve_time_ms,collisions,qp_fallbacks,"
      "slack_steps,avg_message_bytes,reached_goal,deadlock,stop_reason,avg_perception_time_ms,"
      "max_perception_time_ms,paper_time_to_goal_s,"
      "paper_final_formation_error_m,paper_avg_formation_error_m,paper_min_d_ro_m,paper_min_d_rr_m,"
      "paper_avg_solve_time_ms,paper_max_solve_time_ms\n";
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    const metrics::RunMetrics& m = results[j];
    const std::array<std::string, 7> ours = cells(m);
    const std::array<std::string, 7> paper =
        paper_cells(paper_row(jobs[j].scenario, jobs[j].controller));
    std::string row = fmt::format("| {} | {} |", kScenarios[jobs[j].scenario].label,
                                  kControllers[jobs[j].controller].second);
    for (std::size_t k = 0; k < 7; ++k) row += fmt::format(" {} ({}) |", ours[k], paper[k]);
    md += row + fmt::format(" {} | {} |\n", m.collisions, m.qp_fallbacks);
    const auto number = [](double v) { return std::isfinite(v) ? fmt::format("{}", v) : ""; };
    csv += fmt::format(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        kScenarios[jobs[j].scenario].file, m.controller, m.perception,
        m.failed() ? "fail" : (m.time_to_goal_s ? number(*m.time_to_goal_s) : "NR"),
        m.final_formation_error_m, m.avg_formation_error_m, number(m.min_robot_obstacle_distance_m),
        number(m.min_robot_robot_distance_m), m.avg_solve_time_ms, m.max_solve_time_ms,
        m.collisions, m.qp_fallbacks, m.slack_steps, m.avg_message_bytes, m.reached_goal,
        m.deadlock, m.stop_reason, m.avg_perception_time_ms, m.max_perception_time_ms);
    for (const std::string& p : paper) csv += "," + (p == "–" ? std::string() : p);
    csv += "\n";
  }
  const std::string header = fmt::format(
      "Table I, regenerated by `safeform table1` ({} perception). Each cell: ours (the paper's). "
      "Solve times are per robot per step.\n\n",
      results.empty() ? "" : results.front().perception);
  write_file(out / "table1.md", header + md);
  write_file(out / "table1.csv", csv);
  fmt::print("{}{}", header, md);
  fmt::print("wrote table1.md, table1.csv and {} runs to {}\n", jobs.size(), out.string());
  if (options.plots) return run_python_tool("plot", {"--table1", out.string()});
  return 0;
}

}  // namespace safeform::app
