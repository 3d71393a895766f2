#include "safeform/perception/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "safeform/core/error.hpp"

namespace safeform::perception {
namespace {

/// Mean of the returns. It shifts when the viewpoint changes how densely the beams sample each
/// face, so static/moving is decided with hysteresis and velocity bounds are stated loosely.
Vec2 centroid(const std::vector<Vec2>& points) {
  Vec2 mean = Vec2::Zero();
  for (const Vec2& p : points) mean += p;
  return mean / static_cast<double>(points.size());
}

}  // namespace

void TrackerParams::validate() const {
  clusters.validate();
  require_parameter(association_gate_m > 0.0, "perception", "association_gate_m", "> 0");
  require_parameter(max_speed_mps > 0.0, "perception", "max_speed_mps", "> 0");
  require_parameter(residual_gate_m > 0.0, "perception", "residual_gate_m", "> 0");
  require_parameter(static_confirm_s >= 0.0, "perception", "static_confirm_s", ">= 0");
  require_parameter(alpha > 0.0 && alpha <= 1.0, "perception", "alpha", "in (0, 1]");
  require_parameter(beta > 0.0 && beta < 2.0, "perception", "beta", "in (0, 2)");
  require_parameter(static_speed_mps >= 0.0, "perception", "static_speed_mps", ">= 0");
  require_parameter(min_updates_moving >= 1, "perception", "min_updates_moving", ">= 1");
  require_parameter(memory_s > 0.0, "perception", "memory_s", "> 0");
  require_parameter(memory_cell_m > 0.0, "perception", "memory_cell_m", "> 0");
}

ObstacleTracker::ObstacleTracker(const TrackerParams& params, double range_noise_m)
    : params_(params), range_noise_m_(range_noise_m) {
  params_.validate();
  if (!(range_noise_m >= 0.0)) throw Error("perception: range noise must be >= 0");
}

void ObstacleTracker::update(const Scan& scan, std::span<const geometry::Disc> teammates,
                             double time_s) {
  const std::vector<Cluster> clusters = cluster_scan(scan, teammates, params_.clusters);
  std::vector<Vec2> centres;
  centres.reserve(clusters.size());
  for (const Cluster& c : clusters) centres.push_back(centroid(c.points_m));

  // Greedy one-to-one association by distance to each track's predicted centroid, within the gate.
  struct Pair {
    double distance;
    std::size_t cluster;
    std::size_t state;
  };
  std::vector<Pair> pairs;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    for (std::size_t s = 0; s < states_.size(); ++s) {
      const Track& t = states_[s].track;
      const Vec2 predicted = t.centroid_m + (time_s - t.last_seen_s) * t.velocity_mps;
      const double d = (centres[c] - predicted).norm();
      if (d <= params_.association_gate_m) pairs.push_back({d, c, s});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.cluster < b.cluster);
  });
  std::vector<int> cluster_state(clusters.size(), -1);
  std::vector<char> state_taken(states_.size(), 0);
  for (const Pair& p : pairs) {
    if (cluster_state[p.cluster] >= 0 || state_taken[p.state]) continue;
    cluster_state[p.cluster] = static_cast<int>(p.state);
    state_taken[p.state] = 1;
  }

  const Vec2 sensor = scan.sensor_pose.position_m;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    if (cluster_state[c] < 0) {  // a new track
      TrackState fresh;
      fresh.track = {next_id_++, centres[c], Vec2::Zero(), 1, time_s, false, time_s};
      cluster_state[c] = static_cast<int>(states_.size());
      states_.push_back(std::move(fresh));
      continue;
    }
    Track& t = states_[static_cast<std::size_t>(cluster_state[c])].track;
    const double dt = time_s - t.last_seen_s;
    const Vec2 predicted = t.centroid_m + dt * t.velocity_mps;
    const Vec2 residual = centres[c] - predicted;
    t.centroid_m = predicted + params_.alpha * residual;
    if (dt > 0.0 && residual.norm() <= params_.residual_gate_m) {
      t.velocity_mps += (params_.beta / dt) * residual;
    }
    if (const double speed = t.velocity_mps.norm(); speed > params_.max_speed_mps) {
      t.velocity_mps *= params_.max_speed_mps / speed;
    }
    t.last_seen_s = time_s;
    ++t.updates;
    // Hysteresis: moving above static_speed_mps·2, static again below static_speed_mps.
    const double speed = t.velocity_mps.norm();
    t.moving =
        t.updates >= params_.min_updates_moving &&
        (t.moving ? speed > params_.static_speed_mps : speed > 2.0 * params_.static_speed_mps);
    if (speed >= params_.static_speed_mps) t.slow_since_s = time_s;
  }
  // Memory: static tracks remember their returns (one per cell, newest wins); moving tracks keep
  // only the current scan. Tracks unseen for memory_s are dropped.
  const double cell = params_.memory_cell_m;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    TrackState& state = states_[static_cast<std::size_t>(cluster_state[c])];
    if (state.track.moving) {
      state.memory.clear();
      continue;
    }
    if (time_s - state.track.slow_since_s < params_.static_confirm_s) continue;  // not yet static
    for (const Vec2& p : clusters[c].points_m) {
      const auto same_cell =
          std::find_if(state.memory.begin(), state.memory.end(), [&](const Remembered& r) {
            return std::floor(r.point_m.x() / cell) == std::floor(p.x() / cell) &&
                   std::floor(r.point_m.y() / cell) == std::floor(p.y() / cell);
          });
      if (same_cell != state.memory.end()) {
        *same_cell = {p, sensor, time_s};
      } else {
        state.memory.push_back({p, sensor, time_s});
      }
    }
  }
  for (TrackState& state : states_) {
    std::erase_if(state.memory,
                  [&](const Remembered& r) { return time_s - r.seen_s > params_.memory_s; });
  }
  std::vector<int> remap(states_.size(), -1);
  {
    std::vector<TrackState> alive;
    for (std::size_t s = 0; s < states_.size(); ++s) {
      if (time_s - states_[s].track.last_seen_s <= params_.memory_s) {
        remap[s] = static_cast<int>(alive.size());
        alive.push_back(std::move(states_[s]));
      }
    }
    states_ = std::move(alive);
  }
  for (int& s : cluster_state) s = remap[static_cast<std::size_t>(s)];

  // Estimates: the current pieces of every track seen now, and the remembered, currently unseen
  // part of every static track (older pieces fade in confidence).
  estimates_.clear();
  tracks_.clear();
  std::vector<char> seen_now(states_.size(), 0);
  const double noise_bound = params_.clusters.noise_sigmas * range_noise_m_;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    const auto s = static_cast<std::size_t>(cluster_state[c]);
    seen_now[s] = 1;
    const Track& t = states_[s].track;
    const double margin = uncertainty_margin_m(clusters[c], scan, range_noise_m_, params_.clusters);
    for (geometry::Polygon& piece : cluster_pieces(clusters[c], sensor, params_.clusters)) {
      estimates_.push_back({std::move(piece), t.moving ? t.velocity_mps : Vec2::Zero(), margin,
                            cluster_confidence(clusters[c]), t.id});
    }
  }
  for (std::size_t s = 0; s < states_.size(); ++s) {
    TrackState& state = states_[s];
    tracks_.push_back(state.track);
    if (state.track.moving || state.memory.empty()) continue;
    // Remembered points not part of this scan, ordered round the track's centroid, split into
    // runs at gaps, each run into pieces pushed away from where each point was seen.
    std::vector<const Remembered*> old;
    for (const Remembered& r : state.memory) {
      if (r.seen_s < time_s || !seen_now[s]) old.push_back(&r);
    }
    if (old.empty()) continue;
    const Vec2 c = state.track.centroid_m;
    std::sort(old.begin(), old.end(), [&](const Remembered* a, const Remembered* b) {
      return std::atan2(a->point_m.y() - c.y(), a->point_m.x() - c.x()) <
             std::atan2(b->point_m.y() - c.y(), b->point_m.x() - c.x());
    });
    std::vector<Vec2> points;
    std::vector<Vec2> viewpoints;
    double oldest = time_s;
    const auto flush = [&] {
      if (!points.empty()) {
        const double confidence = std::max(0.05, 1.0 - (time_s - oldest) / params_.memory_s);
        for (geometry::Polygon& piece : boundary_pieces(points, viewpoints, params_.clusters)) {
          estimates_.push_back(
              {std::move(piece), Vec2::Zero(), noise_bound + cell, confidence, state.track.id});
        }
      }
      points.clear();
      viewpoints.clear();
      oldest = time_s;
    };
    for (std::size_t i = 0; i < old.size(); ++i) {
      if (i > 0 &&
          (old[i]->point_m - old[i - 1]->point_m).norm() > 4.0 * cell + params_.clusters.jump_m) {
        flush();
      }
      points.push_back(old[i]->point_m);
      viewpoints.push_back(old[i]->viewpoint_m);
      oldest = std::min(oldest, old[i]->seen_s);
    }
    flush();
  }
}

}  // namespace safeform::perception
