#include "safeform/geometry/convex_hull.hpp"

#include <algorithm>

#include "safeform/core/error.hpp"

namespace safeform::geometry {

std::vector<Vec2> convex_hull(std::span<const Vec2> points_m) {
  std::vector<Vec2> sorted(points_m.begin(), points_m.end());
  if (!std::all_of(sorted.begin(), sorted.end(), [](const Vec2& p) { return p.allFinite(); })) {
    throw Error("convex_hull: every point must be finite");
  }
  std::sort(sorted.begin(), sorted.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  if (sorted.size() < 3) return sorted;

  // Andrew's monotone chain: lower hull left to right, then upper hull right to left. A vertex is
  // popped unless the chain turns strictly left there, which drops collinear points.
  std::vector<Vec2> hull(2 * sorted.size());
  std::size_t k = 0;
  const auto turns_left = [&](const Vec2& p) {
    return cross(hull[k - 1] - hull[k - 2], p - hull[k - 2]) > 0.0;
  };
  for (const Vec2& p : sorted) {
    while (k >= 2 && !turns_left(p)) --k;
    hull[k++] = p;
  }
  const std::size_t lower_size = k + 1;
  for (auto it = sorted.rbegin() + 1; it != sorted.rend(); ++it) {
    while (k >= lower_size && !turns_left(*it)) --k;
    hull[k++] = *it;
  }
  hull.resize(k - 1);  // the last point repeats the first
  return hull;
}

}  // namespace safeform::geometry
