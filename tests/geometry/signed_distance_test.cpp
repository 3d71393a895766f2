#include "safeform/geometry/signed_distance.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "safeform/core/error.hpp"
#include "support/random_problems.hpp"

namespace safeform::geometry {
namespace {

void expect_query(const Polygon& polygon, const Vec2& p, double distance, const Vec2& closest,
                  const Vec2& gradient) {
  const SignedDistance sd = signed_distance(polygon, p);
  EXPECT_NEAR(sd.distance_m, distance, 1e-12) << "at " << p.transpose();
  EXPECT_TRUE(sd.closest_point_m.isApprox(closest, 1e-12)) << sd.closest_point_m.transpose();
  EXPECT_TRUE(sd.gradient.isApprox(gradient, 1e-12)) << sd.gradient.transpose();
}

const Vec2 kDiagonal = Vec2(1, 1).normalized();

TEST(SignedDistance, UnitSquare) {
  const Polygon square({{0, 0}, {1, 0}, {1, 1}, {0, 1}});
  expect_query(square, {0.5, 0.5}, -0.5, {0.5, 0.0}, {0, -1});  // centre: four ties, first edge
  expect_query(square, {0.5, 0.25}, -0.25, {0.5, 0.0}, {0, -1});
  expect_query(square, {2.0, 0.5}, 1.0, {1.0, 0.5}, {1, 0});
  expect_query(square, {2.0, 2.0}, std::sqrt(2.0), {1.0, 1.0}, kDiagonal);
  expect_query(square, {-3.0, -4.0}, 5.0, {0.0, 0.0}, {-0.6, -0.8});
  // On an edge and on a vertex: distance 0, gradient the edge normal or the vertex pseudo-normal.
  expect_query(square, {0.5, 0.0}, 0.0, {0.5, 0.0}, {0, -1});
  expect_query(square, {1.0, 0.3}, 0.0, {1.0, 0.3}, {1, 0});
  expect_query(square, {0.0, 0.0}, 0.0, {0.0, 0.0}, -kDiagonal);
  expect_query(square, {1.0, 1.0}, 0.0, {1.0, 1.0}, kDiagonal);
}

TEST(SignedDistance, Triangle) {
  const Polygon triangle({{0, 0}, {4, 0}, {0, 3}});  // hypotenuse 3x + 4y = 12
  expect_query(triangle, {4, 3}, 12.0 / 5.0, {4 - 0.6 * 2.4, 3 - 0.8 * 2.4}, {0.6, 0.8});
  expect_query(triangle, {1, 0.5}, -0.5, {1, 0}, {0, -1});
  expect_query(triangle, {5, -1}, std::sqrt(2.0), {4, 0}, Vec2(1, -1).normalized());
  expect_query(triangle, {2, 1.5}, 0.0, {2, 1.5}, {0.6, 0.8});  // on the hypotenuse
}

TEST(SignedDistance, LShapeConcave) {
  const Polygon l_shape({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}});  // reflex vertex (1, 1)
  // Outside, in the notch: equidistant from both notch edges.
  const SignedDistance notch = signed_distance(l_shape, {1.5, 1.5});
  EXPECT_NEAR(notch.distance_m, 0.5, 1e-12);
  // Inside, closest to the reflex vertex: negative, gradient points out through the vertex.
  expect_query(l_shape, {0.9, 0.9}, -std::sqrt(0.02), {1, 1}, kDiagonal);
  // Outside, diagonal from the reflex vertex into the notch corner region.
  expect_query(l_shape, {1.1, 1.2}, 0.1, {1, 1.2}, {1, 0});
  // On the reflex vertex: pseudo-normal of the two notch edges, pointing into the notch.
  expect_query(l_shape, {1, 1}, 0.0, {1, 1}, kDiagonal);
  expect_query(l_shape, {0.5, 1.7}, -0.3, {0.5, 2.0}, {0, 1});
}

struct RandomCase {
  std::vector<Vec2> ring;
  Polygon polygon;
};

std::vector<RandomCase> random_polygons(int count, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<RandomCase> cases;
  while (static_cast<int>(cases.size()) < count) {
    const auto vertices = static_cast<int>(rng.uniform_int(3, 24));
    std::vector<Vec2> ring =
        test::random_star_polygon(rng, vertices, {rng.normal(0, 1), rng.normal(0, 1)}, 1.0);
    try {
      Polygon polygon(ring);
      cases.push_back({std::move(ring), std::move(polygon)});
    } catch (const Error&) {
      // Two nearly equal angles can make a degenerate ring; draw again.
    }
  }
  return cases;
}

Vec2 random_point_near(Rng& rng, const Polygon& polygon) {
  const Aabb& box = polygon.bounds();
  const Vec2 pad(0.5, 0.5);
  return {rng.uniform(box.min_m.x() - pad.x(), box.max_m.x() + pad.x()),
          rng.uniform(box.min_m.y() - pad.y(), box.max_m.y() + pad.y())};
}

TEST(SignedDistanceProperty, MagnitudeSignAndClosestPointAgreeWithOracles) {
  Rng rng(2024);
  int sign_checks = 0;
  for (const RandomCase& c : random_polygons(300, 17)) {
    for (int k = 0; k < 60; ++k) {
      const Vec2 p = random_point_near(rng, c.polygon);
      const SignedDistance sd = signed_distance(c.polygon, p);
      EXPECT_NEAR(std::abs(sd.distance_m), (p - sd.closest_point_m).norm(), 1e-12);
      EXPECT_NEAR(signed_distance(c.polygon, sd.closest_point_m).distance_m, 0.0, 1e-12);
      EXPECT_NEAR(sd.gradient.norm(), 1.0, 1e-12);
      // Brute force over a fine sampling of the boundary cannot beat the reported distance.
      double sampled = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < c.ring.size(); ++i) {
        const Vec2& a = c.ring[i];
        const Vec2& b = c.ring[(i + 1) % c.ring.size()];
        for (int s = 0; s <= 64; ++s)
          sampled = std::min(sampled, (p - (a + (b - a) * s / 64.0)).norm());
      }
      EXPECT_LE(std::abs(sd.distance_m), sampled + 1e-12);
      if (std::abs(sd.distance_m) > 1e-9) {
        ++sign_checks;
        EXPECT_EQ(sd.distance_m < 0, test::winding_number(c.ring, p) != 0) << p.transpose();
      }
    }
  }
  EXPECT_GT(sign_checks, 17000);
}

