#include "safeform/geometry/convex_hull.hpp"

#include <algorithm>

#include "safeform/core/error.hpp"

namespace safeform::geometry {
namespace {

/// The hull's vertex order: by x, then y.
bool lexicographically_before(const Vec2& a, const Vec2& b) {
  return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
}

}  // namespace

std::vector<Vec2> convex_hull(std::span<const Vec2> points_m) {
  std::vector<Vec2> hull;
  std::vector<Vec2> sorted;
  convex_hull(points_m, hull, sorted);
  return hull;
}

void convex_hull(std::span<const Vec2> points_m, std::vector<Vec2>& hull_m,
                 std::vector<Vec2>& sorted_m) {
  std::vector<Vec2>& sorted = sorted_m;
  sorted.assign(points_m.begin(), points_m.end());
  if (!std::all_of(sorted.begin(), sorted.end(), [](const Vec2& p) { return p.allFinite(); })) {
    throw Error("convex_hull: every point must be finite");
  }
  std::sort(sorted.begin(), sorted.end(), lexicographically_before);
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  std::vector<Vec2>& hull = hull_m;
  if (sorted.size() < 3) {
    hull.assign(sorted.begin(), sorted.end());
    return;
  }

  // Andrew's monotone chain: lower hull left to right, then upper hull right to left. A vertex is
  // popped unless the chain turns strictly left there, which drops collinear points.
  hull.resize(2 * sorted.size());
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
}

std::optional<std::vector<Vec2>> convex_hull_of_rays(std::span<const Vec2> near_m,
                                                     std::span<const Vec2> far_m,
                                                     const Vec2& viewpoint_m) {
  if (near_m.size() != far_m.size()) {
    throw Error("convex_hull_of_rays: one far point per near point is required");
  }
  const auto finite = [](const Vec2& p) { return p.allFinite(); };
  if (!viewpoint_m.allFinite() || !std::all_of(near_m.begin(), near_m.end(), finite) ||
      !std::all_of(far_m.begin(), far_m.end(), finite)) {
    throw Error("convex_hull_of_rays: every point must be finite");
  }
  const std::size_t n = near_m.size();
  if (n < 2) return std::nullopt;
  // Each ray strictly counter-clockwise of the one before and of the first, so every ray lies
  // within less than π of the first.
  const Vec2 first_ray = near_m[0] - viewpoint_m;
  for (std::size_t i = 1; i < n; ++i) {
    const Vec2 ray = near_m[i] - viewpoint_m;
    if (!(cross(near_m[i - 1] - viewpoint_m, ray) > 0.0) || !(cross(first_ray, ray) > 0.0)) {
      return std::nullopt;
    }
  }
  // Counter-clockwise, the hull runs along the near side from the last ray to the first, out along
  // the first ray, and back along the far side. Each chain pops a vertex unless it turns strictly
  // left there, as convex_hull does.
  std::vector<Vec2> hull;
  hull.reserve(2 * n);
  const auto push = [&](const Vec2& p, std::size_t chain_start) {
    while (hull.size() >= chain_start + 2 &&
           !(cross(hull.back() - hull[hull.size() - 2], p - hull[hull.size() - 2]) > 0.0)) {
      hull.pop_back();
    }
    hull.push_back(p);
  };
  for (std::size_t i = n; i-- > 0;) push(near_m[i], 0);
  const std::size_t far_start = hull.size();
  for (std::size_t i = 0; i < n; ++i) push(far_m[i], far_start);
  // convex_hull's order starts at the lowest x, then lowest y.
  const auto lowest = std::min_element(hull.begin(), hull.end(), lexicographically_before);
  std::rotate(hull.begin(), lowest, hull.end());
  return hull;
}

}  // namespace safeform::geometry
