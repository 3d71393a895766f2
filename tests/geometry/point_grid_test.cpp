#include "safeform/geometry/point_grid.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"

namespace safeform::geometry {
namespace {

TEST(GridIndex, IsTheFloorOfTheQuotient) {
  for (const double v : {-2.5, -2.0, -1.0e-12, 0.0, 1.0e-12, 0.3, 2.0, 7.9}) {
    EXPECT_EQ(grid_index(v, 0.5), static_cast<std::int64_t>(std::floor(v / 0.5))) << v;
  }
  EXPECT_EQ(grid_index(1e300, 1.0), static_cast<std::int64_t>(1e18));
  EXPECT_EQ(grid_index(-1e300, 1.0), static_cast<std::int64_t>(-1e18));
}

// Against brute force: every point within radius·cell in x and y is visited, nothing outside the
// window is, and nothing twice.
TEST(PointGrid, VisitsExactlyTheWindowAroundAQuery) {
  Rng rng(11);
  PointGrid grid;
  for (int trial = 0; trial < 300; ++trial) {
    const auto count = static_cast<std::size_t>(rng.uniform_int(0, 120));
    const double spread = rng.uniform(0.01, 3.0);
    std::vector<Vec2> points;
    for (std::size_t k = 0; k < count; ++k) {
      points.emplace_back(rng.uniform(-spread, spread), rng.uniform(-spread, spread));
    }
    const double cell = rng.uniform(0.01, 0.2);
    grid.build(points, cell);
    ASSERT_GE(grid.cell_m(), cell);
    for (int query = 0; query < 20; ++query) {
      const Vec2 at(rng.uniform(-1.2 * spread, 1.2 * spread),
                    rng.uniform(-1.2 * spread, 1.2 * spread));
      const int radius = static_cast<int>(rng.uniform_int(0, 3));
      std::vector<int> visits(count, 0);
      grid.for_each_near(at, radius, [&](std::size_t k, const Vec2& p) {
        ASSERT_LT(k, count);
        EXPECT_EQ(p, points[k]);
        ++visits[k];
      });
      const double reach = radius * grid.cell_m();
      for (std::size_t k = 0; k < count; ++k) {
        ASSERT_LE(visits[k], 1) << "trial " << trial;
        const Vec2 d = (points[k] - at).cwiseAbs();
        // (margins of 1e-9 m keep rounding at cell borders out of the comparison)
        if (d.maxCoeff() <= reach - 1e-9) {
          EXPECT_EQ(visits[k], 1) << "trial " << trial << " point " << k;
        }
        if (d.maxCoeff() >= reach + grid.cell_m() + 1e-9) {
          EXPECT_EQ(visits[k], 0) << "trial " << trial << " point " << k;
        }
      }
    }
  }
}

TEST(PointGrid, KeepsInputOrderWithinACell) {
  const std::vector<Vec2> points{{0.31, 0.32}, {0.05, 0.05}, {0.30, 0.30}, {0.33, 0.31}};
  PointGrid grid;
  grid.build(points, 0.1);
  std::vector<std::size_t> order;
  grid.for_each_near({0.32, 0.32}, 0, [&](std::size_t k, const Vec2&) { order.push_back(k); });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 2, 3}));
}

TEST(PointGrid, CoarsensCellsForAWideSpreadAndRejectsBadInput) {
  PointGrid grid;
  grid.build(std::vector<Vec2>{{0, 0}, {1000, 1000}}, 0.01);
  EXPECT_GT(grid.cell_m(), 0.01);
  EXPECT_LE(std::pow(std::floor(1000 / grid.cell_m()) + 1, 2), PointGrid::kMaxCells);
  std::size_t visited = 0;
  grid.for_each_near({1000, 1000}, 0, [&](std::size_t, const Vec2&) { ++visited; });
  EXPECT_EQ(visited, 1U);

  grid.build({}, 0.1);
  grid.for_each_near({0, 0}, 5, [&](std::size_t, const Vec2&) { ADD_FAILURE(); });
  EXPECT_THROW(grid.build(std::vector<Vec2>{{0, 0}}, 0.0), Error);
  EXPECT_THROW(grid.build(std::vector<Vec2>{{0, 0}}, std::nan("")), Error);
  EXPECT_THROW(grid.build(std::vector<Vec2>{{0, std::numeric_limits<double>::infinity()}}, 0.1),
               Error);
}

}  // namespace
}  // namespace safeform::geometry
