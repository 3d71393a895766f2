// The neighbour grid against brute force: the same indices, in the same order, for random point
// sets and queries (points on the radius included, centres outside the points' box), dense and
// sparse sets (the cell table and the search), unbounded cells and radii, and repeated points.
#include "safeform/geometry/neighbor_grid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"

namespace safeform::geometry {
namespace {

std::vector<std::size_t> brute_force(const std::vector<Vec2>& points, const Vec2& center,
                                     double radius) {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if ((points[k] - center).norm() <= radius) out.push_back(k);
  }
  return out;
}

TEST(NeighborGrid, FindsWhatBruteForceFindsInTheSameOrder) {
  Rng rng(5);
  const double inf = std::numeric_limits<double>::infinity();
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<Vec2> points;
    const int count = 1 + trial * 25;
    const double spread = trial % 2 == 0 ? 3.0 : 40.0;
    for (int k = 0; k < count; ++k) {
      points.emplace_back(rng.uniform(-spread, spread), rng.uniform(-spread, spread));
    }
    points.push_back(points.front());  // a repeated point
    const double cell = trial % 5 == 4 ? inf : rng.uniform(0.2, 2.0);
    NeighborGrid grid;
    grid.build(points, cell);
    std::vector<std::size_t> found;
    for (int q = 0; q < 50; ++q) {
      const Vec2 center = q % 3 == 0 ? points[static_cast<std::size_t>(q) % points.size()]
                                     : Vec2(rng.uniform(-1.5 * spread, 1.5 * spread),
                                            rng.uniform(-1.5 * spread, 1.5 * spread));
      double radius = q % 7 == 0 ? inf : rng.uniform(0.0, 2.5 * (std::isinf(cell) ? 1.0 : cell));
      if (q % 11 == 0) {  // exactly on a point's distance: that point is within
        radius = (points[static_cast<std::size_t>(q) % points.size()] - center).norm();
      }
      grid.within(center, radius, found);
      ASSERT_EQ(found, brute_force(points, center, radius))
          << "trial " << trial << " query " << q << " radius " << radius << " cell " << cell;
    }
  }
}

TEST(NeighborGrid, EmptySetsAndBadCellsAndNegativeRadii) {
  NeighborGrid grid;
  std::vector<Vec2> none;
  grid.build(none, 1.0);
  std::vector<std::size_t> found{7};
  grid.within(Vec2::Zero(), 5.0, found);
  EXPECT_TRUE(found.empty());
  const std::vector<Vec2> one{Vec2(0.5, 0.5)};
  grid.build(one, 1.0);
  grid.within(Vec2::Zero(), -1.0, found);
  EXPECT_TRUE(found.empty());
  EXPECT_THROW(grid.build(one, 0.0), Error);
  EXPECT_THROW(grid.build(one, -1.0), Error);
  EXPECT_THROW(grid.build(one, std::nan("")), Error);
}

}  // namespace
}  // namespace safeform::geometry
