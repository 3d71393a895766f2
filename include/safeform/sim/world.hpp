#pragma once
/// @file
/// Ground truth of the simulator: moving polygonal obstacles and robot dynamics.

#include <span>
#include <variant>
#include <vector>

#include "safeform/core/types.hpp"
#include "safeform/geometry/polygon.hpp"

namespace safeform::sim {

// Each motion gives the translation from the start pose at time t and its derivative.

/// An obstacle that never moves.
struct Fixed {
  /// Translation at t [m]: none.
  [[nodiscard]] Vec2 offset_m(double /*t_s*/) const { return Vec2::Zero(); }
  /// Velocity at t [m/s]: none.
  [[nodiscard]] Vec2 velocity_at(double /*t_s*/) const { return Vec2::Zero(); }
  /// Acceleration: zero [m/s²].
  [[nodiscard]] Vec2 acceleration_at(double /*t_s*/) const { return Vec2::Zero(); }
};

/// Translation at constant velocity.
struct ConstantVelocity {
  Vec2 velocity_mps = Vec2::Zero();  ///< [m/s]
  /// Translation at t [m].
  [[nodiscard]] Vec2 offset_m(double t_s) const { return t_s * velocity_mps; }
  /// Velocity at t [m/s].
  [[nodiscard]] Vec2 velocity_at(double /*t_s*/) const { return velocity_mps; }
  /// Acceleration: zero [m/s²].
  [[nodiscard]] Vec2 acceleration_at(double /*t_s*/) const { return Vec2::Zero(); }
};

/// Translation along a closed polyline of waypoints at constant speed, starting at the first
/// waypoint; offsets are relative to the first waypoint.
struct WaypointLoop {
  std::vector<Vec2> waypoints_m;  ///< ≥ 2 points, consecutive ones distinct [m]
  double speed_mps = 0.1;         ///< [m/s], > 0
  /// Translation at t [m].
  [[nodiscard]] Vec2 offset_m(double t_s) const;
  /// Velocity at t [m/s].
  [[nodiscard]] Vec2 velocity_at(double t_s) const;
  /// Acceleration between waypoints: zero (the turns are instantaneous) [m/s²].
  [[nodiscard]] Vec2 acceleration_at(double /*t_s*/) const { return Vec2::Zero(); }
};

/// Sinusoidal translation offset(t) = amplitude·sin(2πt/period + phase)·axis.
struct Oscillation {
  Vec2 axis = Vec2::UnitX();  ///< direction (normalised here)
  double amplitude_m = 0.1;   ///< [m], ≥ 0
  double period_s = 10.0;     ///< [s], > 0
  double phase_rad = 0.0;     ///< [rad]
  /// Translation at t [m].
  [[nodiscard]] Vec2 offset_m(double t_s) const;
  /// Velocity at t [m/s].
  [[nodiscard]] Vec2 velocity_at(double t_s) const;
  /// Acceleration at t [m/s²].
  [[nodiscard]] Vec2 acceleration_at(double t_s) const;
};

/// How an obstacle moves.
using Motion = std::variant<Fixed, ConstantVelocity, WaypointLoop, Oscillation>;

/// A rigid polygon translating with a known motion. Its pose and velocity are ground truth.
class MovingObstacle {
 public:
  /// `shape_at_start` is the outline at t = 0 [m].
  /// @throws safeform::Error for an invalid motion (see each motion's field docs).
  MovingObstacle(geometry::Polygon shape_at_start, Motion motion);

  /// Translation from the start pose at time t [m].
  [[nodiscard]] Vec2 offset_m(double t_s) const;
  /// Velocity at time t [m/s].
  [[nodiscard]] Vec2 velocity_mps(double t_s) const;
  /// Acceleration at time t [m/s²].
  [[nodiscard]] Vec2 acceleration_mps2(double t_s) const;
  /// Outline at time t [m].
  [[nodiscard]] geometry::Polygon shape_at(double t_s) const;
  /// Outline at time t, written into `out` in its storage [m].
  void shape_at(double t_s, geometry::Polygon& out) const;
  /// Outline at t = 0 [m].
  [[nodiscard]] const geometry::Polygon& shape_at_start() const { return shape_; }
  /// True for a Fixed motion.
  [[nodiscard]] bool is_static() const { return std::holds_alternative<Fixed>(motion_); }

 private:
  geometry::Polygon shape_;
  Motion motion_;
};

/// The Robotarium's differential-drive limits and the near-identity mapping's look-ahead.
struct UnicycleParams {
  double projection_distance_m = 0.05;  ///< ℓ of the si→uni mapping [m], > 0
  double wheel_radius_m = 0.016;        ///< [m], > 0
  double axle_length_m = 0.105;         ///< [m], > 0
  double max_wheel_speed_radps = 12.5;  ///< per-wheel clip [rad/s], > 0
};

/// Robot motion models.
enum class Dynamics { SingleIntegrator, Unicycle };

/// Advances a pose by one step under a velocity command for the controlled point.
/// SingleIntegrator: the point is the position; p += dt·u, exact.
/// Unicycle: the point is ℓ ahead of the axle centre; u maps to (v, ω) by the near-identity
/// mapping, each wheel speed is clipped to ±max_wheel_speed, and the clipped (v, ω) is integrated
/// exactly along its arc over dt.
/// @returns the velocity the controlled point actually moved with, averaged over the step [m/s].
Vec2 advance(Dynamics dynamics, const UnicycleParams& unicycle, double dt_s,
             const Vec2& command_mps, Pose2& pose);

/// Every obstacle's outline at time t into `out`, one per obstacle in order, in its storage: no
/// allocation after the first call, which sizes it [m].
void shapes_at(std::span<const MovingObstacle> obstacles, double t_s,
               std::vector<geometry::Polygon>& out);

/// The point a controller steers: the position, or for a unicycle the look-ahead point.
[[nodiscard]] Vec2 controlled_point(Dynamics dynamics, const UnicycleParams& unicycle,
                                    const Pose2& pose);

}  // namespace safeform::sim
