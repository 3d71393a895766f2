#pragma once
/// @file
/// Ray casting against polygons and discs, for range sensors.

#include <cstddef>
#include <optional>
#include <span>

#include "safeform/core/types.hpp"
#include "safeform/geometry/polygon.hpp"

namespace safeform::geometry {

/// A disc (a robot's footprint) [m].
struct Disc {
  Vec2 center_m = Vec2::Zero();  ///< centre [m]
  double radius_m = 0.0;         ///< radius [m], > 0
};

/// What kind of shape a ray hit.
enum class ShapeKind { Polygon, Disc };

/// The first boundary crossing along a ray.
struct RayHit {
  double distance_m = 0.0;              ///< distance from the ray origin to the hit [m]
  ShapeKind kind = ShapeKind::Polygon;  ///< which list `index` refers to
  std::size_t index = 0;                ///< index into the polygons or the discs passed in
};

/// First boundary crossing of the ray origin_m + t·direction, 0 ≤ t ≤ max_range_m, with any of the
/// shapes. An origin inside a shape hits that shape where the ray leaves it. Shapes whose bounding
/// box the ray misses are skipped without testing their edges.
/// @param direction any non-zero vector; it is normalised here.
/// @returns std::nullopt when nothing is hit within range.
/// @throws safeform::Error if direction is zero or non-finite, or max_range_m is negative or NaN.
[[nodiscard]] std::optional<RayHit> cast_ray(const Vec2& origin_m, const Vec2& direction,
                                             double max_range_m, std::span<const Polygon> polygons,
                                             std::span<const Disc> discs);

/// Whether cast_ray would hit anything, answered at the first shape found within range (a line of
/// sight: no nearest hit is needed).
/// @throws safeform::Error as cast_ray.
[[nodiscard]] bool ray_blocked(const Vec2& origin_m, const Vec2& direction, double max_range_m,
                               std::span<const Polygon> polygons, std::span<const Disc> discs);

}  // namespace safeform::geometry
