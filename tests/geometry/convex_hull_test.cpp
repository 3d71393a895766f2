#include "safeform/geometry/convex_hull.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/multi_point.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#include <cmath>
#include <limits>
#include <optional>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"
#include "safeform/geometry/polygon.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::geometry {
namespace {

namespace bg = boost::geometry;
using BgPoint = bg::model::d2::point_xy<double>;

TEST(ConvexHull, SquareWithInteriorAndEdgePoints) {
  const std::vector<Vec2> points{{0.5, 0.5}, {1, 1}, {0, 0},     {0.5, 0},
                                 {1, 0},     {0, 1}, {0.2, 0.7}, {1, 0.5}};
  const std::vector<Vec2> hull = convex_hull(points);
  const std::vector<Vec2> expected{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_EQ(hull, expected);
}

// In place: a polygon made over and over from random point sets and rigid transforms equals a
// fresh one each time; a degenerate set leaves it as it was.
TEST(ConvexHull, AssignedInPlaceEqualsBuiltAfresh) {
  Rng rng(8);
  Polygon reused({{0, 0}, {1, 0}, {0, 1}});
  std::vector<Vec2> hull;
  std::vector<Vec2> sorted;
  const auto same = [](const Polygon& a, const Polygon& b) {
    EXPECT_EQ(a.vertices(), b.vertices());
    EXPECT_EQ(a.area_m2(), b.area_m2());
    for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
      EXPECT_EQ(a.edge_normal(i), b.edge_normal(i));
    }
    EXPECT_EQ(a.bounds().min_m, b.bounds().min_m);
    EXPECT_EQ(a.bounds().max_m, b.bounds().max_m);
  };
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Vec2> points(static_cast<std::size_t>(rng.uniform_int(3, 40)));
    for (Vec2& p : points) p = Vec2(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
    const std::optional<Polygon> fresh = Polygon::hull_of(points);
    ASSERT_TRUE(fresh.has_value());
    ASSERT_TRUE(reused.assign_hull_of(points, hull, sorted));
    same(reused, *fresh);
    const Pose2 pose{Vec2(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0)), rng.uniform(-4.0, 4.0)};
    Polygon moved = *fresh;
    moved.assign_transformed(*fresh, pose);
    same(moved, fresh->transformed(pose));
  }
  const Polygon before = reused;
  EXPECT_FALSE(reused.assign_hull_of(std::vector<Vec2>{{0, 0}, {1, 1}, {2, 2}}, hull, sorted));
  EXPECT_FALSE(reused.assign_hull_of(std::vector<Vec2>{{0, 0}, {1, 0}, {0, 1}}, hull, sorted, 1.0));
  same(reused, before);
}

TEST(ConvexHull, DegenerateSets) {
  EXPECT_TRUE(convex_hull({}).empty());
  EXPECT_EQ(convex_hull(std::vector<Vec2>{{1, 2}, {1, 2}, {1, 2}}), (std::vector<Vec2>{{1, 2}}));
  EXPECT_EQ(convex_hull(std::vector<Vec2>{{2, 2}, {0, 0}, {1, 1}, {3, 3}}),
            (std::vector<Vec2>{{0, 0}, {3, 3}}));
  EXPECT_THROW((void)convex_hull(std::vector<Vec2>{{0, 0}, {std::nan(""), 1}, {1, 0}}), Error);
}

TEST(ConvexHull, HullOfGivesTheSamePolygonAsValidatingTheHull) {
  const std::vector<Vec2> points{{0.5, 0.5}, {1, 1}, {0, 0}, {1, 0}, {0, 1}, {0.2, 0.7}};
  const std::optional<Polygon> fast = Polygon::hull_of(points);
  ASSERT_TRUE(fast.has_value());
  const Polygon checked(convex_hull(points));  // validated by the constructor
  EXPECT_EQ(fast->vertices(), checked.vertices());
  EXPECT_DOUBLE_EQ(fast->area_m2(), 1.0);
  for (std::size_t i = 0; i < fast->size(); ++i) {
    EXPECT_EQ(fast->edge_normal(i), checked.edge_normal(i));
  }
  EXPECT_EQ(fast->bounds().min_m, checked.bounds().min_m);
  EXPECT_EQ(fast->bounds().max_m, checked.bounds().max_m);
  // Too few hull vertices, or no more area than asked for: nothing.
  EXPECT_FALSE(Polygon::hull_of(std::vector<Vec2>{{0, 0}, {1, 1}, {2, 2}}).has_value());
  EXPECT_FALSE(Polygon::hull_of(std::vector<Vec2>{{1, 2}}).has_value());
  EXPECT_FALSE(Polygon::hull_of(points, 1.0).has_value());
  EXPECT_TRUE(Polygon::hull_of(points, 0.99).has_value());
  EXPECT_THROW((void)Polygon::hull_of(std::vector<Vec2>{{0, 0}, {std::nan(""), 1}, {1, 0}}), Error);
}

