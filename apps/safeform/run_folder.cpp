#include "run_folder.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <nlohmann/json.hpp>

#include "safeform/core/parallel.hpp"
#include "svg.hpp"

namespace safeform::app {
namespace {

/// Steps per job of a file written in blocks.
constexpr std::size_t kStepsPerBlock = 50;

// A number for a CSV cell: the shortest text that reads back to it; empty for NaN and ±∞.
void cell(fmt::memory_buffer& out, double v) {
  if (std::isfinite(v)) fmt::format_to(std::back_inserter(out), "{}", v);
}

// A distance for a CSV cell of a file with a row per robot or edge: to the micrometre, as
// trajectory.csv's positions; empty for NaN and ±∞.
void micrometres(fmt::memory_buffer& out, double v_m) {
  if (std::isfinite(v_m)) fmt::format_to(std::back_inserter(out), "{:.6f}", v_m);
}

// Appends `text` to `out`.
void append(fmt::memory_buffer& out, std::string_view text) {
  out.append(text.data(), text.data() + text.size());
}

// Joins blocks of text into one, after `header`.
std::string joined(const std::string& header, const std::vector<fmt::memory_buffer>& blocks) {
  std::size_t size = header.size();
  for (const fmt::memory_buffer& block : blocks) size += block.size();
  std::string text;
  text.reserve(size);
  text += header;
  for (const fmt::memory_buffer& block : blocks) text.append(block.data(), block.size());
  return text;
}

// One CSV written as blocks of kStepsPerBlock instants, each formatted by one job.
struct BlockedCsv {
  std::string header;
  std::vector<fmt::memory_buffer> blocks;
  // Formats instant k into `out`.
  std::function<void(std::size_t k, fmt::memory_buffer& out)> rows;
};

// Formats every block of every file in `csvs` as jobs of one parallel_for, together with `extra`
// jobs run first (the longest, so that no thread is left with one at the end).
void format_blocks(std::vector<BlockedCsv*> csvs, std::size_t instants, int threads,
                   const std::vector<std::function<void()>>& extra) {
  const std::size_t per_file = (instants + kStepsPerBlock - 1) / kStepsPerBlock;
  for (BlockedCsv* csv : csvs) {
    csv->blocks.clear();
    csv->blocks.resize(per_file);
  }
  parallel_for(extra.size() + per_file * csvs.size(), threads, [&](std::size_t job) {
    if (job < extra.size()) {
      extra[job]();
      return;
    }
    const std::size_t block = (job - extra.size()) % per_file;
    BlockedCsv& csv = *csvs[(job - extra.size()) / per_file];
    for (std::size_t k = block * kStepsPerBlock;
         k < std::min(instants, (block + 1) * kStepsPerBlock); ++k) {
      csv.rows(k, csv.blocks[block]);
    }
  });
}

nlohmann::ordered_json point_json(const Vec2& p) {
  return {p.x(), p.y()};
}

// world.json: what the figures and the replay draw besides the record.
std::string world_json(const scenario::Scenario& s) {
  const sim::SimulationSpec& spec = s.simulation;
  nlohmann::ordered_json j;
  j["scenario"] = spec.name;
  j["controller"] = s.controller;
  j["perception"] = sim::to_string(spec.perception);
  j["dt_s"] = spec.dt_s;
  j["dynamics"] = spec.dynamics == sim::Dynamics::Unicycle ? "unicycle" : "single_integrator";
  j["robot_radius_m"] = spec.team.robot_radius_m;
  j["max_speed_mps"] = spec.team.max_speed_mps;
  j["sensing_range_m"] = spec.sensing_range_m;
  j["communication_range_m"] = spec.team.communication_range_m;
  j["goal_m"] = point_json(spec.team.goal_m);
  j["goal_mode"] = sim::to_string(spec.goal_mode);
  j["goal_tolerance_m"] = spec.goal_tolerance_m;
  nlohmann::ordered_json offsets = nlohmann::ordered_json::array();
  nlohmann::ordered_json slots = nlohmann::ordered_json::array();
  for (int i = 0; i < spec.team.size(); ++i) {
    offsets.push_back(point_json(spec.team.formation_offsets_m[static_cast<std::size_t>(i)]));
    slots.push_back(point_json(spec.team.slot_goal(i)));
  }
  j["formation_offsets_m"] = offsets;
  j["slot_goals_m"] = slots;
  nlohmann::ordered_json edges = nlohmann::ordered_json::array();
  for (const auto& [a, b] : spec.team.formation_edges) edges.push_back({a, b});
  j["formation_edges"] = edges;
  nlohmann::ordered_json obstacles = nlohmann::ordered_json::array();
  for (const sim::MovingObstacle& o : spec.obstacles) {
    nlohmann::ordered_json vertices = nlohmann::ordered_json::array();
    for (const Vec2& v : o.shape_at_start().vertices()) vertices.push_back(point_json(v));
    obstacles.push_back({{"static", o.is_static()}, {"vertices_m", vertices}});
  }
  j["obstacles"] = obstacles;
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  control::ControllerConfig config = s.controllers;
  (void)config.with_block(s.controller, [&](auto& block) {
    block.visit(
        [&](std::string_view name, const auto& value) { params[std::string(name)] = value; });
  });
  j["controller_params"] = params;
  return j.dump(2) + "\n";
}

}  // namespace

EstimateRecorder::EstimateRecorder(int robots, int steps, int every_steps, double dt_s)
    : robots_(robots), every_steps_(every_steps), dt_s_(dt_s) {
  if (every_steps_ <= 0) return;
  const int instants = (steps + every_steps_ - 1) / every_steps_;
  outlines_.resize(static_cast<std::size_t>(instants) * static_cast<std::size_t>(robots_));
}

sim::StepObserver EstimateRecorder::observer() {
  if (every_steps_ <= 0) return {};
  return [this](const sim::RobotStepView& view) {
    const auto step = std::lround(view.time_s / dt_s_);
    if (step % every_steps_ != 0) return;
    const auto instant = static_cast<std::size_t>(step / every_steps_);
    if (instant >= instants()) return;
    std::vector<std::vector<Vec2>>& outlines =
        outlines_[instant * static_cast<std::size_t>(robots_) +
                  static_cast<std::size_t>(view.robot)];
    outlines.clear();
    for (const control::ObstacleEstimate& o : view.input->obstacles) {
      outlines.push_back(o.polygon.vertices());
    }
  };
}

std::string EstimateRecorder::csv() const {
  std::string out = "t_s,robot,estimate,vertex,x_m,y_m\n";
  for (std::size_t k = 0; k < instants(); ++k) {
    // The simulator's instant of that step, k · every_steps · dt.
    const double t_s = static_cast<double>(k * static_cast<std::size_t>(every_steps_)) * dt_s_;
    for (std::size_t i = 0; i < static_cast<std::size_t>(robots_); ++i) {
      const auto& outlines = outlines_[k * static_cast<std::size_t>(robots_) + i];
      for (std::size_t e = 0; e < outlines.size(); ++e) {
        for (std::size_t v = 0; v < outlines[e].size(); ++v) {
          fmt::format_to(std::back_inserter(out), "{:.3f},{},{},{},{:.6f},{:.6f}\n", t_s, i, e, v,
                         outlines[e][v].x(), outlines[e][v].y());
        }
      }
    }
  }
  return out;
}

RunFolderFiles run_folder_files(const scenario::Scenario& s, const sim::RunRecord& record,
                                int threads, const EstimateRecorder* estimates) {
  const sim::SimulationSpec& spec = s.simulation;
  const std::size_t instants = record.samples.size();
  const auto edges = spec.team.formation_edges.size();
  RunFolderFiles out;
  metrics::RunTimeseries series;
  std::string svg;

  BlockedCsv trajectory{"t_s,robot,x_m,y_m,theta_rad,ux_mps,uy_mps,mode\n",
                        {},
                        [&](std::size_t k, fmt::memory_buffer& csv) {
                          for (std::size_t i = 0; i < record.samples[k].size(); ++i) {
                            const sim::RobotSample& r = record.samples[k][i];
                            fmt::format_to(std::back_inserter(csv),
                                           "{:.3f},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{}\n",
                                           record.time_s[k], i, r.pose.position_m.x(),
                                           r.pose.position_m.y(), r.pose.heading_rad,
                                           r.command_mps.x(), r.command_mps.y(), r.mode_label());
                          }
                        }};
  BlockedCsv formation{
      "t_s,i,j,distance_m,desired_m,tolerance_i_m,tolerance_j_m\n",
      {},
      [&](std::size_t k, fmt::memory_buffer& csv) {
        const std::vector<sim::RobotSample>& robots = record.samples[k];
        for (std::size_t e = 0; e < edges; ++e) {
          const auto [a, b] = spec.team.formation_edges[e];
          const auto i = static_cast<std::size_t>(a);
          const auto j = static_cast<std::size_t>(b);
          fmt::format_to(std::back_inserter(csv), "{:.3f},{},{},", record.time_s[k], a, b);
          micrometres(csv, (robots[i].pose.position_m - robots[j].pose.position_m).norm());
          csv.push_back(',');
          micrometres(csv,
                      (spec.team.formation_offsets_m[i] - spec.team.formation_offsets_m[j]).norm());
          csv.push_back(',');
          const sim::EdgeTolerance& tolerance = record.edge_tolerances[k * edges + e];
          micrometres(csv, tolerance.by_first_m);
          csv.push_back(',');
          micrometres(csv, tolerance.by_second_m);
          csv.push_back('\n');
        }
      }};
  BlockedCsv obstacles{"t_s,obstacle,dx_m,dy_m\n", {}, [&](std::size_t k, fmt::memory_buffer& csv) {
                         for (std::size_t o = 0; o < spec.obstacles.size(); ++o) {
                           if (spec.obstacles[o].is_static()) continue;
                           const Vec2 offset = spec.obstacles[o].offset_m(record.time_s[k]);
                           fmt::format_to(std::back_inserter(csv), "{:.3f},{},{},{}\n",
                                          record.time_s[k], o, offset.x(), offset.y());
                         }
                       }};
  format_blocks(
      {&trajectory, &formation, &obstacles}, instants, threads,
      {[&] { svg = trajectory_svg(spec, record, fmt::format("{} / {}", spec.name, s.controller)); },
       [&] { out.metrics = metrics::compute_metrics(spec, record, s.controller, &series); }});

  // These read the metrics' series.
  const auto robot_count = static_cast<std::size_t>(spec.team.size());
  BlockedCsv timeseries{
      "t_s,min_robot_obstacle_distance_m,min_static_obstacle_distance_m,"
      "min_robot_robot_distance_m,formation_error_m,goal_distance_m,contacts,fallbacks,"
      "max_safety_slack_m,avg_solve_time_ms,max_solve_time_ms,avg_perception_time_ms\n",
      {},
      [&](std::size_t k, fmt::memory_buffer& csv) {
        const metrics::InstantFigures& f = series.instants[k];
        fmt::format_to(std::back_inserter(csv), "{:.3f},", record.time_s[k]);
        for (const double v :
             {f.min_robot_obstacle_distance_m, f.min_static_obstacle_distance_m,
              f.min_robot_robot_distance_m, f.formation_error_m, f.goal_distance_m}) {
          cell(csv, v);
          csv.push_back(',');
        }
        fmt::format_to(std::back_inserter(csv), "{},", f.contacts);
        if (k + 1 == instants) {  // the final state has no controller step
          append(csv, ",,,,\n");
          return;
        }
        int fallbacks = 0;
        double slack_m = 0.0;
        double solve_sum_s = 0.0;
        double solve_max_s = 0.0;
        double perception_sum_s = 0.0;
        int running = 0;
        for (const sim::RobotSample& r : record.samples[k]) {
          if (r.halted) continue;
          ++running;
          fallbacks += r.status == control::StepStatus::SafeFallback ? 1 : 0;
          slack_m = std::max(slack_m, r.safety_slack_m);
          solve_sum_s += r.solve_time_s;
          solve_max_s = std::max(solve_max_s, r.solve_time_s);
          perception_sum_s += r.perception_time_s;
        }
        const double per_robot = running > 0 ? 1e3 / running : 0.0;
        fmt::format_to(std::back_inserter(csv), "{},{},{:.6f},{:.6f},{:.6f}\n", fallbacks, slack_m,
                       solve_sum_s * per_robot, 1e3 * solve_max_s, perception_sum_s * per_robot);
      }};
  BlockedCsv robots{
      "t_s,robot,obstacle_clearance_m,slot_distance_m,status,safety_slack_m,solve_time_ms,"
      "perception_time_ms\n",
      {},
      [&](std::size_t k, fmt::memory_buffer& csv) {
        for (std::size_t i = 0; i < robot_count; ++i) {
          const sim::RobotSample& r = record.samples[k][i];
          fmt::format_to(std::back_inserter(csv), "{:.3f},{},", record.time_s[k], i);
          micrometres(csv, series.obstacle_clearance_m[k * robot_count + i]);
          csv.push_back(',');
          micrometres(csv, (r.point_m - spec.team.slot_goal(static_cast<int>(i))).norm());
          if (k + 1 == instants || r.halted) {
            append(csv, r.halted ? ",halted,,,\n" : ",,,,\n");
            continue;
          }
          fmt::format_to(std::back_inserter(csv), ",{},{:.6f},{:.6f},{:.6f}\n",
                         control::to_string(r.status), r.safety_slack_m, 1e3 * r.solve_time_s,
                         1e3 * r.perception_time_s);
        }
      }};
  std::string world;
  std::string estimates_csv;
  format_blocks({&timeseries, &robots}, instants, threads,
                {[&] { world = world_json(s); },
                 [&] {
                   if (estimates) estimates_csv = estimates->csv();
                 }});

  out.files.emplace_back("trajectory.csv", joined(trajectory.header, trajectory.blocks));
  out.files.emplace_back("trajectory.svg", std::move(svg));
  out.files.emplace_back("timeseries.csv", joined(timeseries.header, timeseries.blocks));
  out.files.emplace_back("robots.csv", joined(robots.header, robots.blocks));
  out.files.emplace_back("formation.csv", joined(formation.header, formation.blocks));
  out.files.emplace_back("obstacles.csv", joined(obstacles.header, obstacles.blocks));
  out.files.emplace_back("world.json", std::move(world));
  if (estimates) out.files.emplace_back("estimates.csv", std::move(estimates_csv));
  out.files.emplace_back("metrics.json", metrics::to_json(out.metrics));
  return out;
}

}  // namespace safeform::app
