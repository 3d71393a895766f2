#include "safeform/metrics/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "safeform/geometry/neighbor_grid.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::metrics {
namespace {

/// A safety slack below this counts as none (solver round-off) [m].
constexpr double kSlackThresholdM = 1e-6;

/// Where the simulator stopped a robot at a surface (ContactModel::Block), it is left this close
/// to it at most [m].
constexpr double kBlockedTouchM = 1e-6;

/// How far beyond the contact distance the pair search reaches at least, so that it holds every
/// pair within kBlockedTouchM of contact [m].
constexpr double kPairBoundPaddingM = 1e-3;

// The clearance d [m] of a robot in `sample` to something, as a contact measure: where the
// simulator blocked the robot at that thing's surface (`blocked`), the depth the step would have
// taken it to.
double contact_distance(double d, bool blocked, const sim::RobotSample& sample) {
  return blocked && d < kBlockedTouchM ? std::min(d, -sample.blocked_depth_m) : d;
}

}  // namespace

double formation_error(const control::TeamSpec& team, const std::vector<sim::RobotSample>& robots) {
  if (team.formation_edges.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& [i, j] : team.formation_edges) {
    const auto a = static_cast<std::size_t>(i);
    const auto b = static_cast<std::size_t>(j);
    const double actual = (robots[a].pose.position_m - robots[b].pose.position_m).norm();
    const double desired = (team.formation_offsets_m[a] - team.formation_offsets_m[b]).norm();
    sum += std::abs(actual - desired);
  }
  return sum / static_cast<double>(team.formation_edges.size());
}

