#include "safeform/control/speed_limit.hpp"

#include <cmath>
#include <numbers>

namespace safeform::control {

SpeedFace speed_face(int k, double max_speed_mps, double rotation_rad) {
  const double angle = rotation_rad + 2.0 * std::numbers::pi * k / kSpeedFaces;
  return {Vec2(-std::cos(angle), -std::sin(angle)),
          -max_speed_mps * std::cos(std::numbers::pi / kSpeedFaces)};
}

double speed_rotation_toward(double direction_rad) {
  return direction_rad + std::numbers::pi / kSpeedFaces;  // vertices lie halfway between normals
}

}  // namespace safeform::control
