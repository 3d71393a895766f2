#pragma once
/// @file
/// Planar vector and pose types. World frame W unless a name says otherwise; SI units.

#include <Eigen/Core>
#include <cmath>

namespace safeform {

/// A 2D vector (a point or a direction) [m, m/s, ... as the name says].
using Vec2 = Eigen::Vector2d;

/// Rigid planar transform X_AB: the pose of frame B expressed in frame A.
struct Pose2 {
  Vec2 position_m = Vec2::Zero();  ///< origin of B in A [m]
  double heading_rad = 0.0;        ///< rotation from A's x-axis to B's x-axis [rad], CCW positive

  /// Rotates a vector expressed in B into A (no translation).
  [[nodiscard]] Vec2 rotate(const Vec2& v_B) const {
    const double c = std::cos(heading_rad);
    const double s = std::sin(heading_rad);
    return {c * v_B.x() - s * v_B.y(), s * v_B.x() + c * v_B.y()};
  }

  /// Maps a point expressed in B to A: p_A = R_AB p_B + position_m.
  [[nodiscard]] Vec2 transform(const Vec2& p_B) const { return rotate(p_B) + position_m; }
};

/// 2D cross product (z-component of a × b).
[[nodiscard]] inline double cross(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

/// The vector rotated by +90° (CCW).
[[nodiscard]] inline Vec2 perp(const Vec2& v) {
  return {-v.y(), v.x()};
}

}  // namespace safeform
