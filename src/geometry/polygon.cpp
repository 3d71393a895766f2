#include "safeform/geometry/polygon.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "safeform/core/error.hpp"
#include "safeform/geometry/convex_hull.hpp"

namespace safeform::geometry {
namespace {

// The area of a convex hull's vertices as a polygon, or nothing for fewer than three vertices or
// an area of at most `min_area_m2` [m²].
std::optional<double> hull_area_m2(const std::vector<Vec2>& hull, double min_area_m2) {
  if (hull.size() < 3) return std::nullopt;
  const double area_m2 = 0.5 * twice_signed_area(hull);
  if (!(area_m2 > min_area_m2)) return std::nullopt;
  return area_m2;
}

// Distance from a line, relative to the polygon's size, below which vertices count as collinear.
constexpr double kRelativeCollinearity = 1e-12;

double orientation(const Vec2& a, const Vec2& b, const Vec2& c) {
  return cross(b - a, c - a);
}

// True when c, known to be collinear with segment [a, b], lies within it.
bool within_segment_box(const Vec2& a, const Vec2& b, const Vec2& c) {
  return std::min(a.x(), b.x()) <= c.x() && c.x() <= std::max(a.x(), b.x()) &&
         std::min(a.y(), b.y()) <= c.y() && c.y() <= std::max(a.y(), b.y());
}

std::string edge_name(std::size_t i, std::size_t n) {
  return fmt::format("edge {} (vertex {} to {})", i, i, (i + 1) % n);
}

void validate(const std::vector<Vec2>& v) {
  const std::size_t n = v.size();
  if (n < 3) throw Error(fmt::format("polygon has {} vertices; at least 3 are needed", n));
  for (std::size_t i = 0; i < n; ++i) {
    if (!v[i].allFinite()) {
      throw Error(fmt::format("polygon vertex {} ({}, {}) is not finite", i, v[i].x(), v[i].y()));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    if (v[i] == v[j]) {
      throw Error(fmt::format(
          "polygon vertices {} and {} coincide at ({}, {}), a zero-length edge (the ring closes "
          "implicitly: do not repeat the first vertex at the end)",
          i, j, v[i].x(), v[i].y()));
    }
  }
  // Collinear when every vertex lies within 1e-12 of the polygon's size from the line through
  // vertex 0 and the vertex farthest from it.
  const Vec2& origin = v[0];
  const Vec2& far = *std::max_element(v.begin(), v.end(), [&](const Vec2& a, const Vec2& b) {
    return (a - origin).squaredNorm() < (b - origin).squaredNorm();
  });
  const Vec2 axis = far - origin;
  const bool all_collinear = std::all_of(v.begin(), v.end(), [&](const Vec2& p) {
    return std::abs(cross(axis, p - origin)) <= kRelativeCollinearity * axis.squaredNorm();
  });
  if (all_collinear) {
    throw Error("polygon has zero area: its vertices are collinear (to 1e-12 of its size)");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = v[i];
    const Vec2& b = v[(i + 1) % n];
    const Vec2& c = v[(i + 2) % n];
    if (orientation(a, b, c) == 0 && (b - a).dot(c - b) < 0) {
      throw Error(fmt::format("polygon is self-intersecting: {} folds back over {} at vertex {}",
                              edge_name((i + 1) % n, n), edge_name(i, n), (i + 1) % n));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    // Edges i and j are neighbours when j = i + 1 or (i = 0, j = n − 1).
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;
      if (segments_touch(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n])) {
        throw Error(fmt::format("polygon is self-intersecting: {} meets {}", edge_name(i, n),
                                edge_name(j, n)));
      }
    }
  }
}

}  // namespace

bool segments_touch(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  const double o1 = orientation(p1, p2, q1);
  const double o2 = orientation(p1, p2, q2);
  const double o3 = orientation(q1, q2, p1);
  const double o4 = orientation(q1, q2, p2);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) {
    return true;
  }
  return (o1 == 0 && within_segment_box(p1, p2, q1)) ||
         (o2 == 0 && within_segment_box(p1, p2, q2)) ||
         (o3 == 0 && within_segment_box(q1, q2, p1)) || (o4 == 0 && within_segment_box(q1, q2, p2));
}

