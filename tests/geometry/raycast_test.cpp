#include "safeform/geometry/raycast.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "safeform/core/error.hpp"
#include "safeform/geometry/signed_distance.hpp"
#include "support/random_problems.hpp"

namespace safeform::geometry {
namespace {

const std::vector<Polygon> kSquare{Polygon({{0, 0}, {1, 0}, {1, 1}, {0, 1}})};

TEST(RayCast, HitsPolygonFromOutside) {
  const auto hit = cast_ray({-1.0, 0.5}, {1, 0}, 5.0, kSquare, {});
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance_m, 1.0, 1e-15);
  EXPECT_EQ(hit->kind, ShapeKind::Polygon);
  EXPECT_EQ(hit->index, 0U);
  // Direction need not be normalised.
  EXPECT_NEAR(cast_ray({-1.0, 0.5}, {3, 0}, 5.0, kSquare, {})->distance_m, 1.0, 1e-15);
}

TEST(RayCast, MissesAndRespectsRange) {
  EXPECT_FALSE(cast_ray({-1.0, 0.5}, {-1, 0}, 5.0, kSquare, {}));
  EXPECT_FALSE(cast_ray({-1.0, 1.5}, {1, 0}, 5.0, kSquare, {}));
  EXPECT_FALSE(cast_ray({-1.0, 0.5}, {1, 0}, 0.99, kSquare, {}));
  EXPECT_TRUE(cast_ray({-1.0, 0.5}, {1, 0}, 1.0, kSquare, {}));  // exactly at range counts
  EXPECT_FALSE(cast_ray({-1.0, 0.5}, {1, 0}, 5.0, {}, {}));
}

TEST(RayCast, ThroughVertexAndFromInside) {
  const auto corner = cast_ray({-1.0, -1.0}, {1, 1}, 5.0, kSquare, {});
  ASSERT_TRUE(corner);
  EXPECT_NEAR(corner->distance_m, std::sqrt(2.0), 1e-12);
  const auto exit = cast_ray({0.5, 0.5}, {0, 1}, 5.0, kSquare, {});
  ASSERT_TRUE(exit);
  EXPECT_NEAR(exit->distance_m, 0.5, 1e-15);
}

TEST(RayCast, ConcavePolygonInsideBoundingBoxButMissed) {
  // U shape open at the top: a ray down the slot's middle from above enters the box but first hits
  // the slot's floor.
  const std::vector<Polygon> u{
      Polygon({{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}})};
  const auto hit = cast_ray({1.5, 5.0}, {0, -1}, 10.0, u, {});
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance_m, 4.0, 1e-12);
}

TEST(RayCast, DiscsAndNearestOfSeveral) {
  const std::vector<Disc> discs{{{3.0, 0.5}, 0.5}, {{0.5, 5.0}, 1.0}};
  const auto hit = cast_ray({5.0, 0.5}, {-1, 0}, 10.0, kSquare, discs);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->kind, ShapeKind::Disc);
  EXPECT_EQ(hit->index, 0U);
  EXPECT_NEAR(hit->distance_m, 1.5, 1e-12);
  const auto past = cast_ray({2.0, 0.5}, {-1, 0}, 10.0, kSquare, discs);
  ASSERT_TRUE(past);
  EXPECT_EQ(past->kind, ShapeKind::Polygon);
  EXPECT_NEAR(past->distance_m, 1.0, 1e-12);
  // From inside a disc the ray hits where it leaves it.
  const auto from_inside = cast_ray({0.5, 5.0}, {0, 1}, 10.0, {}, discs);
  ASSERT_TRUE(from_inside);
  EXPECT_EQ(from_inside->index, 1U);
  EXPECT_NEAR(from_inside->distance_m, 1.0, 1e-12);
}

