#include "safeform/control/speed_limit.hpp"

#include <cmath>
#include <numbers>

namespace safeform::control {

SpeedFace speed_face(int k, double max_speed_mps) {
  const double angle = 2.0 * std::numbers::pi * k / kSpeedFaces;
  return {Vec2(-std::cos(angle), -std::sin(angle)),
          -max_speed_mps * std::cos(std::numbers::pi / kSpeedFaces)};
}

}  // namespace safeform::control
