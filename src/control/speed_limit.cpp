#include "safeform/control/speed_limit.hpp"

#include <array>
#include <cmath>
#include <numbers>

namespace safeform::control {
namespace {

Vec2 face_normal(int k, double rotation_rad) {
  const double angle = rotation_rad + 2.0 * std::numbers::pi * k / kSpeedFaces;
  return {-std::cos(angle), -std::sin(angle)};
}

// The unturned octagon's normals, which every controller reads every step.
const std::array<Vec2, kSpeedFaces> unturned_normals = [] {
  std::array<Vec2, kSpeedFaces> normals;
  for (int k = 0; k < kSpeedFaces; ++k) normals[static_cast<std::size_t>(k)] = face_normal(k, 0.0);
  return normals;
}();

}  // namespace

SpeedFace speed_face(int k, double max_speed_mps, double rotation_rad) {
  const double bound = -max_speed_mps * std::cos(std::numbers::pi / kSpeedFaces);
  if (rotation_rad == 0.0 && k >= 0 && k < kSpeedFaces) {
    return {unturned_normals[static_cast<std::size_t>(k)], bound};
  }
  return {face_normal(k, rotation_rad), bound};
}

double speed_rotation_toward(double direction_rad) {
  return direction_rad + std::numbers::pi / kSpeedFaces;  // vertices lie halfway between normals
}

}  // namespace safeform::control
