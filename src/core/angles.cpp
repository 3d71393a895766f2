#include "safeform/core/angles.hpp"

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

}  // namespace safeform
