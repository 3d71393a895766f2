#include "safeform/campaign/campaign.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <tuple>

#include "safeform/campaign/generators.hpp"
#include "safeform/campaign/store.hpp"
#include "safeform/control/registry.hpp"
#include "safeform/core/error.hpp"
#include "safeform/core/parallel.hpp"
#include "safeform/core/text_file.hpp"
#include "safeform/scenario/scenario.hpp"

namespace safeform::campaign {
namespace {

std::vector<std::string> chosen_classes(const CampaignOptions& options) {
  if (!options.classes.empty()) return options.classes;
  std::vector<std::string> all;
  for (const SceneClass& c : scene_classes()) all.emplace_back(c.name);
  return all;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw Error(fmt::format("{}: cannot write", path.string()));
}

CampaignRun run_one(const SceneRef& scene, const std::string& controller,
                    const std::optional<sim::Perception>& perception) {
  CampaignRun run;
  run.scene = scene;
  run.controller = controller;
  const auto start = std::chrono::steady_clock::now();
  try {
    scenario::Scenario s = scenario::load_scenario(scene.file);
    s.controller = controller;
    if (perception) s.simulation.perception = *perception;
    run.perception = std::string(sim::to_string(s.simulation.perception));
    const sim::RunRecord record =
        sim::run_simulation(s.simulation, scenario::controller_factory(s));
    run.metrics = metrics::compute_metrics(s.simulation, record, controller);
    run.stop_reason = std::string(sim::to_string(record.stop));
  } catch (const std::exception& e) {
    run.error = e.what();
    run.stop_reason = "error";
    if (run.perception.empty()) {
      run.perception = perception ? std::string(sim::to_string(*perception)) : "lidar";
    }
  }
  run.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

bool has_contact(const CampaignRun& run) {
  return !run.error.empty() || run.metrics.collisions > 0;
}

bool is_valid(const Shard& shard) {
  return shard.count >= 1 && shard.index >= 1 && shard.index <= shard.count;
}

}  // namespace

Shard Shard::parse(std::string_view text) {
  const auto number = [&](std::string_view part, int& value) {
    const char* end = part.data() + part.size();
    const auto [at, error] = std::from_chars(part.data(), end, value);
    return !part.empty() && error == std::errc() && at == end;
  };
  const std::size_t slash = text.find('/');
  Shard shard;
  if (slash == std::string_view::npos || !number(text.substr(0, slash), shard.index) ||
      !number(text.substr(slash + 1), shard.count) || !is_valid(shard)) {
    throw Error(fmt::format("--shard: '{}' is not K/N with integers 1 <= K <= N", text));
  }
  return shard;
}

void CampaignOptions::validate() const {
  if (runs <= 0) throw Error(fmt::format("--runs must be > 0 (got {})", runs));
  if (!is_valid(shard)) {
    throw Error(
        fmt::format("--shard: {}/{} is not K/N with 1 <= K <= N", shard.index, shard.count));
  }
  if (shard.count > runs) {
    throw Error(
        fmt::format("--shard: {} shards of {} runs would leave some empty", shard.count, runs));
  }
  if (jobs < 0) throw Error(fmt::format("--jobs must be >= 0 (got {})", jobs));
  for (const std::string& c : classes) (void)scene_class(c);
  if (controllers.empty()) throw Error("--controllers: at least one controller is needed");
  const std::vector<std::string> names = control::controller_names();
  for (const std::string& c : controllers) {
    if (std::find(names.begin(), names.end(), c) == names.end()) {
      throw Error(fmt::format("--controllers: unknown controller '{}' (valid: {})", c,
                              fmt::join(names, ", ")));
    }
  }
  if (seed > UINT64_MAX - static_cast<std::uint64_t>(runs)) {
    throw Error("--seed: seed + runs would pass 2^64 - 1");
  }
}

std::vector<SceneRef> plan_scenes(const CampaignOptions& options) {
  const std::vector<std::string> classes = chosen_classes(options);
  std::vector<SceneRef> scenes;
  for (int k = options.shard.index - 1; k < options.runs; k += options.shard.count) {
    const std::string& c = classes[static_cast<std::size_t>(k) % classes.size()];
    const std::uint64_t seed = options.seed + static_cast<std::uint64_t>(k) / classes.size();
    scenes.push_back({c, seed, options.out_dir / "scenes" / scene_file_name(c, seed)});
  }
  return scenes;
}

std::vector<CampaignRun> run_campaign(const CampaignOptions& options,
                                      const CampaignProgress& progress) {
  options.validate();
  const std::vector<SceneRef> scenes = plan_scenes(options);
  std::error_code ec;
  std::filesystem::create_directories(options.out_dir / "scenes", ec);
  if (ec) {
    throw Error(fmt::format("{}: cannot create the output folder: {}",
                            (options.out_dir / "scenes").string(), ec.message()));
  }
  for (const SceneRef& scene : scenes) {
    write_text(scene.file, generate_scene(scene.scene_class, scene.seed));
  }
  ResultStore store(options.out_dir / "campaign.sqlite");

  const std::size_t per_scene = options.controllers.size();
  const std::size_t total = scenes.size() * per_scene;
  std::vector<CampaignRun> runs(total);
  std::mutex lock;
  int done = 0;
  std::string store_error;
  parallel_for(total, options.jobs, [&](std::size_t j) {
    CampaignRun run =
        run_one(scenes[j / per_scene], options.controllers[j % per_scene], options.perception);
    const std::lock_guard guard(lock);
    try {
      store.insert(run);
    } catch (const Error& e) {
      if (store_error.empty()) store_error = e.what();
    }
    runs[j] = std::move(run);
    ++done;
    if (progress) progress(done, static_cast<int>(total), runs[j]);
  });
  if (!store_error.empty()) throw Error(store_error);
  return runs;
}

std::vector<CampaignRun> merge_campaigns(const std::vector<std::filesystem::path>& inputs,
                                         const std::filesystem::path& out_dir) {
  if (inputs.empty()) throw Error("campaign merge: name at least one campaign folder");
  // Every input is read (and its rows checked against the others') before anything is written.
  std::map<std::tuple<std::string, std::string, std::string>, std::filesystem::path> owner;
  std::vector<std::vector<CampaignRun>> input_runs;
  for (const std::filesystem::path& input : inputs) {
    input_runs.push_back(ResultStore(input / "campaign.sqlite", StoreAccess::ReadOnly).runs());
    for (const CampaignRun& run : input_runs.back()) {
      const auto key = std::tuple(run.scene.file.stem().string(), run.controller, run.perception);
      const auto [at, fresh] = owner.emplace(key, input);
      if (!fresh) {
        throw Error(fmt::format("{}: run {} / {} / {} is in {} too: merge disjoint shards",
                                input.string(), std::get<0>(key), std::get<1>(key),
                                std::get<2>(key), at->second.string()));
      }
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir / "scenes", ec);
  if (ec) {
    throw Error(fmt::format("{}: cannot create the output folder: {}",
                            (out_dir / "scenes").string(), ec.message()));
  }
  // Each scene once, though a row names it for every controller and perception.
  std::set<std::filesystem::path> merged_scenes;
  for (const std::vector<CampaignRun>& runs : input_runs) {
    for (const CampaignRun& run : runs) {
      const std::filesystem::path target = out_dir / "scenes" / run.scene.file.filename();
      if (!merged_scenes.insert(run.scene.file).second) continue;
      if (std::filesystem::equivalent(target, run.scene.file, ec)) continue;
      const std::string text = read_text_file(run.scene.file);
      if (std::filesystem::exists(target, ec)) {
        if (read_text_file(target) != text) {
          throw Error(
              fmt::format("{}: differs from {}, a scene of the same name: the inputs are "
                          "not shards of one campaign",
                          run.scene.file.string(), target.string()));
        }
        continue;
      }
      write_text(target, text);
    }
  }
  ResultStore store(out_dir / "campaign.sqlite");
  for (const std::filesystem::path& input : inputs) {
    const std::filesystem::path file = input / "campaign.sqlite";
    if (!std::filesystem::equivalent(file, out_dir / "campaign.sqlite", ec)) store.copy_from(file);
  }
  return store.runs();
}

bool is_safety_failure(const CampaignRun& run) {
  if (!run.error.empty()) return true;
  const metrics::RunMetrics& m = run.metrics;
  if (m.static_obstacle_contacts > 0 || m.robot_contacts > 0) return true;
  return m.moving_obstacle_contacts > 0 && !scene_class(run.scene.scene_class).fast_movers;
}

int runs_with_contact(const std::vector<CampaignRun>& runs) {
  return static_cast<int>(std::count_if(runs.begin(), runs.end(), has_contact));
}

std::string summary_table(const std::vector<CampaignRun>& runs) {
  struct Row {
    int runs = 0;
    int contact = 0;
    int static_contact = 0;
    int errors = 0;
    double deepest_m = 0.0;  // most negative clearance of a contact run
    int reached = 0;
    int settled = 0;
    int deadlocks = 0;
    int no_progress = 0;
    long fallbacks = 0;
    long robot_steps = 0;
  };
  std::vector<std::pair<std::string, std::string>> order;  // (class, controller), first seen
  std::map<std::pair<std::string, std::string>, Row> rows;
  for (const CampaignRun& run : runs) {
    const std::pair key{run.scene.scene_class, run.controller};
    if (!rows.contains(key)) order.push_back(key);
    Row& row = rows[key];
    ++row.runs;
    if (!run.error.empty()) {
      ++row.errors;
      continue;
    }
    const metrics::RunMetrics& m = run.metrics;
    row.contact += m.collisions > 0 ? 1 : 0;
    row.static_contact += m.static_obstacle_contacts > 0 ? 1 : 0;
    for (const double d : {m.min_robot_obstacle_distance_m, m.min_robot_robot_distance_m}) {
      if (std::isfinite(d)) row.deepest_m = std::min(row.deepest_m, d);
    }
    row.reached += m.reached_goal ? 1 : 0;
    row.settled += m.time_to_settle_s ? 1 : 0;
    row.deadlocks += m.deadlock ? 1 : 0;
    row.no_progress += m.stop_reason == "no_progress" ? 1 : 0;
    row.fallbacks += m.qp_fallbacks;
    row.robot_steps += static_cast<long>(m.steps) * m.robots;
  }
  std::string out =
      "| class | controller | runs | with contact | static contact | deepest (cm) | reached goal "
      "| settled | deadlock | no progress | fallback steps | errors |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& key : order) {
    const Row& r = rows[key];
    out += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2f} % | {} |\n",
                       key.first, key.second, r.runs, r.contact, r.static_contact,
                       r.deepest_m < 0.0 ? fmt::format("{:.1f}", -100.0 * r.deepest_m) : "–",
                       r.reached, r.settled, r.deadlocks, r.no_progress,
                       r.robot_steps > 0 ? 100.0 * static_cast<double>(r.fallbacks) /
                                               static_cast<double>(r.robot_steps)
                                         : 0.0,
                       r.errors);
  }
  return out;
}

}  // namespace safeform::campaign