RunMetrics compute_metrics(const sim::SimulationSpec& spec, const sim::RunRecord& record,
                           std::string_view controller, RunTimeseries* series) {
  RunMetrics m;
  m.scenario = spec.name;
  m.controller = std::string(controller);
  m.robots = spec.team.size();
  m.obstacles = static_cast<int>(spec.obstacles.size());
  m.steps = static_cast<int>(record.samples.size()) - 1;  // the last instant has no step
  m.dt_s = spec.dt_s;
  m.deadlock = record.stop == sim::StopReason::Deadlock;
  m.stop_reason = std::string(sim::to_string(record.stop));
  m.goal_mode = std::string(sim::to_string(spec.goal_mode));
  m.perception = std::string(sim::to_string(spec.perception));
  m.contact = std::string(sim::to_string(spec.contact));
  if (spec.perception == sim::Perception::Lidar) {
    m.sensor = spec.lidar;
    m.max_outline_error_m = record.max_outline_error_m;
    m.max_velocity_error_mps = record.max_velocity_error_mps;
  }
  const double radius = spec.team.robot_radius_m;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  m.min_robot_obstacle_distance_m = kInf;
  m.min_robot_robot_distance_m = kInf;
  m.min_static_obstacle_distance_m = kInf;
  double formation_sum = 0.0;
  double solve_sum_s = 0.0;
  double perception_sum_s = 0.0;
  double solve_max_s = 0.0;
  long solve_count = 0;
  std::map<std::string, long> mode_steps;
  std::vector<Vec2> positions(static_cast<std::size_t>(spec.team.size()));
  geometry::NeighborGrid grid;
  std::vector<std::size_t> near;
  std::vector<geometry::Polygon> shapes;              // each obstacle at the instant
  std::pair<std::size_t, std::size_t> closest{0, 1};  // the closest pair of the last instant
  double closest_d = kInf;
  // This instant's clearances of each robot, to any obstacle and to the static ones.
  std::vector<double> clearance_m(positions.size());
  std::vector<double> static_clearance_m(positions.size());
  if (series) {
    series->instants.clear();
    series->instants.reserve(record.samples.size());
    series->obstacle_clearance_m.clear();
    series->obstacle_clearance_m.reserve(record.samples.size() * positions.size());
  }
  for (std::size_t k = 0; k < record.samples.size(); ++k) {
    const std::vector<sim::RobotSample>& robots = record.samples[k];
    const double t = record.time_s[k];
    const int contacts_before =
        m.static_obstacle_contacts + m.moving_obstacle_contacts + m.robot_contacts;
    std::fill(clearance_m.begin(), clearance_m.end(), kInf);
    std::fill(static_clearance_m.begin(), static_clearance_m.end(), kInf);
    const double error = formation_error(spec.team, robots);
    formation_sum += error;
    if (k + 1 == record.samples.size()) m.final_formation_error_m = error;
    if (!m.reached_goal && sim::goal_reached(spec, robots)) {
      m.reached_goal = true;
      m.time_to_goal_s = t;
    }
    if (m.reached_goal && !m.time_to_settle_s && sim::settled_at_goal(spec, robots)) {
      m.time_to_settle_s = t;
    }
    sim::shapes_at(spec.obstacles, t, shapes);
    for (std::size_t o = 0; o < spec.obstacles.size(); ++o) {
      const sim::MovingObstacle& obstacle = spec.obstacles[o];
      const geometry::Polygon& shape = shapes[o];
      for (std::size_t i = 0; i < robots.size(); ++i) {
        const sim::RobotSample& r = robots[i];
        // A robot whose clearance to the shape's box exceeds the least clearance seen so far (and
        // the blocked-touch tolerance) changes neither the minimum nor the contact counts; with a
        // series, the least this robot has at this instant.
        const double seen_m = series
                                  ? (obstacle.is_static() ? static_clearance_m[i] : clearance_m[i])
                                  : (obstacle.is_static() ? m.min_static_obstacle_distance_m
                                                          : m.min_robot_obstacle_distance_m);
        if (shape.bounds().distance_m(r.pose.position_m) - radius - geometry::Aabb::kRoundOffM >
            std::max(seen_m, kBlockedTouchM)) {
          continue;
        }
        const bool blocked = obstacle.is_static() ? r.blocked_by_static : r.pushed_by_mover;
        const double d = contact_distance(
            geometry::signed_distance(shape, r.pose.position_m).distance_m - radius, blocked, r);
        if (!obstacle.is_static() && r.halted) {
          m.halted_robot_contacts += d < 0.0 ? 1 : 0;  // it cannot act: not a controller's contact
          continue;
        }
        clearance_m[i] = std::min(clearance_m[i], d);
        if (obstacle.is_static()) {
          static_clearance_m[i] = std::min(static_clearance_m[i], d);
          m.static_obstacle_contacts += d < 0.0 ? 1 : 0;
        } else {
          m.moving_obstacle_contacts += d < 0.0 ? 1 : 0;
        }
      }
    }
    InstantFigures instant{.min_robot_obstacle_distance_m = kInf,
                           .min_static_obstacle_distance_m = kInf,
                           .min_robot_robot_distance_m = kInf,
                           .formation_error_m = error,
                           .goal_distance_m = series ? sim::goal_distance_m(spec, robots) : 0.0};
    for (std::size_t i = 0; i < robots.size(); ++i) {
      instant.min_robot_obstacle_distance_m =
          std::min(instant.min_robot_obstacle_distance_m, clearance_m[i]);
      instant.min_static_obstacle_distance_m =
          std::min(instant.min_static_obstacle_distance_m, static_clearance_m[i]);
    }
    m.min_robot_obstacle_distance_m =
        std::min(m.min_robot_obstacle_distance_m, instant.min_robot_obstacle_distance_m);
    m.min_static_obstacle_distance_m =
        std::min(m.min_static_obstacle_distance_m, instant.min_static_obstacle_distance_m);
    // Every pair closer than a bound is read off a grid: the bound is at least the contact
    // distance (with the blocked-touch tolerance) and at least the distance of the pair that was
    // closest at the last instant, so it holds this instant's closest pair and every contact.
    if (robots.size() >= 2) {
      for (std::size_t i = 0; i < robots.size(); ++i) positions[i] = robots[i].pose.position_m;
      const double bound_m = std::max((positions[closest.first] - positions[closest.second]).norm(),
                                      2 * radius + kPairBoundPaddingM);
      grid.build(positions, bound_m);
      for (std::size_t i = 0; i < robots.size(); ++i) {
        grid.within(positions[i], bound_m, near);
        for (const std::size_t j : near) {
          if (j <= i) continue;
          const double d = contact_distance(
              (positions[i] - positions[j]).norm() - 2 * radius,
              robots[i].blocked_by_robot && robots[j].blocked_by_robot,
              robots[i].blocked_depth_m > robots[j].blocked_depth_m ? robots[i] : robots[j]);
          if (d < closest_d) {
            closest_d = d;
            closest = {i, j};
          }
          m.robot_contacts += d < 0.0 ? 1 : 0;
        }
      }
      m.min_robot_robot_distance_m = std::min(m.min_robot_robot_distance_m, closest_d);
      instant.min_robot_robot_distance_m = closest_d;
      closest_d = kInf;
    }
    if (series) {
      instant.contacts = m.static_obstacle_contacts + m.moving_obstacle_contacts +
                         m.robot_contacts - contacts_before;
      series->instants.push_back(instant);
      series->obstacle_clearance_m.insert(series->obstacle_clearance_m.end(), clearance_m.begin(),
                                          clearance_m.end());
    }
    if (k + 1 == record.samples.size()) continue;  // the final instant has no controller step
    for (const sim::RobotSample& r : robots) {
      solve_sum_s += r.solve_time_s;
      solve_max_s = std::max(solve_max_s, r.solve_time_s);
      perception_sum_s += r.perception_time_s;
      m.max_perception_time_ms = std::max(m.max_perception_time_ms, 1e3 * r.perception_time_s);
      ++solve_count;
      m.qp_fallbacks += r.status == control::StepStatus::SafeFallback ? 1 : 0;
      m.slack_steps += r.safety_slack_m > kSlackThresholdM ? 1 : 0;
      m.max_safety_slack_m = std::max(m.max_safety_slack_m, r.safety_slack_m);
      ++mode_steps[std::string(r.mode)];
    }
  }
  m.collisions = m.static_obstacle_contacts + m.moving_obstacle_contacts + m.robot_contacts;
  for (const auto& [mode, count] : mode_steps) {
    m.mode_time_fraction.emplace_back(
        mode, static_cast<double>(count) / static_cast<double>(solve_count));
  }
  m.avg_formation_error_m = formation_sum / static_cast<double>(record.samples.size());
  if (solve_count > 0) {
    m.avg_solve_time_ms = 1e3 * solve_sum_s / static_cast<double>(solve_count);
    m.avg_step_solve_time_ms = 1e3 * solve_sum_s / static_cast<double>(m.steps);
    m.avg_perception_time_ms = 1e3 * perception_sum_s / static_cast<double>(solve_count);
  }
  m.max_solve_time_ms = 1e3 * solve_max_s;
  m.messages_sent = record.messages_sent;
  m.messages_lost = record.messages_lost;
  m.beacons_sent = record.beacons_sent;
  m.max_message_bytes = record.max_message_bytes;
  if (record.messages_sent > 0) {
    m.avg_message_bytes =
        static_cast<double>(record.message_bytes_sent) / static_cast<double>(record.messages_sent);
  }
  return m;
}

