#pragma once
/// @file
/// Angle helpers [rad].

namespace safeform {

/// Wraps an angle to the half-open interval (−π, π] [rad]. Non-finite input is returned unchanged.
[[nodiscard]] double wrap_angle(double angle_rad);

/// Largest error of approximate_atan2 [rad] (the polynomial's is below 1.2e-5).
inline constexpr double kApproximateAtan2ErrorRad = 2e-5;

/// atan2(y, x) in [−π, π] to within kApproximateAtan2ErrorRad, for finite y and x not both 0
/// (0 then): a ninth-order odd polynomial on the octant, several times cheaper than std::atan2.
/// For bounds that tolerate the error, such as which beams of a scan can pass near a point.
[[nodiscard]] double approximate_atan2(double y, double x);

}  // namespace safeform
