#include "safeform/core/angles.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace safeform {

double wrap_angle(double angle_rad) {
  if (!std::isfinite(angle_rad)) return angle_rad;
  const double two_pi = 2.0 * std::numbers::pi;
  double wrapped = std::remainder(angle_rad, two_pi);  // in [−π, π]
  if (wrapped <= -std::numbers::pi) wrapped += two_pi;
  return wrapped;
}

double approximate_atan2(double y, double x) {
  const double ax = std::abs(x);
  const double ay = std::abs(y);
  const double big = std::max(ax, ay);
  if (!(big > 0.0)) return 0.0;
  const double z = std::min(ax, ay) / big;  // in [0, 1]
  const double z2 = z * z;
  // atan(z) on [0, 1], a weighted least-squares fit of odd powers to near-minimax error.
  double angle =
      z *
      (0.99986633 + z2 * (-0.33030476 + z2 * (0.18015919 + z2 * (-0.08515618 + z2 * 0.02084503))));
  if (ay > ax) angle = 0.5 * std::numbers::pi - angle;
  if (x < 0.0) angle = std::numbers::pi - angle;
  return y < 0.0 ? -angle : angle;
}

}  // namespace safeform
