#pragma once
/// @file
/// Shortest paths on an OccupancyGrid (docs/planning.md): A* over the 8-connected free cells
/// (diagonal steps only between two free side cells, so no corner is cut), a distance field by
/// Dijkstra for progress measures, and a follower that picks the farthest visible waypoint ahead.

#include <optional>
#include <vector>

#include "safeform/core/types.hpp"
#include "safeform/planning/occupancy_grid.hpp"

namespace safeform::planning {

/// A path from a start to a goal: the start, cell centres, then the goal [m].
struct GridPath {
  std::vector<Vec2> points_m;  ///< vertices, start first and goal last [m]
  std::vector<double> arc_m;   ///< arc length from the start to each vertex [m]
  /// The first vertex outside a blocked cell: the ones before it are where the start was blocked.
  std::size_t first_free = 0;
  [[nodiscard]] double length_m() const { return arc_m.empty() ? 0.0 : arc_m.back(); }
};

/// How much more a step into a near cell costs than one into a free cell.
inline constexpr double kNearCellCost = 2.0;

/// The shortest 8-connected path from `start_m` to `goal_m` through cells that are not blocked,
/// each step into a near cell counted kNearCellCost times its length (so a path keeps its
/// preferred clearance where there is room, and passes a narrower gap where there is not).
/// The start may lie in blocked cells (a robot near a wall): the path may leave them but never
/// enters a blocked cell from a free one. Deterministic: ties go to the lower cell index.
/// Returns nullopt when the start or the goal is outside the grid, the goal's cell is blocked, or
/// no path exists.
[[nodiscard]] std::optional<GridPath> shortest_path(const OccupancyGrid& grid, const Vec2& start_m,
                                                    const Vec2& goal_m);

/// Path length from every cell's centre to `goal_m` over free cells, 8-connected, +∞ where the
/// goal cannot be reached (blocked cells included) [m]. Empty when the goal is outside the grid.
[[nodiscard]] std::vector<double> distance_field(const OccupancyGrid& grid, const Vec2& goal_m);

/// The remaining path length from `point_m` using a distance field of `grid`: the smallest
/// field value of its cell and the 8 around it plus the distance to that cell's centre; nullopt
/// outside the grid or where none of them reaches the goal [m].
[[nodiscard]] std::optional<double> field_distance(const OccupancyGrid& grid,
                                                   const std::vector<double>& field,
                                                   const Vec2& point_m);

/// Follows a GridPath: tracks how far along it a robot is and picks its next waypoint.
class PathFollower {
 public:
  /// Starts following `path` from its beginning.
  void follow(GridPath path);
  /// Forgets the path.
  void clear();
  /// True while a path is held.
  [[nodiscard]] bool active() const { return !path_.points_m.empty(); }
  /// The path held.
  [[nodiscard]] const GridPath& path() const { return path_; }

  /// Moves the progress index to the path vertex nearest `position_m` among those up to
  /// `search_ahead_m` of arc beyond it. Returns the distance to that vertex [m].
  double update(const Vec2& position_m, double search_ahead_m);
  /// The farthest vertex at most `lookahead_m` of arc beyond the progress index that is in view
  /// from `position_m` on `grid` (segment_free, ignoring `ignore_near_m` round the robot), or the
  /// vertex after the progress index when none is. @pre active().
  [[nodiscard]] Vec2 waypoint(const OccupancyGrid& grid, const Vec2& position_m, double lookahead_m,
                              double ignore_near_m) const;
  /// Distance to the progress vertex plus the path's arc from there to the goal [m].
  [[nodiscard]] double remaining_m(const Vec2& position_m) const;
  /// True when a vertex within `lookahead_m` of arc ahead of the progress index lies in a
  /// blocked cell of `grid` (the map changed under the path).
  [[nodiscard]] bool blocked_ahead(const OccupancyGrid& grid, double lookahead_m) const;

 private:
  GridPath path_;
  std::size_t progress_ = 0;
};

}  // namespace safeform::planning
