#include "safeform/perception/tracker.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "safeform/core/error.hpp"

namespace safeform::perception {
namespace {

/// Variance floor of a point-to-line residual [m²], so that noise-free scans do not give the
/// filter infinite information.
constexpr double kRegistrationNoiseFloorM2 = 0.002 * 0.002;

/// Variance of a new track's position [m²]: its model frame is placed at its first centroid, and
/// its model is expressed in that frame, so the position is known by construction.
constexpr double kOriginVarianceM2 = 1e-8;

/// A scan registers against a track's model only if at least this fraction of its returns match.
constexpr double kMinMatchedFraction = 0.3;

/// The registration measures a direction only if its normals constrain it at least this fraction
/// as much as the best-constrained direction.
constexpr double kMinRelativeSupport = 0.1;

using Cell = std::pair<double, double>;

/// The cell holding `point_m` in a grid of `cell_m` squares.
Cell cell_of(const Vec2& point_m, double cell_m) {
  return {std::floor(point_m.x() / cell_m), std::floor(point_m.y() / cell_m)};
}

/// Adds `item` (in `cell`) to `items`, replacing the item already in that cell: one item per cell,
/// the newest kept. `cells` holds the cell of each of `items` and is kept in step.
template <class Item>
void keep_newest_in_cell(std::vector<Item>& items, std::vector<Cell>& cells, const Item& item,
                         const Cell& cell) {
  const auto same = std::find(cells.begin(), cells.end(), cell);
  if (same != cells.end()) {
    items[static_cast<std::size_t>(same - cells.begin())] = item;
  } else {
    items.push_back(item);
    cells.push_back(cell);
  }
}

/// Mean of the returns: where a track is looked for in the next scan.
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
  require_parameter(registration_gate_m > 0.0, "perception", "registration_gate_m", "> 0");
  require_parameter(normal_radius_m > 0.0, "perception", "normal_radius_m", "> 0");
  require_parameter(min_registration_points >= 1, "perception", "min_registration_points", ">= 1");
  require_parameter(model_cell_m > 0.0, "perception", "model_cell_m", "> 0");
  require_parameter(centroid_sigma_m > 0.0, "perception", "centroid_sigma_m", "> 0");
  require_parameter(centroid_gate_m > 0.0, "perception", "centroid_gate_m", "> 0");
  require_parameter(jerk_density > 0.0, "perception", "jerk_density", "> 0");
  require_parameter(initial_velocity_sigma_mps > 0.0, "perception", "initial_velocity_sigma_mps",
                    "> 0");
  require_parameter(initial_acceleration_sigma_mps2 > 0.0, "perception",
                    "initial_acceleration_sigma_mps2", "> 0");
  require_parameter(static_confirm_s >= 0.0, "perception", "static_confirm_s", ">= 0");
  require_parameter(static_speed_mps >= 0.0, "perception", "static_speed_mps", ">= 0");
  require_parameter(min_updates_moving >= 1, "perception", "min_updates_moving", ">= 1");
  require_parameter(memory_s > 0.0, "perception", "memory_s", "> 0");
  require_parameter(memory_cell_m > 0.0, "perception", "memory_cell_m", "> 0");
}

ObstacleTracker::ObstacleTracker(const TrackerParams& params, double range_noise_m)
    : params_(params), range_noise_m_(range_noise_m) {
  params_.validate();
  if (!(range_noise_m >= 0.0)) throw Error("perception: range noise must be >= 0");
  const double noise_bound_m = params_.clusters.noise_sigmas * range_noise_m;
  if (!(params_.clusters.split_tolerance_m > noise_bound_m)) {
    throw Error(fmt::format(
        "perception parameter split_tolerance_m ({} m) must exceed the noise bound noise_sigmas·σ "
        "({} m), or noisy faces break into slivers",
        params_.clusters.split_tolerance_m, noise_bound_m));
  }
}

std::vector<ObstacleTracker::Surfel> ObstacleTracker::surfels(const std::vector<Vec2>& points,
                                                              double time_s) const {
  // The normal of each inner return is the minor axis of the returns within normal_radius_m of it
  // along the boundary.
  std::vector<Surfel> out;
  const double radius = params_.normal_radius_m;
  for (std::size_t j = 1; j + 1 < points.size(); ++j) {
    std::size_t first = j;
    while (first > 0 && (points[first - 1] - points[j]).norm() <= radius) --first;
    std::size_t last = j;
    while (last + 1 < points.size() && (points[last + 1] - points[j]).norm() <= radius) ++last;
    if (last - first < 2) continue;
    Vec2 mean = Vec2::Zero();
    for (std::size_t i = first; i <= last; ++i) mean += points[i];
    mean /= static_cast<double>(last - first + 1);
    double xx = 0.0;
    double xy = 0.0;
    double yy = 0.0;
    for (std::size_t i = first; i <= last; ++i) {
      const Vec2 d = points[i] - mean;
      xx += d.x() * d.x();
      xy += d.x() * d.y();
      yy += d.y() * d.y();
    }
    const double angle = 0.5 * std::atan2(2.0 * xy, xx - yy);  // principal axis
    out.push_back({points[j], Vec2(-std::sin(angle), std::cos(angle)), time_s});
  }
  return out;
}

void ObstacleTracker::predict(TrackState& state, double dt_s) const {
  Matrix6d f = Matrix6d::Identity();
  const Eigen::Matrix2d i2 = Eigen::Matrix2d::Identity();
  f.block<2, 2>(0, 2) = dt_s * i2;
  f.block<2, 2>(0, 4) = 0.5 * dt_s * dt_s * i2;
  f.block<2, 2>(2, 4) = dt_s * i2;
  // White jerk of density q.
  const double q = params_.jerk_density;
  const double t2 = dt_s * dt_s;
  const double t3 = t2 * dt_s;
  Eigen::Matrix3d block;
  block << t3 * t2 / 20.0, t2 * t2 / 8.0, t3 / 6.0, t2 * t2 / 8.0, t3 / 3.0, t2 / 2.0, t3 / 6.0,
      t2 / 2.0, dt_s;
  Matrix6d noise;
  for (Eigen::Index r = 0; r < 3; ++r) {
    for (Eigen::Index c = 0; c < 3; ++c) noise.block<2, 2>(2 * r, 2 * c) = q * block(r, c) * i2;
  }
  state.state = f * state.state;
  state.covariance = f * state.covariance * f.transpose() + noise;
}

ObstacleTracker::Registration ObstacleTracker::correct(TrackState& state,
                                                       const std::vector<Vec2>& points,
                                                       const Vec2& centroid_shift_m,
                                                       double dt_s) const {
  const Vec2 predicted = state.state.head<2>();
  // Each matched return measures the normal offset with the noise of two returns (the scan's and
  // the model's).
  const double noise_m2 = 2.0 * range_noise_m_ * range_noise_m_ + kRegistrationNoiseFloorM2;
  const Eigen::Matrix2d position_information = state.covariance.topLeftCorner<2, 2>().inverse();
  // Point-to-line normal equations a·Δ = b for the correction Δ of the predicted position,
  // re-matched a few times (ICP). Each match uses the most probable Δ so far, given the
  // prediction's uncertainty, so that a direction the normals barely constrain stays put.
  Vec2 correction = Vec2::Zero();
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
  Vec2 b = Vec2::Zero();
  const bool registrable =
      !state.model.empty() && static_cast<int>(points.size()) >= params_.min_registration_points;
  for (int iteration = 0; registrable && iteration < 3; ++iteration) {
    Eigen::Matrix2d a_next = Eigen::Matrix2d::Zero();
    Vec2 b_next = Vec2::Zero();
    int matched = 0;
    for (const Vec2& point : points) {
      const Vec2 local = point - predicted - correction;
      const Surfel* nearest = nullptr;
      double nearest_squared = params_.registration_gate_m * params_.registration_gate_m;
      for (const Surfel& s : state.model) {
        const Vec2 d = local - s.point_m;
        if (std::abs(d.x()) > params_.registration_gate_m) continue;  // cheap reject first
        const double squared = d.squaredNorm();
        if (squared <= nearest_squared) {
          nearest_squared = squared;
          nearest = &s;
        }
      }
      if (nearest == nullptr) continue;
      const Vec2& n = nearest->normal;
      a_next += n * n.transpose();
      b_next += n * n.dot(point - predicted - nearest->point_m);
      ++matched;
    }
    if (matched < params_.min_registration_points ||
        matched < kMinMatchedFraction * static_cast<double>(points.size())) {
      if (iteration == 0) return Registration::Mismatch;
      break;  // the previous match stands
    }
    // A principal direction constrained far less than the best one is left out: on a flat face
    // it is the face's own direction, which only the normals' noise seems to measure.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> principal(a_next);
    const double strongest = principal.eigenvalues()[1];
    a.setZero();
    b.setZero();
    for (int k = 0; k < 2; ++k) {
      const double lambda = principal.eigenvalues()[k];
      if (lambda < kMinRelativeSupport * strongest) continue;
      const Vec2 e = principal.eigenvectors().col(k);
      a += lambda * e * e.transpose();
      b += e * e.dot(b_next);
    }
    correction = (a / noise_m2 + position_information).ldlt().solve(b / noise_m2);
    if (correction.norm() > params_.registration_gate_m) return Registration::Mismatch;
  }
  const Eigen::Matrix2d registration_information = a / noise_m2;
  Matrix6d information = state.covariance.inverse();
  Vector6d information_vector = information * state.state;
  information.topLeftCorner<2, 2>() += registration_information;
  information_vector.head<2>() += (a * predicted + b) / noise_m2;
  // The centroid's shift since the last scan measures the mean velocity v − a·dt/2 in every
  // direction, but coarsely, and biased when what is in view changes. It is weighed in only where
  // the registration is weak (along a flat face, or for a small cluster), each principal
  // direction by c / (c + λ) for the centroid's information c, so that it bounds the drift of
  // directions the surface leaves unobserved. Jumps (merges, splits) are left out.
  Eigen::Matrix<double, 2, 6> mean_velocity = Eigen::Matrix<double, 2, 6>::Zero();
  mean_velocity.block<2, 2>(0, 2).setIdentity();
  mean_velocity.block<2, 2>(0, 4) = -0.5 * dt_s * Eigen::Matrix2d::Identity();
  const Vec2 predicted_shift = dt_s * (mean_velocity * state.state);
  if (dt_s > 0.0 && (centroid_shift_m - predicted_shift).norm() <= params_.centroid_gate_m) {
    const double c = 1.0 / (params_.centroid_sigma_m * params_.centroid_sigma_m);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> principal(registration_information);
    Eigen::Matrix2d weight = Eigen::Matrix2d::Zero();  // on the shift [1/m²]
    for (int k = 0; k < 2; ++k) {
      const Vec2 e = principal.eigenvectors().col(k);
      const double lambda = std::max(0.0, principal.eigenvalues()[k]);
      weight += c * c / (c + lambda) * e * e.transpose();
    }
    const Eigen::Matrix2d velocity_weight = dt_s * dt_s * weight;  // on the mean velocity
    information += mean_velocity.transpose() * velocity_weight * mean_velocity;
    information_vector += mean_velocity.transpose() * velocity_weight * (centroid_shift_m / dt_s);
  }
  state.covariance = information.inverse();
  state.state = state.covariance * information_vector;
  return a.isZero() ? Registration::Unmeasured : Registration::Measured;
}

void ObstacleTracker::restart(TrackState& state, const Vec2& centroid_m,
                              const std::vector<Surfel>& seen, double time_s) {
  state.state.setZero();
  state.state.head<2>() = centroid_m;
  const double sv = params_.initial_velocity_sigma_mps;
  const double sa = params_.initial_acceleration_sigma_mps2;
  Vector6d variances;
  variances << kOriginVarianceM2, kOriginVarianceM2, sv * sv, sv * sv, sa * sa, sa * sa;
  state.covariance = variances.asDiagonal();
  state.model.clear();
  remember_surface(state, seen, time_s);
}

void ObstacleTracker::remember_surface(TrackState& state, const std::vector<Surfel>& seen,
                                       double time_s) {
  const Vec2 origin = state.state.head<2>();
  const double cell = params_.model_cell_m;
  cell_scratch_.clear();
  for (const Surfel& m : state.model) cell_scratch_.push_back(cell_of(m.point_m, cell));
  for (const Surfel& s : seen) {
    const Surfel local{s.point_m - origin, s.normal, s.seen_s};
    keep_newest_in_cell(state.model, cell_scratch_, local, cell_of(local.point_m, cell));
  }
  std::erase_if(state.model, [&](const Surfel& m) { return time_s - m.seen_s > params_.memory_s; });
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
    const std::vector<Vec2>& points = clusters[c].points_m;
    const std::vector<Surfel> seen = surfels(points, time_s);
    if (cluster_state[c] < 0) {  // a new track
      TrackState fresh;
      fresh.track = {next_id_++, centres[c], Vec2::Zero(), Vec2::Zero(), 1, time_s, false, time_s};
      restart(fresh, centres[c], seen, time_s);
      cluster_state[c] = static_cast<int>(states_.size());
      states_.push_back(std::move(fresh));
      continue;
    }
    TrackState& state = states_[static_cast<std::size_t>(cluster_state[c])];
    Track& t = state.track;
    const double dt = time_s - t.last_seen_s;
    predict(state, dt);
    if (correct(state, points, centres[c] - t.centroid_m, dt) == Registration::Mismatch) {
      // The scan no longer fits the model (the motion estimate ran off, or the outline changed):
      // start the model and the motion estimate again from this scan.
      restart(state, centres[c], seen, time_s);
    }
    if (const double speed = state.state.segment<2>(2).norm(); speed > params_.max_speed_mps) {
      state.state.segment<2>(2) *= params_.max_speed_mps / speed;
    }
    remember_surface(state, seen, time_s);
    t.centroid_m = centres[c];
    t.velocity_mps = state.state.segment<2>(2);
    t.acceleration_mps2 = state.state.segment<2>(4);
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
    cell_scratch_.clear();
    for (const Remembered& r : state.memory) cell_scratch_.push_back(cell_of(r.point_m, cell));
    for (const Vec2& p : clusters[c].points_m) {
      keep_newest_in_cell(state.memory, cell_scratch_, Remembered{p, sensor, time_s},
                          cell_of(p, cell));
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
      estimates_.push_back({std::move(piece), t.moving ? t.velocity_mps : Vec2::Zero(),
                            t.moving ? t.acceleration_mps2 : Vec2::Zero(), margin,
                            cluster_confidence(clusters[c]), t.id});
    }
  }
  for (std::size_t s = 0; s < states_.size(); ++s) {
    TrackState& state = states_[s];
    tracks_.push_back(state.track);
    if (state.track.moving || state.memory.empty()) continue;
    // Remembered points not part of this scan, ordered round the track's centroid, split into
    // runs at gaps, each run into pieces pushed away from where each point was seen.
    const Vec2 c = state.track.centroid_m;
    std::vector<std::pair<double, const Remembered*>> by_angle;  // (bearing from c, point)
    for (const Remembered& r : state.memory) {
      if (r.seen_s < time_s || !seen_now[s]) {
        by_angle.emplace_back(std::atan2(r.point_m.y() - c.y(), r.point_m.x() - c.x()), &r);
      }
    }
    if (by_angle.empty()) continue;
    std::sort(by_angle.begin(), by_angle.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<Vec2> points;
    std::vector<Vec2> viewpoints;
    double oldest = time_s;
    const auto flush = [&] {
      if (!points.empty()) {
        const double confidence = std::max(0.05, 1.0 - (time_s - oldest) / params_.memory_s);
        for (geometry::Polygon& piece : boundary_pieces(points, viewpoints, params_.clusters)) {
          estimates_.push_back({std::move(piece), Vec2::Zero(), Vec2::Zero(), noise_bound + cell,
                                confidence, state.track.id});
        }
      }
      points.clear();
      viewpoints.clear();
      oldest = time_s;
    };
    for (std::size_t i = 0; i < by_angle.size(); ++i) {
      const Remembered& r = *by_angle[i].second;
      if (i > 0 && (r.point_m - by_angle[i - 1].second->point_m).norm() >
                       4.0 * cell + params_.clusters.jump_m) {
        flush();
      }
      points.push_back(r.point_m);
      viewpoints.push_back(r.viewpoint_m);
      oldest = std::min(oldest, r.seen_s);
    }
    flush();
  }
}

}  // namespace safeform::perception
