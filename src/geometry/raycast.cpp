#include "safeform/geometry/raycast.hpp"

#include <cmath>
#include <limits>

#include "safeform/core/error.hpp"

namespace safeform::geometry {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Smallest t in [0, best_t) where the ray crosses one of the polygon's edges, or best_t.
double first_edge_crossing(const Polygon& polygon, const Vec2& origin, const Vec2& direction,
                           double best_t) {
  const std::vector<Vec2>& v = polygon.vertices();
  for (std::size_t i = 0, n = v.size(); i < n; ++i) {
    const Vec2& a = v[i];
    const Vec2 edge = v[i + 1 == n ? 0 : i + 1] - a;
    const double denominator = cross(direction, edge);
    if (denominator == 0.0) continue;  // parallel: a grazing ray meets the neighbouring edges
    const Vec2 to_start = a - origin;
    const double t = cross(to_start, edge) / denominator;
    const double s = cross(to_start, direction) / denominator;
    if (t >= 0.0 && t < best_t && s >= 0.0 && s <= 1.0) best_t = t;
  }
  return best_t;
}

// Smallest t ≥ 0 where the ray crosses the disc's circle, or +inf.
double disc_crossing(const Disc& disc, const Vec2& origin, const Vec2& direction) {
  const Vec2 offset = origin - disc.center_m;
  const double half_b = offset.dot(direction);
  const double c = offset.squaredNorm() - disc.radius_m * disc.radius_m;
  const double discriminant = half_b * half_b - c;
  if (discriminant < 0.0) return kInf;
  const double root = std::sqrt(discriminant);
  if (const double near = -half_b - root; near >= 0.0) return near;
  if (const double far = -half_b + root; far >= 0.0) return far;
  return kInf;
}

}  // namespace

namespace {

// The unit direction of a ray, after the checks cast_ray documents.
Vec2 unit_direction(const Vec2& direction, double max_range_m) {
  const double length = direction.norm();
  if (!(length > 0.0) || !std::isfinite(length)) {
    throw Error("cast_ray: the ray direction must be a finite, non-zero vector");
  }
  if (!(max_range_m >= 0.0)) throw Error("cast_ray: max_range_m must be >= 0");
  return direction / length;
}

}  // namespace

std::optional<RayHit> cast_ray(const Vec2& origin_m, const Vec2& direction, double max_range_m,
                               std::span<const Polygon> polygons, std::span<const Disc> discs) {
  const Vec2 unit = unit_direction(direction, max_range_m);
  const Vec2 inverse(1.0 / unit.x(), 1.0 / unit.y());

  std::optional<RayHit> hit;
  double best_t = std::nextafter(max_range_m, kInf);  // hits at exactly max_range_m count
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    double t_enter = 0.0;
    double t_exit = 0.0;
    if (!polygons[i].bounds().ray_overlap(origin_m, inverse, best_t, t_enter, t_exit)) continue;
    const double t = first_edge_crossing(polygons[i], origin_m, unit, best_t);
    if (t < best_t) {
      best_t = t;
      hit = RayHit{t, ShapeKind::Polygon, i};
    }
  }
  for (std::size_t i = 0; i < discs.size(); ++i) {
    const double t = disc_crossing(discs[i], origin_m, unit);
    if (t < best_t) {
      best_t = t;
      hit = RayHit{t, ShapeKind::Disc, i};
    }
  }
  return hit;
}

bool ray_blocked(const Vec2& origin_m, const Vec2& direction, double max_range_m,
                 std::span<const Polygon> polygons, std::span<const Disc> discs) {
  const Vec2 unit = unit_direction(direction, max_range_m);
  const double limit = std::nextafter(max_range_m, kInf);  // as cast_ray's range
  for (const Disc& disc : discs) {
    if (disc_crossing(disc, origin_m, unit) < limit) return true;
  }
  const Vec2 inverse(1.0 / unit.x(), 1.0 / unit.y());
  for (const Polygon& polygon : polygons) {
    double t_enter = 0.0;
    double t_exit = 0.0;
    if (polygon.bounds().ray_overlap(origin_m, inverse, limit, t_enter, t_exit) &&
        first_edge_crossing(polygon, origin_m, unit, limit) < limit) {
      return true;
    }
  }
  return false;
}

}  // namespace safeform::geometry
