#include "safeform/geometry/signed_distance.hpp"

#include <algorithm>
#include <limits>

namespace safeform::geometry {

SignedDistance signed_distance(const Polygon& polygon, const Vec2& point_m) {
  const std::vector<Vec2>& v = polygon.vertices();
  const std::size_t n = v.size();
  double best_d2 = std::numeric_limits<double>::infinity();
  std::size_t best_edge = 0;
  double best_t = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = v[i];
    const Vec2 edge = v[i + 1 == n ? 0 : i + 1] - a;
    const double t = std::clamp((point_m - a).dot(edge) / edge.squaredNorm(), 0.0, 1.0);
    const double d2 = (point_m - (a + t * edge)).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best_edge = i;
      best_t = t;
    }
  }
  // The closest feature's normal: the edge normal in an edge's interior, otherwise the vertex's
  // pseudo-normal (sum of its edge normals). The sign of (p − closest)·normal is the inside test.
  const std::size_t next = best_edge + 1 == n ? 0 : best_edge + 1;
  Vec2 normal;
  if (best_t <= 0.0) {
    normal = polygon.edge_normal(best_edge == 0 ? n - 1 : best_edge - 1) +
             polygon.edge_normal(best_edge);
  } else if (best_t >= 1.0) {
    normal = polygon.edge_normal(best_edge) + polygon.edge_normal(next);
  } else {
    normal = polygon.edge_normal(best_edge);
  }
  SignedDistance out;
  out.closest_point_m = v[best_edge] + best_t * (v[next] - v[best_edge]);
  const Vec2 offset = point_m - out.closest_point_m;
  const double distance = std::sqrt(best_d2);
  const bool inside = offset.dot(normal) < 0.0;
  out.distance_m = inside ? -distance : distance;
  if (distance > 0.0) {
    out.gradient = (inside ? -offset : offset) / distance;
  } else {
    out.gradient = normal.normalized();
  }
  return out;
}

}  // namespace safeform::geometry
