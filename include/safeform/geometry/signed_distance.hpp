#pragma once
/// @file
/// Signed distance from a point to a polygon, with the closest boundary point and the gradient.

#include "safeform/core/types.hpp"
#include "safeform/geometry/polygon.hpp"

namespace safeform::geometry {

/// Result of a signed-distance query.
struct SignedDistance {
  double distance_m = 0.0;  ///< signed distance [m]: > 0 outside, < 0 inside, 0 on the boundary
  Vec2 closest_point_m = Vec2::Zero();  ///< closest point on the polygon's boundary [m]
  /// Unit gradient of the signed distance with respect to the query point. Off the boundary it is
  /// the unit vector from the closest point to the query point, negated inside (so it always points
  /// outward). On the boundary it is the edge's outward normal, or at a vertex the normalised sum
  /// of its two edge normals. Where the closest point is not unique (the medial axis) one of the
  /// equally close features is used.
  Vec2 gradient = Vec2::UnitX();
};

/// Signed distance from `point_m` to `polygon` [m]. O(size()) with no allocation.
[[nodiscard]] SignedDistance signed_distance(const Polygon& polygon, const Vec2& point_m);

}  // namespace safeform::geometry
