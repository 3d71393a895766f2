#pragma once
/// @file
/// Convex hull of a planar point set.

#include <optional>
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

/// convex_hull written into `hull_m`, with `sorted_m` for the sorted points: both keep their
/// storage, so that no allocation is made once they have held as many points.
/// @throws safeform::Error if a point is not finite.
void convex_hull(std::span<const Vec2> points_m, std::vector<Vec2>& hull_m,
                 std::vector<Vec2>& sorted_m);

/// The convex hull of `near_m` and `far_m` seen from `viewpoint_m`, where far_m[i] lies beyond
/// near_m[i] on the ray from the viewpoint through it (a face and the face pushed away from where
/// it was seen), and the rays turn strictly counter-clockwise, by less than π in all. The near side
/// of the hull is then the near points' chain and the far side the far points', each in ray order,
/// so it takes O(n) and no sort. The vertices and their order are those of convex_hull(near ∪ far),
/// up to rounding at nearly collinear vertices. Nothing when the rays are not in that order, or
/// there are fewer than two.
/// @throws safeform::Error if the spans differ in size or a point is not finite.
[[nodiscard]] std::optional<std::vector<Vec2>> convex_hull_of_rays(std::span<const Vec2> near_m,
                                                                   std::span<const Vec2> far_m,
                                                                   const Vec2& viewpoint_m);

}  // namespace safeform::geometry
