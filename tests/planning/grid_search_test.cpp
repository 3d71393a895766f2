#include "safeform/planning/grid_search.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"
#include "safeform/planning/occupancy_grid.hpp"

namespace safeform::planning {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

geometry::Polygon box(double x0, double y0, double x1, double y1) {
  return geometry::Polygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

// The oracle: Bellman–Ford over every cell, relaxing every allowed move until nothing changes,
// with the same move rules (8-connected, no corner cutting, blocked cells only left, near cells
// kNearCellCost) written out independently of the search.
std::vector<double> bellman_ford(const OccupancyGrid& grid, int start) {
  const int cells = grid.columns() * grid.rows();
  std::vector<double> cost(static_cast<std::size_t>(cells), kInfinity);
  cost[static_cast<std::size_t>(start)] = 0.0;
  const auto inside = [&](int c, int r) {
    return c >= 0 && r >= 0 && c < grid.columns() && r < grid.rows();
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (int from = 0; from < cells; ++from) {
      if (!std::isfinite(cost[static_cast<std::size_t>(from)])) continue;
      const Cell a = grid.cell_at(from);
      const auto passable = [&](int index) { return grid.blocked(from) || !grid.blocked(index); };
      for (int dr = -1; dr <= 1; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          if ((dr == 0 && dc == 0) || !inside(a.column + dc, a.row + dr)) continue;
          const int to = grid.index_of({a.column + dc, a.row + dr});
          if (!passable(to)) continue;
          if (dr != 0 && dc != 0 &&
              (!passable(grid.index_of({a.column + dc, a.row})) ||
               !passable(grid.index_of({a.column, a.row + dr})))) {
            continue;
          }
          const double length = (dr != 0 && dc != 0) ? std::numbers::sqrt2 : 1.0;
          const double through =
              cost[static_cast<std::size_t>(from)] + length * (grid.near(to) ? kNearCellCost : 1.0);
          if (through < cost[static_cast<std::size_t>(to)] - 1e-12) {
            cost[static_cast<std::size_t>(to)] = through;
            changed = true;
          }
        }
      }
    }
  }
  return cost;
}

// The cost of a path's cell sequence under the same rules (in cells), or +∞ if a move is illegal.
double path_cost(const OccupancyGrid& grid, const GridPath& path) {
  double total = 0.0;
  for (std::size_t k = 1; k < path.points_m.size(); ++k) {
    const Cell a = *grid.cell_of(path.points_m[k - 1]);
    const Cell b = *grid.cell_of(path.points_m[k]);
    const int dc = b.column - a.column;
    const int dr = b.row - a.row;
    if (dc == 0 && dr == 0) continue;  // start and goal in one cell
    if (std::abs(dc) > 1 || std::abs(dr) > 1) return kInfinity;
    const int to = grid.index_of(b);
    if (grid.blocked(to) && !grid.blocked(grid.index_of(a))) return kInfinity;
    total +=
        ((dc != 0 && dr != 0) ? std::numbers::sqrt2 : 1.0) * (grid.near(to) ? kNearCellCost : 1.0);
  }
  return total;
}

TEST(GridSearch, MatchesBellmanFordOnRandomSmallMaps) {
  Rng rng(11);
  int with_path = 0;
  for (int trial = 0; trial < 60; ++trial) {
    OccupancyGrid grid({0.0, 0.0}, {1.2, 1.0}, 0.1, rng.uniform(0.0, 0.12), 0.15);
    const int blocks = static_cast<int>(rng.uniform_int(1, 4));
    for (int b = 0; b < blocks; ++b) {
      const double x = rng.uniform(0.1, 0.9);
      const double y = rng.uniform(0.1, 0.7);
      (void)grid.mark_outline(box(x, y, x + rng.uniform(0.05, 0.3), y + rng.uniform(0.05, 0.3)), 1);
    }
    const Vec2 start(rng.uniform(0.0, 1.2), rng.uniform(0.0, 1.0));
    const Vec2 goal(rng.uniform(0.0, 1.2), rng.uniform(0.0, 1.0));
    const std::vector<double> oracle = bellman_ford(grid, grid.index_of(*grid.cell_of(start)));
    const int goal_index = grid.index_of(*grid.cell_of(goal));
    const std::optional<GridPath> path = shortest_path(grid, start, goal);
    const double expected = grid.blocked(goal_index) ? kInfinity : oracle[goal_index];
    if (!std::isfinite(expected)) {
      EXPECT_FALSE(path.has_value()) << "trial " << trial;
      continue;
    }
    ASSERT_TRUE(path.has_value()) << "trial " << trial;
    ++with_path;
    EXPECT_NEAR(path_cost(grid, *path), expected, 1e-9) << "trial " << trial;
    EXPECT_EQ(path->points_m.front(), start);
    EXPECT_EQ(path->points_m.back(), goal);
  }
  EXPECT_GT(with_path, 20);  // the test saw enough reachable goals to mean something
}

TEST(GridSearch, GoesRoundAWallAndFindsNoPathIntoAClosedBox) {
  OccupancyGrid grid({-2.0, -2.0}, {2.0, 2.0}, 0.05, 0.06, 0.06);
  (void)grid.mark_outline(box(-0.05, -1.0, 0.05, 1.0), 1);
  const std::optional<GridPath> round = shortest_path(grid, {-1.0, 0.0}, {1.0, 0.0});
  ASSERT_TRUE(round.has_value());
  // Round an end of the wall: at least the two legs to a point beyond the wall's end.
  EXPECT_GT(round->length_m(), 2.0 * std::hypot(1.0, 1.0) - 0.1);
  for (const Vec2& p : round->points_m) EXPECT_FALSE(grid.blocked_at(p));
  OccupancyGrid closed({-2.0, -2.0}, {2.0, 2.0}, 0.05, 0.06, 0.06);
  (void)closed.mark_outline(box(0.5, -0.5, 1.5, 0.5), 1);
  EXPECT_FALSE(shortest_path(closed, {-1.0, 0.0}, {1.0, 0.0}).has_value());
  const std::vector<double> field = distance_field(closed, {1.0, 0.0});
  EXPECT_FALSE(field_distance(closed, field, {-1.0, 0.0}).has_value());
  EXPECT_NEAR(*field_distance(closed, field, {1.1, 0.0}), 0.1, 0.05);
}

TEST(GridSearch, PrefersClearanceWhereThereIsRoomAndPassesANarrowGap) {
  // A wall with a gap 0.3 m wide: blocked within 0.08 m of the outlines, near within 0.2 m.
  OccupancyGrid grid({-1.5, -1.5}, {1.5, 1.5}, 0.02, 0.08, 0.2);
  (void)grid.mark_outline(box(-0.05, 0.15, 0.05, 1.5), 1);
  (void)grid.mark_outline(box(-0.05, -1.5, 0.05, -0.15), 1);
  const std::optional<GridPath> path = shortest_path(grid, {-1.0, 0.0}, {1.0, 0.0});
  ASSERT_TRUE(path.has_value());
  double widest_y = 0.0;
  for (const Vec2& p : path->points_m) {
    if (std::abs(p.x()) < 0.05) widest_y = std::max(widest_y, std::abs(p.y()));
  }
  EXPECT_LT(widest_y, 0.15 - 0.08);  // through the gap, clear of its blocked band
  EXPECT_LT(path->length_m(), 2.3);
}

TEST(GridSearch, TakesASeenCorridorOverAGuessRoundTheUnseenEndOfTheWallBesideIt) {
  // The campaign's corridors_49 as lidar maps it from the mouth: two walls 0.9 m deep with a
  // corridor 0.33 m wide between them (1.32 times the clearance width), of which the robot has
  // seen the west faces up to 1.4 m north and 1.9 m south, and the corridor's two faces. The far
  // ends of the walls are unseen, so free on the map, and the corridor's cells all lie within
  // the preferred clearance. The map's radii are composed's: r + 0.02 m and r + 0.15 m.
  const double r = 0.045;
  OccupancyGrid grid({-2.5, -2.5}, {3.0, 3.0}, 0.04, r + 0.02, r + 0.15);
  (void)grid.mark_outline(box(-0.44, -0.09, -0.40, 1.4), 1);   // north wall, west face
  (void)grid.mark_outline(box(-0.44, -0.09, 0.46, -0.05), 1);  // the corridor's north face
  (void)grid.mark_outline(box(-0.44, -0.46, 0.46, -0.42), 1);  // and its south face
  (void)grid.mark_outline(box(-0.44, -1.9, -0.40, -0.42), 1);  // south wall, west face
  const std::optional<GridPath> path = shortest_path(grid, {-0.8, -0.255}, {1.9, 0.1});
  ASSERT_TRUE(path.has_value());
  // Through the corridor: it crosses x = 0 between the corridor's faces, never going round the
  // seen faces' ends (at kNearCellCost = 4 it went round the north end, 1.4 m up).
  bool through = false;
  for (const Vec2& p : path->points_m) {
    EXPECT_LT(std::abs(p.y()), 1.0);
    through = through || (std::abs(p.x()) < 0.03 && p.y() > -0.42 && p.y() < -0.09);
  }
  EXPECT_TRUE(through);
}

TEST(OccupancyGrid, ClearsWhatIsNoLongerSeenNearbyAndKeepsTheRest) {
  OccupancyGrid grid({-2.0, -2.0}, {2.0, 2.0}, 0.05, 0.05, 0.05);
  (void)grid.mark_outline(box(0.3, -0.2, 0.5, 0.2), 1);    // near, no longer seen
  (void)grid.mark_outline(box(1.5, -0.2, 1.7, 0.2), 1);    // far, no longer seen
  (void)grid.mark_outline(box(-0.5, -0.2, -0.3, 0.2), 2);  // near, seen now
  const long version = grid.version();
  EXPECT_GT(grid.clear_unseen({0.0, 0.0}, 1.0, 2, [](const Vec2&) { return true; }), 0);
  EXPECT_GT(grid.version(), version);
  EXPECT_FALSE(grid.blocked_at({0.3, 0.0}));
  EXPECT_TRUE(grid.blocked_at({1.5, 0.0}));
  EXPECT_TRUE(grid.blocked_at({-0.3, 0.0}));
}

// Only a cell the sensor saw is cleared: one behind a teammate, or out of view, stays.
TEST(OccupancyGrid, KeepsWhatWasNotInView) {
  OccupancyGrid grid({-2.0, -2.0}, {2.0, 2.0}, 0.05, 0.05, 0.05);
  (void)grid.mark_outline(box(0.3, -0.2, 0.5, 0.2), 1);    // east, in view
  (void)grid.mark_outline(box(-0.5, -0.2, -0.3, 0.2), 1);  // west, hidden
  const auto seen_east_only = [](const Vec2& cell_m) { return cell_m.x() > 0.0; };
  EXPECT_GT(grid.clear_unseen({0.0, 0.0}, 1.0, 2, seen_east_only), 0);
  EXPECT_FALSE(grid.blocked_at({0.3, 0.0}));
  EXPECT_TRUE(grid.blocked_at({-0.3, 0.0}));
  const long version = grid.version();
  EXPECT_EQ(grid.clear_unseen({0.0, 0.0}, 1.0, 3, [](const Vec2&) { return false; }), 0);
  EXPECT_EQ(grid.version(), version);
}

TEST(OccupancyGrid, RefusesBadSizesWithAClearError) {
  EXPECT_THROW(OccupancyGrid({0, 0}, {1, 1}, 0.0, 0.1, 0.1), Error);
  EXPECT_THROW(OccupancyGrid({0, 0}, {1, 1}, 0.1, 0.2, 0.1), Error);
  EXPECT_THROW(OccupancyGrid({0, 0}, {0, 1}, 0.1, 0.1, 0.1), Error);
  EXPECT_THROW(OccupancyGrid({0, 0}, {1e6, 1e6}, 0.01, 0.1, 0.1), Error);
}

TEST(PathFollower, WaypointIsTheFarthestVisibleVertexAhead) {
  OccupancyGrid grid({-2.0, -2.0}, {2.0, 2.0}, 0.05, 0.06, 0.06);
  (void)grid.mark_outline(box(-0.05, -1.0, 0.05, 1.0), 1);
  PathFollower follower;
  follower.follow(*shortest_path(grid, {-1.0, 0.0}, {1.0, 0.0}));
  (void)follower.update({-1.0, 0.0}, 1.0);
  const Vec2 w = follower.waypoint(grid, {-1.0, 0.0}, 10.0, 0.0);
  EXPECT_TRUE(grid.segment_free({-1.0, 0.0}, w, 0.0));
  EXPECT_LT(w.x(), 0.0);  // not through the wall
  EXPECT_GT((w - Vec2(-1.0, 0.0)).norm(), 0.5);
  EXPECT_NEAR(follower.remaining_m({-1.0, 0.0}), follower.path().length_m(), 1e-9);
  EXPECT_FALSE(follower.blocked_ahead(grid, 10.0));
  (void)grid.mark_outline(box(-1.5, 1.0, 1.5, 1.1), 2);    // the map closes the way round the top
  (void)grid.mark_outline(box(-1.5, -1.1, 1.5, -1.0), 2);  // and the bottom
  EXPECT_TRUE(follower.blocked_ahead(grid, 10.0));
}

}  // namespace
}  // namespace safeform::planning
