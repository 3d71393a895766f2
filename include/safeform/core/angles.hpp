#pragma once
/// @file
/// Angle helpers [rad].

namespace safeform {

/// Wraps an angle to the half-open interval (−π, π] [rad]. Non-finite input is returned unchanged.
[[nodiscard]] double wrap_angle(double angle_rad);

}  // namespace safeform