Aabb Aabb::around(const std::vector<Vec2>& points) {
  Aabb box{points.front(), points.front()};
  for (const Vec2& p : points) {
    box.min_m = box.min_m.cwiseMin(p);
    box.max_m = box.max_m.cwiseMax(p);
  }
  return box;
}

bool Aabb::ray_overlap(const Vec2& origin, const Vec2& inverse_direction, double max_t,
                       double& t_enter, double& t_exit) const {
  t_enter = 0.0;
  t_exit = max_t;
  for (int axis = 0; axis < 2; ++axis) {
    const double inv = inverse_direction[axis];
    if (std::isinf(inv)) {  // ray parallel to this slab
      if (origin[axis] < min_m[axis] || origin[axis] > max_m[axis]) return false;
      continue;
    }
    double t0 = (min_m[axis] - origin[axis]) * inv;
    double t1 = (max_m[axis] - origin[axis]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
    if (t_enter > t_exit) return false;
  }
  return true;
}

double twice_signed_area(const std::vector<Vec2>& ring) {
  double sum = 0.0;
  for (std::size_t i = 0, n = ring.size(); i < n; ++i) sum += cross(ring[i], ring[(i + 1) % n]);
  return sum;
}

Polygon::Polygon(std::vector<Vec2> vertices) : vertices_(std::move(vertices)) {
  validate(vertices_);
  const double twice_area = twice_signed_area(vertices_);
  if (twice_area < 0) std::reverse(vertices_.begin(), vertices_.end());
  area_m2_ = 0.5 * std::abs(twice_area);
  compute_derived();
}

Polygon::Polygon(Trusted /*unused*/, std::vector<Vec2> vertices, double area_m2)
    : vertices_(std::move(vertices)), area_m2_(area_m2) {
  compute_derived();
}

std::optional<Polygon> Polygon::hull_of(std::span<const Vec2> points_m, double min_area_m2) {
  return from_hull(convex_hull(points_m), min_area_m2);
}

bool Polygon::assign_hull_of(std::span<const Vec2> points_m, std::vector<Vec2>& hull_m,
                             std::vector<Vec2>& sorted_m, double min_area_m2) {
  convex_hull(points_m, hull_m, sorted_m);
  const std::optional<double> area_m2 = hull_area_m2(hull_m, min_area_m2);
  if (!area_m2) return false;
  vertices_.assign(hull_m.begin(), hull_m.end());
  area_m2_ = *area_m2;
  compute_derived();
  return true;
}

std::optional<Polygon> Polygon::from_hull(std::vector<Vec2> hull, double min_area_m2) {
  const std::optional<double> area_m2 = hull_area_m2(hull, min_area_m2);
  if (!area_m2) return std::nullopt;
  return Polygon(Trusted{}, std::move(hull), *area_m2);
}

void Polygon::compute_derived() {
  const std::size_t n = vertices_.size();
  edge_normals_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 edge = vertices_[(i + 1) % n] - vertices_[i];
    edge_normals_[i] = Vec2(edge.y(), -edge.x()).normalized();
  }
  bounds_ = Aabb::around(vertices_);
}

Polygon Polygon::transformed(const Pose2& X_AB) const {
  std::vector<Vec2> moved(vertices_.size());
  std::transform(vertices_.begin(), vertices_.end(), moved.begin(),
                 [&](const Vec2& p_B) { return X_AB.transform(p_B); });
  return {Trusted{}, std::move(moved), area_m2_};
}

void Polygon::assign_transformed(const Polygon& body_B, const Pose2& X_AB) {
  vertices_.resize(body_B.vertices_.size());
  std::transform(body_B.vertices_.begin(), body_B.vertices_.end(), vertices_.begin(),
                 [&](const Vec2& p_B) { return X_AB.transform(p_B); });
  area_m2_ = body_B.area_m2_;
  compute_derived();
}

bool Polygon::is_convex() const {
  const std::size_t n = vertices_.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (orientation(vertices_[i], vertices_[(i + 1) % n], vertices_[(i + 2) % n]) < 0.0) {
      return false;
    }
  }
  return true;
}

}  // namespace safeform::geometry
