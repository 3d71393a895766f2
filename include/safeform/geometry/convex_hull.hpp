#pragma once
/// @file
/// Convex hull of a planar point set.

#include <span>
#include <vector>

#include "safeform/core/types.hpp"

namespace safeform::geometry {

/// Vertices of the convex hull of `points_m`, counter-clockwise, starting at the lowest-x (then
/// lowest-y) point, with no collinear or repeated vertices. Degenerate sets give fewer than three
/// vertices: none for no points, one for coincident points, the two extremes for collinear points.
/// O(n log n) (Andrew's monotone chain).
/// @throws safeform::Error if a point is not finite.
[[nodiscard]] std::vector<Vec2> convex_hull(std::span<const Vec2> points_m);

}  // namespace safeform::geometry
