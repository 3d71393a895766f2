#pragma once
/// @file
/// The speed limit the controllers impose: the regular octagon inscribed in ‖u‖ ≤ v_max, as
/// kSpeedFaces rows aᵀu ≥ b.

#include "safeform/core/types.hpp"

namespace safeform::control {

/// Faces of the speed octagon.
inline constexpr int kSpeedFaces = 8;

/// One face of the speed octagon as the row normalᵀu ≥ bound.
struct SpeedFace {
  Vec2 normal;   ///< −(cos θ_k, sin θ_k), θ_k = 2πk / kSpeedFaces
  double bound;  ///< −v_max cos(π / kSpeedFaces) [m/s]
};

/// Face k, 0 ≤ k < kSpeedFaces, of the octagon inscribed in ‖u‖ ≤ max_speed_mps, turned by
/// `rotation_rad` (its normals at θ_k + rotation).
[[nodiscard]] SpeedFace speed_face(int k, double max_speed_mps, double rotation_rad = 0.0);

/// The rotation of speed_face that puts a vertex of the octagon along `direction_rad`, so that
/// the full v_max is allowed that way [rad].
[[nodiscard]] double speed_rotation_toward(double direction_rad);

}  // namespace safeform::control
