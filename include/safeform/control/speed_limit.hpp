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

/// Face k, 0 ≤ k < kSpeedFaces, of the octagon inscribed in ‖u‖ ≤ max_speed_mps.
[[nodiscard]] SpeedFace speed_face(int k, double max_speed_mps);

}  // namespace safeform::control
