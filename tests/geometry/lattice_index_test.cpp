#include "safeform/geometry/lattice_index.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"

namespace safeform::geometry {
namespace {

TEST(LatticeIndex, IndexIsTheFloorOfTheProduct) {
  for (const double v : {-2.5, -2.0, -1.0e-12, 0.0, 1.0e-12, 0.3, 2.0, 7.9}) {
    EXPECT_EQ(lattice_index(v, 2.0), static_cast<std::int64_t>(std::floor(v * 2.0))) << v;
  }
  EXPECT_EQ(lattice_index(1e300, 1.0), static_cast<std::int64_t>(1e18));
  EXPECT_EQ(lattice_index(-1e300, 1.0), static_cast<std::int64_t>(-1e18));
}

// Against brute force over random point sets, one point per occupied cell: a query visits every
// point within radius·cell of it in x and y, none whose cell is farther, and none twice; empty
// cells come as kEmpty, far away. any_point_near agrees with the visit.
TEST(LatticeIndex, VisitsExactlyTheCellsAroundAQuery) {
  Rng rng(11);
  LatticeIndex index;
  for (int trial = 0; trial < 300; ++trial) {
    const double cell = rng.uniform(0.01, 0.2);
    const double spread = rng.uniform(0.01, 3.0);
    const auto attempts = rng.uniform_int(0, 150);
    std::vector<Vec2> points;
    std::set<std::pair<std::int64_t, std::int64_t>> taken;
    for (std::int64_t k = 0; k < attempts; ++k) {
      const Vec2 p(rng.uniform(-spread, spread), rng.uniform(-spread, spread));
      if (taken.insert({lattice_index(p.x(), 1.0 / cell), lattice_index(p.y(), 1.0 / cell)})
              .second) {
        points.push_back(p);
      }
    }
    const int max_radius = static_cast<int>(rng.uniform_int(0, 4));
    ASSERT_TRUE(index.build(points, cell, max_radius));
    for (int query = 0; query < 20; ++query) {
      const Vec2 at(rng.uniform(-1.5 * spread, 1.5 * spread),
                    rng.uniform(-1.5 * spread, 1.5 * spread));
      const int radius = static_cast<int>(rng.uniform_int(0, max_radius));
      std::vector<int> visits(points.size(), 0);
      int cells = 0;
      index.for_each_cell_near(at, radius, [&](std::size_t k, const Vec2& p) {
        ++cells;
        if (k == LatticeIndex::kEmpty) {
          EXPECT_EQ(p, Vec2::Constant(LatticeIndex::kFar));
          return;
        }
        ASSERT_LT(k, points.size());
        EXPECT_EQ(p, points[k]);
        ++visits[k];
      });
      // any_point_near accepts exactly when some visited point passes, and stops at the first.
      bool some_right = false;
      for (std::size_t k = 0; k < points.size(); ++k) {
        some_right = some_right || (visits[k] == 1 && points[k].x() > at.x());
      }
      int asked_after_accepting = 0;
      bool accepted = false;
      EXPECT_EQ(index.any_point_near(at, radius,
                                     [&](std::size_t k, const Vec2& p) {
                                       EXPECT_EQ(p, points[k]);
                                       asked_after_accepting += accepted ? 1 : 0;
                                       accepted = p.x() > at.x();
                                       return accepted;
                                     }),
                some_right);
      EXPECT_EQ(asked_after_accepting, 0);
      // Every cell of the window, or none far from every point.
      EXPECT_TRUE(cells == 0 || cells == (2 * radius + 1) * (2 * radius + 1)) << cells;
      const std::int64_t i = lattice_index(at.x(), 1.0 / cell);
      const std::int64_t j = lattice_index(at.y(), 1.0 / cell);
      for (std::size_t k = 0; k < points.size(); ++k) {
        const std::int64_t di = std::abs(lattice_index(points[k].x(), 1.0 / cell) - i);
        const std::int64_t dj = std::abs(lattice_index(points[k].y(), 1.0 / cell) - j);
        const int expected = di <= radius && dj <= radius ? 1 : 0;
        ASSERT_EQ(visits[k], expected) << "trial " << trial << " point " << k;
        if ((points[k] - at).cwiseAbs().maxCoeff() <= radius * cell - 1e-9) {
          EXPECT_EQ(visits[k], 1) << "trial " << trial;
        }
      }
    }
  }
}

TEST(LatticeIndex, LaterPointsReplaceEarlierOnesInACell) {
  const std::vector<Vec2> points{{0.31, 0.32}, {0.05, 0.05}, {0.33, 0.31}};
  LatticeIndex index;
  ASSERT_TRUE(index.build(points, 0.1, 1));
  std::vector<std::size_t> seen;
  index.for_each_cell_near({0.35, 0.35}, 0, [&](std::size_t k, const Vec2&) { seen.push_back(k); });
  EXPECT_EQ(seen, (std::vector<std::size_t>{2}));
}

TEST(LatticeIndex, DeclinesTooWideASpreadAndRejectsBadInput) {
  LatticeIndex index;
  EXPECT_FALSE(index.build(std::vector<Vec2>{{0, 0}, {100, 100}}, 0.01, 3));
  index.for_each_cell_near({0, 0}, 3, [&](std::size_t, const Vec2&) { ADD_FAILURE(); });
  EXPECT_TRUE(index.build({}, 0.1, 2));
  index.for_each_cell_near({0, 0}, 2, [&](std::size_t, const Vec2&) { ADD_FAILURE(); });
  EXPECT_THROW((void)index.build(std::vector<Vec2>{{0, 0}}, 0.0, 1), Error);
  EXPECT_THROW((void)index.build(std::vector<Vec2>{{0, 0}}, std::nan(""), 1), Error);
  EXPECT_THROW((void)index.build(std::vector<Vec2>{{0, 0}}, 0.1, -1), Error);
  EXPECT_THROW(
      (void)index.build(std::vector<Vec2>{{0, std::numeric_limits<double>::infinity()}}, 0.1, 1),
      Error);
}

}  // namespace
}  // namespace safeform::geometry