TEST(RayCast, RejectsBadArguments) {
  EXPECT_THROW((void)cast_ray({0, 0}, {0, 0}, 1.0, kSquare, {}), Error);
  EXPECT_THROW((void)cast_ray({0, 0}, {std::nan(""), 1}, 1.0, kSquare, {}), Error);
  EXPECT_THROW((void)cast_ray({0, 0}, {1, 0}, -1.0, kSquare, {}), Error);
  EXPECT_THROW((void)cast_ray({0, 0}, {1, 0}, std::nan(""), kSquare, {}), Error);
  EXPECT_THROW((void)ray_blocked({0, 0}, {0, 0}, 1.0, kSquare, {}), Error);
  EXPECT_THROW((void)ray_blocked({0, 0}, {1, 0}, -1.0, kSquare, {}), Error);
}

// Distance from p to the nearest shape boundary, from the signed-distance kernel.
double scene_distance(const std::vector<Polygon>& polygons, const std::vector<Disc>& discs,
                      const Vec2& p) {
  double d = std::numeric_limits<double>::infinity();
  for (const Polygon& polygon : polygons) d = std::min(d, signed_distance(polygon, p).distance_m);
  for (const Disc& disc : discs) d = std::min(d, (p - disc.center_m).norm() - disc.radius_m);
  return d;
}

TEST(RayCastProperty, AgreesWithSphereTracingOnTheSignedDistance) {
  Rng rng(77);
  int hits = 0;
  int misses = 0;
  for (int scene = 0; scene < 60; ++scene) {
    std::vector<Polygon> polygons;
    while (polygons.size() < 6) {
      const Vec2 center(rng.uniform(-4, 4), rng.uniform(-4, 4));
      try {
        polygons.emplace_back(
            test::random_star_polygon(rng, static_cast<int>(rng.uniform_int(3, 12)), center, 1.0));
      } catch (const Error&) {
      }
    }
    std::vector<Disc> discs;
    for (int k = 0; k < 4; ++k)
      discs.push_back({{rng.uniform(-4, 4), rng.uniform(-4, 4)}, rng.uniform(0.05, 0.3)});
    for (int ray = 0; ray < 100; ++ray) {
      const Vec2 origin(rng.uniform(-5, 5), rng.uniform(-5, 5));
      if (scene_distance(polygons, discs, origin) < 1e-3) continue;  // start outside every shape
      const double angle = rng.uniform(0, 2 * std::numbers::pi);
      const Vec2 direction(std::cos(angle), std::sin(angle));
      const double range = 6.0;
      const auto hit = cast_ray(origin, direction, range, polygons, discs);
      // The line-of-sight test answers whether there is a hit, at this range, at the hit's own
      // distance (which counts) and just short of it (which does not).
      EXPECT_EQ(ray_blocked(origin, direction, range, polygons, discs), hit.has_value());
      if (hit) {
        EXPECT_TRUE(ray_blocked(origin, direction, hit->distance_m, polygons, discs));
        EXPECT_FALSE(ray_blocked(origin, direction, std::nextafter(hit->distance_m, 0.0) * 0.999,
                                 polygons, discs));
      }
      // Sphere tracing: steps of the scene distance never pass the first boundary crossing.
      double t = 0.0;
      bool traced_hit = false;
      for (int it = 0; it < 200000 && t <= range; ++it) {
        const double d = scene_distance(polygons, discs, origin + t * direction);
        if (d < 1e-10) {
          traced_hit = true;
          break;
        }
        t += d;
      }
      if (traced_hit && t <= range - 1e-6) {
        ASSERT_TRUE(hit) << "missed a hit at " << t;
        EXPECT_NEAR(hit->distance_m, t, 1e-7);
        ++hits;
      } else if (!traced_hit) {
        EXPECT_FALSE(hit) << "reported a hit at " << hit->distance_m;
        ++misses;
      }
      if (hit) {
        // Every point before the hit is outside all shapes; the hit is on a boundary.
        for (int s = 0; s < 50; ++s) {
          const double before = hit->distance_m * s / 50.0;
          EXPECT_GT(scene_distance(polygons, discs, origin + before * direction), -1e-12);
        }
        EXPECT_NEAR(scene_distance(polygons, discs, origin + hit->distance_m * direction), 0.0,
                    1e-9);
      }
    }
  }
  EXPECT_GT(hits, 1000);
  EXPECT_GT(misses, 300);
}

}  // namespace
}  // namespace safeform::geometry