std::string to_json(const RunMetrics& m) {
  nlohmann::ordered_json j;
  j["scenario"] = m.scenario;
  j["controller"] = m.controller;
  j["robots"] = m.robots;
  j["obstacles"] = m.obstacles;
  j["steps"] = m.steps;
  j["dt_s"] = m.dt_s;
  j["perception"] = m.perception;
  j["contact"] = m.contact;
  if (m.sensor) {
    nlohmann::ordered_json sensor;
    perception::LidarParams params = *m.sensor;
    params.visit(
        [&](std::string_view name, const auto& value) { sensor[std::string(name)] = value; });
    j["sensor"] = sensor;
  } else {
    j["sensor"] = nullptr;
  }
  const auto optional = [](const std::optional<double>& v) {
    return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
  };
  j["max_outline_error_m"] = optional(m.max_outline_error_m);
  j["max_velocity_error_mps"] = optional(m.max_velocity_error_mps);
  j["reached_goal"] = m.reached_goal;
  j["deadlock"] = m.deadlock;
  j["stop_reason"] = m.stop_reason;
  j["goal_mode"] = m.goal_mode;
  j["time_to_goal_s"] = m.time_to_goal_s ? nlohmann::ordered_json(*m.time_to_goal_s) : nullptr;
  j["time_to_settle_s"] =
      m.time_to_settle_s ? nlohmann::ordered_json(*m.time_to_settle_s) : nullptr;
  j["final_formation_error_m"] = m.final_formation_error_m;
  j["avg_formation_error_m"] = m.avg_formation_error_m;
  // Without obstacles or without a second robot the minimum is over nothing: null, not infinity.
  const auto finite_or_null = [](double v) {
    return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
  };
  j["min_robot_obstacle_distance_m"] = finite_or_null(m.min_robot_obstacle_distance_m);
  j["min_robot_robot_distance_m"] = finite_or_null(m.min_robot_robot_distance_m);
  j["min_static_obstacle_distance_m"] = finite_or_null(m.min_static_obstacle_distance_m);
  j["collisions"] = m.collisions;
  j["static_obstacle_contacts"] = m.static_obstacle_contacts;
  j["moving_obstacle_contacts"] = m.moving_obstacle_contacts;
  j["robot_contacts"] = m.robot_contacts;
  j["halted_robot_contacts"] = m.halted_robot_contacts;
  j["avg_solve_time_ms"] = m.avg_solve_time_ms;
  j["max_solve_time_ms"] = m.max_solve_time_ms;
  j["avg_step_solve_time_ms"] = m.avg_step_solve_time_ms;
  j["avg_perception_time_ms"] = m.avg_perception_time_ms;
  j["max_perception_time_ms"] = m.max_perception_time_ms;
  j["qp_fallbacks"] = m.qp_fallbacks;
  j["slack_steps"] = m.slack_steps;
  j["max_safety_slack_m"] = m.max_safety_slack_m;
  j["messages"] = {{"sent", m.messages_sent},
                   {"lost", m.messages_lost},
                   {"avg_bytes", m.avg_message_bytes},
                   {"max_bytes", m.max_message_bytes},
                   {"beacons_sent", m.beacons_sent}};
  nlohmann::ordered_json modes = nlohmann::ordered_json::object();
  for (const auto& [mode, fraction] : m.mode_time_fraction) modes[mode] = fraction;
  j["mode_time_fraction"] = modes;
  return j.dump(2) + "\n";
}

}  // namespace safeform::metrics
