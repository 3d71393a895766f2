#pragma once
/// @file
/// Simple polygons (convex or not), stored counter-clockwise and validated at construction.

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "safeform/core/types.hpp"

namespace safeform::geometry {

/// Axis-aligned bounding box [m].
struct Aabb {
  Vec2 min_m = Vec2::Zero();  ///< lower-left corner [m]
  Vec2 max_m = Vec2::Zero();  ///< upper-right corner [m]

  /// The smallest box holding every point; @pre points is non-empty.
  [[nodiscard]] static Aabb around(const std::vector<Vec2>& points);

  /// Round-off allowance between distance_m and an exact distance to what the box holds [m]: a
  /// point farther than d + this from the box is farther than d from anything in it.
  static constexpr double kRoundOffM = 1e-9;

  /// Distance from `p` to the box, 0 inside [m]: never more than the distance from `p` to
  /// anything inside it, so a cheap test before an exact distance.
  [[nodiscard]] double distance_m(const Vec2& p) const {
    return (p - p.cwiseMax(min_m).cwiseMin(max_m)).norm();
  }

  /// Parameter interval [t_enter, t_exit] of the ray origin + t·direction inside the box, clipped
  /// to [0, max_t]; returns false when the ray misses the box in that range.
  /// `inverse_direction` holds 1/direction per axis (±inf for a zero component).
  [[nodiscard]] bool ray_overlap(const Vec2& origin, const Vec2& inverse_direction, double max_t,
                                 double& t_enter, double& t_exit) const;
};

/// A simple polygon: at least 3 vertices, finite coordinates, no repeated consecutive vertex,
/// non-zero area, and no two edges that touch or cross except neighbours at their shared vertex.
/// Vertices are stored counter-clockwise (a clockwise input is reversed) and the ring is closed
/// implicitly.
/// True when the closed segments [p1, p2] and [q1, q2] share at least one point (crossing,
/// touching, or overlapping when collinear); exact orientation tests, no tolerance.
[[nodiscard]] bool segments_touch(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2);

class Polygon {
 public:
  /// Validates and stores the vertices [m].
  /// @throws safeform::Error naming the first problem found (vertex or edge indices refer to the
  ///         input order).
  explicit Polygon(std::vector<Vec2> vertices);

  /// Vertices in counter-clockwise order [m].
  [[nodiscard]] const std::vector<Vec2>& vertices() const { return vertices_; }

  /// Outward unit normal of edge i, from vertex i to vertex (i + 1) mod size().
  [[nodiscard]] const Vec2& edge_normal(std::size_t i) const { return edge_normals_[i]; }

  /// Number of vertices (= number of edges).
  [[nodiscard]] std::size_t size() const { return vertices_.size(); }

  /// Enclosed area, positive [m²].
  [[nodiscard]] double area_m2() const { return area_m2_; }

  /// Bounding box of the vertices [m].
  [[nodiscard]] const Aabb& bounds() const { return bounds_; }

  /// True when no vertex turns clockwise (every interior angle ≤ π). O(n).
  [[nodiscard]] bool is_convex() const;

  /// The convex hull of `points_m` as a polygon, or nothing when the hull has fewer than three
  /// vertices or an area of at most `min_area_m2`. The hull is simple and counter-clockwise by
  /// construction, so it is not validated again.
  /// @throws safeform::Error if a point is not finite.
  [[nodiscard]] static std::optional<Polygon> hull_of(std::span<const Vec2> points_m,
                                                      double min_area_m2 = 0.0);

  /// Makes this polygon hull_of(points_m, min_area_m2) in its own storage (and `hull_m`'s and
  /// `sorted_m`'s, as convex_hull uses them), so that no allocation is made once they have held
  /// as many points. Returns false, and leaves the polygon as it was, where hull_of gives none.
  /// @throws safeform::Error if a point is not finite.
  bool assign_hull_of(std::span<const Vec2> points_m, std::vector<Vec2>& hull_m,
                      std::vector<Vec2>& sorted_m, double min_area_m2 = 0.0);

  /// hull_of for vertices that are already a convex hull (strictly convex and counter-clockwise,
  /// as convex_hull gives them); they are not validated.
  [[nodiscard]] static std::optional<Polygon> from_hull(std::vector<Vec2> hull_m,
                                                        double min_area_m2 = 0.0);

  /// This polygon's vertices, read in body frame B, mapped to the frame A of `X_AB`.
  /// A rigid transform keeps a polygon simple and counter-clockwise, so it is not validated again.
  [[nodiscard]] Polygon transformed(const Pose2& X_AB) const;

  /// Makes this polygon `body_B.transformed(X_AB)` in its own storage (no allocation once it has
  /// held as many vertices).
  void assign_transformed(const Polygon& body_B, const Pose2& X_AB);

 private:
  struct Trusted {};
  Polygon(Trusted, std::vector<Vec2> vertices, double area_m2);
  void compute_derived();

  std::vector<Vec2> vertices_;
  std::vector<Vec2> edge_normals_;
  double area_m2_ = 0.0;
  Aabb bounds_;
};

/// Twice the signed area of the ring (positive when counter-clockwise) [m²].
[[nodiscard]] double twice_signed_area(const std::vector<Vec2>& ring);

}  // namespace safeform::geometry
