#include "safeform/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "safeform/core/angles.hpp"
#include "safeform/core/error.hpp"

namespace safeform::sim {
namespace {

double polyline_length(const std::vector<Vec2>& points) {
  double length = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    length += (points[(i + 1) % points.size()] - points[i]).norm();
  }
  return length;
}

// Where arc length s (wrapped into one lap) falls on the closed polyline: the leg it is on and how
// far along that leg.
struct LoopPosition {
  std::size_t leg = 0;
  double along_m = 0.0;
};
LoopPosition locate(const std::vector<Vec2>& w, double s) {
  const double lap_length_m = polyline_length(w);
  s = std::fmod(s, lap_length_m);
  if (s < 0.0) s += lap_length_m;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double length = (w[(i + 1) % w.size()] - w[i]).norm();
    if (s < length) return {i, s};
    s -= length;
  }
  return {0, 0.0};  // s equals the lap length up to rounding: back at the start
}

}  // namespace

MovingObstacle::MovingObstacle(geometry::Polygon shape_at_start, Motion motion)
    : shape_(std::move(shape_at_start)), motion_(std::move(motion)) {
  if (auto* loop = std::get_if<WaypointLoop>(&motion_)) {
    if (loop->waypoints_m.size() < 2) throw Error("waypoint motion needs at least 2 waypoints");
    for (std::size_t i = 0; i < loop->waypoints_m.size(); ++i) {
      if (!loop->waypoints_m[i].allFinite()) {
        throw Error("waypoint motion: waypoints must be finite");
      }
      if (loop->waypoints_m[i] == loop->waypoints_m[(i + 1) % loop->waypoints_m.size()]) {
        throw Error("waypoint motion: consecutive waypoints must differ");
      }
    }
    if (!(loop->speed_mps > 0.0)) throw Error("waypoint motion: speed_mps must be > 0");
  } else if (auto* wave = std::get_if<Oscillation>(&motion_)) {
    if (!(wave->axis.norm() > 0.0) || !wave->axis.allFinite()) {
      throw Error("oscillation motion: axis must be a finite non-zero vector");
    }
    wave->axis.normalize();
    if (!(wave->amplitude_m >= 0.0)) throw Error("oscillation motion: amplitude_m must be >= 0");
    if (!(wave->period_s > 0.0)) throw Error("oscillation motion: period_s must be > 0");
  } else if (auto* line = std::get_if<ConstantVelocity>(&motion_)) {
    if (!line->velocity_mps.allFinite()) {
      throw Error("constant-velocity motion: velocity must be finite");
    }
  }
}

Vec2 WaypointLoop::offset_m(double t_s) const {
  const LoopPosition at = locate(waypoints_m, speed_mps * t_s);
  const Vec2 leg = waypoints_m[(at.leg + 1) % waypoints_m.size()] - waypoints_m[at.leg];
  return waypoints_m[at.leg] + leg * (at.along_m / leg.norm()) - waypoints_m.front();
}

Vec2 WaypointLoop::velocity_at(double t_s) const {
  const LoopPosition at = locate(waypoints_m, speed_mps * t_s);
  return speed_mps *
         (waypoints_m[(at.leg + 1) % waypoints_m.size()] - waypoints_m[at.leg]).normalized();
}

Vec2 Oscillation::offset_m(double t_s) const {
  const double angle = 2.0 * std::numbers::pi * t_s / period_s + phase_rad;
  return amplitude_m * std::sin(angle) * axis;
}

Vec2 Oscillation::velocity_at(double t_s) const {
  const double omega = 2.0 * std::numbers::pi / period_s;
  return amplitude_m * omega * std::cos(omega * t_s + phase_rad) * axis;
}

Vec2 Oscillation::acceleration_at(double t_s) const {
  const double omega = 2.0 * std::numbers::pi / period_s;
  return -amplitude_m * omega * omega * std::sin(omega * t_s + phase_rad) * axis;
}

Vec2 MovingObstacle::offset_m(double t_s) const {
  return std::visit([&](const auto& m) { return m.offset_m(t_s); }, motion_);
}

Vec2 MovingObstacle::velocity_mps(double t_s) const {
  return std::visit([&](const auto& m) { return m.velocity_at(t_s); }, motion_);
}

Vec2 MovingObstacle::acceleration_mps2(double t_s) const {
  return std::visit([&](const auto& m) { return m.acceleration_at(t_s); }, motion_);
}

geometry::Polygon MovingObstacle::shape_at(double t_s) const {
  return shape_.transformed(Pose2{.position_m = offset_m(t_s), .heading_rad = 0.0});
}

void MovingObstacle::shape_at(double t_s, geometry::Polygon& out) const {
  out.assign_transformed(shape_, Pose2{.position_m = offset_m(t_s), .heading_rad = 0.0});
}

void shapes_at(std::span<const MovingObstacle> obstacles, double t_s,
               std::vector<geometry::Polygon>& out) {
  if (out.size() != obstacles.size()) {
    out.clear();
    for (const MovingObstacle& o : obstacles) out.push_back(o.shape_at_start());
  }
  for (std::size_t k = 0; k < obstacles.size(); ++k) obstacles[k].shape_at(t_s, out[k]);
}

Vec2 controlled_point(Dynamics dynamics, const UnicycleParams& unicycle, const Pose2& pose) {
  if (dynamics == Dynamics::SingleIntegrator) return pose.position_m;
  return pose.position_m + unicycle.projection_distance_m *
                               Vec2(std::cos(pose.heading_rad), std::sin(pose.heading_rad));
}

Vec2 advance(Dynamics dynamics, const UnicycleParams& unicycle, double dt_s,
             const Vec2& command_mps, Pose2& pose) {
  if (dynamics == Dynamics::SingleIntegrator) {
    pose.position_m += dt_s * command_mps;
    return command_mps;
  }
  const Vec2 before = controlled_point(dynamics, unicycle, pose);
  const double c = std::cos(pose.heading_rad);
  const double s = std::sin(pose.heading_rad);
  double v = c * command_mps.x() + s * command_mps.y();
  double omega = (-s * command_mps.x() + c * command_mps.y()) / unicycle.projection_distance_m;
  // Per-wheel saturation, as the Robotarium applies it.
  const double r = unicycle.wheel_radius_m;
  const double axle = unicycle.axle_length_m;
  const double limit = unicycle.max_wheel_speed_radps;
  const double right = std::clamp((2.0 * v + axle * omega) / (2.0 * r), -limit, limit);
  const double left = std::clamp((2.0 * v - axle * omega) / (2.0 * r), -limit, limit);
  v = r * (right + left) / 2.0;
  omega = r * (right - left) / axle;
  const double theta = pose.heading_rad;
  if (std::abs(omega) < 1e-9) {
    pose.position_m += dt_s * v * Vec2(c, s);
  } else {
    const double turned = theta + omega * dt_s;
    pose.position_m += (v / omega) * Vec2(std::sin(turned) - std::sin(theta),
                                          -(std::cos(turned) - std::cos(theta)));
  }
  pose.heading_rad = wrap_angle(theta + omega * dt_s);
  return (controlled_point(dynamics, unicycle, pose) - before) / dt_s;
}

}  // namespace safeform::sim