TEST(ConvexHullProperty, MatchesBoostGeometryAndContainsEveryPoint) {
  Rng rng(5);
  for (int trial = 0; trial < 500; ++trial) {
    const auto count = static_cast<int>(rng.uniform_int(3, 200));
    std::vector<Vec2> points;
    bg::model::multi_point<BgPoint> bg_points;
    for (int k = 0; k < count; ++k) {
      // Snap some coordinates to a grid so that collinear and repeated points occur.
      Vec2 p(rng.normal(0, 1), rng.normal(0, 1));
      if (rng.bernoulli(0.3)) p = (p * 4).array().round() / 4;
      points.push_back(p);
      bg_points.emplace_back(p.x(), p.y());
    }
    const std::vector<Vec2> hull = convex_hull(points);
    bg::model::polygon<BgPoint, false> bg_hull;  // counter-clockwise
    bg::convex_hull(bg_points, bg_hull);
    std::vector<Vec2> expected;
    for (const BgPoint& p : bg_hull.outer()) expected.emplace_back(p.x(), p.y());
    expected.pop_back();  // Boost closes the ring
    // Boost may keep collinear points; drop them before comparing vertex sets.
    std::vector<Vec2> strict;
    for (std::size_t i = 0; i < expected.size(); ++i) {
      const Vec2& a = expected[(i + expected.size() - 1) % expected.size()];
      const Vec2& b = expected[i];
      const Vec2& c = expected[(i + 1) % expected.size()];
      if (cross(b - a, c - b) != 0.0) strict.push_back(b);
    }
    auto lexicographic = [](const Vec2& a, const Vec2& b) {
      return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
    };
    std::vector<Vec2> sorted_hull = hull;
    std::sort(sorted_hull.begin(), sorted_hull.end(), lexicographic);
    std::sort(strict.begin(), strict.end(), lexicographic);
    ASSERT_EQ(sorted_hull, strict) << "trial " << trial;
    if (hull.size() < 3) continue;
    // Strictly convex and counter-clockwise, and no point outside.
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Vec2& a = hull[i];
      const Vec2& b = hull[(i + 1) % hull.size()];
      const Vec2& c = hull[(i + 2) % hull.size()];
      EXPECT_GT(cross(b - a, c - b), 0.0);
    }
    const Polygon polygon(hull);
    for (const Vec2& p : points) EXPECT_LE(signed_distance(polygon, p).distance_m, 1e-12);
  }
}

// A face seen from a viewpoint (noisy, possibly bent, near or far) and the face pushed away from
// it: the hull without a sort has the vertices of the general hull, in the same order.
TEST(ConvexHullOfRays, MatchesTheGeneralHullOfBothSides) {
  Rng rng(17);
  for (int trial = 0; trial < 2000; ++trial) {
    const Vec2 viewpoint(rng.uniform(-1, 1), rng.uniform(-1, 1));
    const auto count = static_cast<std::size_t>(rng.uniform_int(2, 40));
    const double first_rad = rng.uniform(-3.2, 3.2);
    const double span_rad = rng.uniform(0.01, 3.0);
    const double bend = rng.uniform(-0.5, 0.5);  // a corner in the middle of the face
    const double depth = rng.uniform(0.01, 0.2);
    std::vector<Vec2> near;
    std::vector<Vec2> far;
    for (std::size_t i = 0; i < count; ++i) {
      const double s = static_cast<double>(i) / static_cast<double>(count - 1);
      const double angle = first_rad + span_rad * s;
      const Vec2 ray(std::cos(angle), std::sin(angle));
      const double range = 0.5 + bend * std::abs(s - 0.5) + rng.normal(0, 0.01);
      near.push_back(viewpoint + range * ray);
      far.push_back(near.back() + depth * ray);
    }
    const std::optional<std::vector<Vec2>> hull = convex_hull_of_rays(near, far, viewpoint);
    ASSERT_TRUE(hull.has_value()) << "trial " << trial;
    std::vector<Vec2> both = near;
    both.insert(both.end(), far.begin(), far.end());
    EXPECT_EQ(*hull, convex_hull(both)) << "trial " << trial;
  }
}

TEST(ConvexHullOfRays, DeclinesRaysOutOfOrderAndRejectsBadInput) {
  const Vec2 o(0, 0);
  const std::vector<Vec2> ccw{{1, 0}, {1, 1}, {0, 1}};
  const std::vector<Vec2> ccw_far{{2, 0}, {2, 2}, {0, 2}};
  EXPECT_TRUE(convex_hull_of_rays(ccw, ccw_far, o).has_value());
  const std::vector<Vec2> cw(ccw.rbegin(), ccw.rend());
  const std::vector<Vec2> cw_far(ccw_far.rbegin(), ccw_far.rend());
  EXPECT_FALSE(convex_hull_of_rays(cw, cw_far, o).has_value());
  // More than π in all, though each step turns counter-clockwise.
  const std::vector<Vec2> wide{{1, 0}, {0, 1}, {-1, 0.01}, {-0.5, -1}};
  const std::vector<Vec2> wide_far{{2, 0}, {0, 2}, {-2, 0.02}, {-1, -2}};
  EXPECT_FALSE(convex_hull_of_rays(wide, wide_far, o).has_value());
  EXPECT_FALSE(convex_hull_of_rays(std::vector<Vec2>{{1, 0}}, std::vector<Vec2>{{2, 0}}, o));
  EXPECT_THROW((void)convex_hull_of_rays(ccw, std::vector<Vec2>{{2, 0}}, o), Error);
  EXPECT_THROW((void)convex_hull_of_rays(ccw, ccw_far, Vec2(std::nan(""), 0)), Error);
}

}  // namespace
}  // namespace safeform::geometry
