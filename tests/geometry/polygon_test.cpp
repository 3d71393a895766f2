#include "safeform/geometry/polygon.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "safeform/core/error.hpp"

namespace safeform::geometry {
namespace {

using ::testing::HasSubstr;

std::string error_of(std::vector<Vec2> vertices) {
  try {
    const Polygon polygon(std::move(vertices));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Polygon, StoresCounterClockwise) {
  const Polygon ccw({{0, 0}, {1, 0}, {1, 1}, {0, 1}});
  const Polygon cw({{0, 0}, {0, 1}, {1, 1}, {1, 0}});
  EXPECT_GT(twice_signed_area(ccw.vertices()), 0);
  EXPECT_GT(twice_signed_area(cw.vertices()), 0);
  EXPECT_DOUBLE_EQ(cw.area_m2(), 1.0);
  EXPECT_EQ(cw.size(), 4U);
  EXPECT_EQ(cw.bounds().min_m, Vec2(0, 0));
  EXPECT_EQ(cw.bounds().max_m, Vec2(1, 1));
  // Outward normals of a CCW square: bottom edge faces −y.
  EXPECT_TRUE(ccw.edge_normal(0).isApprox(Vec2(0, -1)));
  EXPECT_TRUE(ccw.edge_normal(1).isApprox(Vec2(1, 0)));
}

TEST(Polygon, AcceptsConcaveAndCollinearVertices) {
  const Polygon l_shape({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}});
  EXPECT_DOUBLE_EQ(l_shape.area_m2(), 3.0);
  const Polygon with_midpoint({{0, 0}, {0.5, 0}, {1, 0}, {1, 1}, {0, 1}});
  EXPECT_DOUBLE_EQ(with_midpoint.area_m2(), 1.0);
}

TEST(Polygon, TellsConvexFromConcave) {
  EXPECT_TRUE(Polygon({{0, 0}, {1, 0}, {1, 1}, {0, 1}}).is_convex());
  EXPECT_TRUE(Polygon({{0, 0}, {0.5, 0}, {1, 0}, {1, 1}, {0, 1}}).is_convex());  // collinear
  EXPECT_TRUE(Polygon({{0, 1}, {1, 1}, {1, 0}, {0, 0}}).is_convex());            // given clockwise
  EXPECT_FALSE(Polygon({{0, 0}, {2, 0}, {2, 1}, {1, 0.5}, {0, 1}}).is_convex());
  EXPECT_FALSE(Polygon({{0, 0}, {1, 0}, {1, 1}, {0.8, 1}, {0.8, 0.2}, {0.2, 0.2}, {0.2, 1}, {0, 1}})
                   .is_convex());
}

TEST(Polygon, EachInvalidInputHasItsOwnError) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_THAT(error_of({{0, 0}, {1, 0}}), HasSubstr("has 2 vertices; at least 3"));
  EXPECT_THAT(error_of({}), HasSubstr("has 0 vertices"));
  EXPECT_THAT(error_of({{0, 0}, {1, kNan}, {0, 1}}), HasSubstr("vertex 1 (1, nan) is not finite"));
  EXPECT_THAT(error_of({{0, 0}, {1, 0}, {kInf, 1}}), HasSubstr("vertex 2 (inf, 1) is not finite"));
  EXPECT_THAT(error_of({{0, 0}, {1, 0}, {1, 0}, {0, 1}}),
              HasSubstr("vertices 1 and 2 coincide at (1, 0)"));
  EXPECT_THAT(error_of({{0, 0}, {1, 0}, {0, 1}, {0, 0}}),
              HasSubstr("do not repeat the first vertex"));
  EXPECT_THAT(error_of({{0, 0}, {1, 1}, {3, 3}}),
              HasSubstr("zero area: its vertices are collinear"));
  // Bow tie: edges 0 (0→1) and 2 (2→3) cross.
  EXPECT_THAT(error_of({{0, 0}, {1, 1}, {1, 0}, {0, 1}}),
              HasSubstr("self-intersecting: edge 0 (vertex 0 to 1) meets edge 2 (vertex 2 to 3)"));
  // A spike that doubles back along its own edge.
  EXPECT_THAT(error_of({{0, 0}, {2, 0}, {1, 0}, {1, 1}}), HasSubstr("folds back over edge 0"));
  // A vertex touching a non-adjacent edge.
  EXPECT_THAT(error_of({{0, 0}, {2, 0}, {2, 2}, {1, 0}, {0, 2}}),
              HasSubstr("self-intersecting: edge 0 (vertex 0 to 1) meets edge 2 (vertex 2 to 3)"));
  // A sliver: not collinear, but far thinner than its size.
  EXPECT_THAT(error_of({{0, 0}, {1e6, 0}, {1e6, 1e-9}, {0, 1e-9}}),
              HasSubstr("zero area: its vertices are collinear"));
}

TEST(Polygon, RigidTransformMovesVerticesAndKeepsShape) {
  const Polygon square({{0, 0}, {1, 0}, {1, 1}, {0, 1}});
  const Pose2 X_WB{.position_m = Vec2(2.0, -1.0), .heading_rad = std::numbers::pi / 2};
  const Polygon moved = square.transformed(X_WB);
  ASSERT_EQ(moved.size(), 4U);
  EXPECT_TRUE(moved.vertices()[1].isApprox(Vec2(2.0, 0.0)));  // (1, 0) rotated to (0, 1)
  EXPECT_TRUE(moved.vertices()[2].isApprox(Vec2(1.0, 0.0)));  // (1, 1) rotated to (−1, 1)
  EXPECT_NEAR(moved.area_m2(), 1.0, 1e-12);
  EXPECT_GT(twice_signed_area(moved.vertices()), 0);
  EXPECT_TRUE(moved.edge_normal(0).isApprox(Vec2(1, 0)));  // bottom edge now faces +x
  EXPECT_TRUE(moved.bounds().min_m.isApprox(Vec2(1.0, -1.0)));
  EXPECT_TRUE(moved.bounds().max_m.isApprox(Vec2(2.0, 0.0)));
}

}  // namespace
}  // namespace safeform::geometry
