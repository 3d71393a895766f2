// Geometry kernels: signed distance, ray casting, and convex hull against Boost.Geometry.
//
//   build/release/bin/geometry_bench
#include <benchmark/benchmark.h>

#include <boost/geometry.hpp>
#include <boost/geometry/geometries/multi_point.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "per_call_timer.hpp"
#include "safeform/core/random.hpp"
#include "safeform/geometry/convex_hull.hpp"
#include "safeform/geometry/raycast.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::bench {
namespace {

namespace bg = boost::geometry;
using BgPoint = bg::model::d2::point_xy<double>;

// A regular-ish polygon with `vertices` corners of radius 0.3 m at `center`.
geometry::Polygon blob(Rng& rng, int vertices, const Vec2& center) {
  std::vector<Vec2> ring;
  for (int k = 0; k < vertices; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / vertices;
    ring.emplace_back(center + rng.uniform(0.2, 0.3) * Vec2(std::cos(angle), std::sin(angle)));
  }
  return geometry::Polygon(ring);
}

void bm_signed_distance(benchmark::State& state) {
  Rng rng(1);
  const geometry::Polygon polygon = blob(rng, static_cast<int>(state.range(0)), Vec2::Zero());
  std::vector<Vec2> queries;
  for (int i = 0; i < 1024; ++i) queries.emplace_back(rng.uniform(-1, 1), rng.uniform(-1, 1));
  PerCallTimer timer;
  std::size_t next = 0;
  for (auto _ : state) {
    const Vec2& q = queries[next++ % queries.size()];
    timer.time([&] { benchmark::DoNotOptimize(geometry::signed_distance(polygon, q)); });
  }
  timer.publish(state);
}
BENCHMARK(bm_signed_distance)->Arg(4)->Arg(8)->Arg(32);

// One 360-beam scan among 10 polygons and 19 discs (a robot in a 20-robot team).
void bm_lidar_scan(benchmark::State& state) {
  Rng rng(2);
  std::vector<geometry::Polygon> polygons;
  for (int i = 0; i < 10; ++i)
    polygons.push_back(blob(rng, 6, {rng.uniform(-1.5, 1.5), rng.uniform(-1, 1)}));
  std::vector<geometry::Disc> discs;
  for (int i = 0; i < 19; ++i)
    discs.push_back({{rng.uniform(-1.5, 1.5), rng.uniform(-1, 1)}, 0.055});
  const Vec2 origin(0.0, 1.05);  // above the field, so every beam starts outside every shape
  PerCallTimer timer;
  for (auto _ : state) {
    timer.time([&] {
      for (int beam = 0; beam < 360; ++beam) {
        const double angle = 2.0 * std::numbers::pi * beam / 360.0;
        benchmark::DoNotOptimize(geometry::cast_ray(origin, Vec2(std::cos(angle), std::sin(angle)),
                                                    1.5, polygons, discs));
      }
    });
  }
  timer.publish(state);
}
BENCHMARK(bm_lidar_scan);

std::vector<Vec2> hull_points(int count) {
  Rng rng(3);
  std::vector<Vec2> points;
  for (int i = 0; i < count; ++i) points.emplace_back(rng.normal(0, 1), rng.normal(0, 1));
  return points;
}

void bm_convex_hull_safeform(benchmark::State& state) {
  const std::vector<Vec2> points = hull_points(static_cast<int>(state.range(0)));
  PerCallTimer timer;
  for (auto _ : state) timer.time([&] { benchmark::DoNotOptimize(geometry::convex_hull(points)); });
  timer.publish(state);
}
BENCHMARK(bm_convex_hull_safeform)->Arg(16)->Arg(64)->Arg(360);

// Boost.Geometry, including the conversion from and to safeform's point type that a caller pays.
void bm_convex_hull_boost(benchmark::State& state) {
  const std::vector<Vec2> points = hull_points(static_cast<int>(state.range(0)));
  PerCallTimer timer;
  for (auto _ : state) {
    timer.time([&] {
      bg::model::multi_point<BgPoint> input;
      input.reserve(points.size());
      for (const Vec2& p : points) input.emplace_back(p.x(), p.y());
      bg::model::polygon<BgPoint, false> hull;
      bg::convex_hull(input, hull);
      std::vector<Vec2> out;
      out.reserve(hull.outer().size());
      for (const BgPoint& p : hull.outer()) out.emplace_back(p.x(), p.y());
      benchmark::DoNotOptimize(out);
    });
  }
  timer.publish(state);
}
BENCHMARK(bm_convex_hull_boost)->Arg(16)->Arg(64)->Arg(360);

}  // namespace
}  // namespace safeform::bench

BENCHMARK_MAIN();