TEST(SignedDistanceProperty, IsOneLipschitz) {
  Rng rng(99);
  for (const RandomCase& c : random_polygons(200, 23)) {
    for (int k = 0; k < 50; ++k) {
      const Vec2 p = random_point_near(rng, c.polygon);
      const Vec2 q = rng.bernoulli(0.5) ? random_point_near(rng, c.polygon)
                                        : Vec2(p + Vec2(rng.normal(0, 1e-3), rng.normal(0, 1e-3)));
      const double dp = signed_distance(c.polygon, p).distance_m;
      const double dq = signed_distance(c.polygon, q).distance_m;
      EXPECT_LE(std::abs(dp - dq), (p - q).norm() + 1e-12);
    }
  }
}

TEST(SignedDistanceProperty, GradientMatchesCentralDifferencesAwayFromMedialAxis) {
  Rng rng(7);
  const double h = 1e-6;
  int compared = 0;
  int total = 0;
  for (const RandomCase& c : random_polygons(200, 31)) {
    for (int k = 0; k < 50; ++k) {
      const Vec2 p = random_point_near(rng, c.polygon);
      const SignedDistance sd = signed_distance(c.polygon, p);
      if (std::abs(sd.distance_m) < 1e-4) continue;  // the boundary itself is a kink
      ++total;
      Vec2 fd;
      bool smooth = true;
      for (int axis = 0; axis < 2; ++axis) {
        const Vec2 step = h * Vec2::Unit(axis);
        const SignedDistance plus = signed_distance(c.polygon, p + step);
        const SignedDistance minus = signed_distance(c.polygon, p - step);
        // Near the medial axis the closest point jumps between features: skip those points.
        smooth = smooth && (plus.closest_point_m - sd.closest_point_m).norm() < 1e-4 &&
                 (minus.closest_point_m - sd.closest_point_m).norm() < 1e-4;
        fd[axis] = (plus.distance_m - minus.distance_m) / (2 * h);
      }
      if (!smooth) continue;
      ++compared;
      EXPECT_TRUE(sd.gradient.isApprox(fd, 1e-6))
          << sd.gradient.transpose() << " vs " << fd.transpose();
    }
  }
  EXPECT_GT(compared, 0.95 * total);
}

}  // namespace
}  // namespace safeform::geometry
