#include "safeform/perception/clustering.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "safeform/core/error.hpp"
#include "safeform/geometry/convex_hull.hpp"
#include "safeform/geometry/polygon.hpp"

namespace safeform::perception {
namespace {

/// A cluster's end whose range, extrapolated one beam on, comes this close to the sensor's range
/// may continue out of range (range noise) [m].
constexpr double kRangeLimitBandM = 0.03;

/// Distance from p to the line through a and b (to a when a == b).
double distance_to_chord(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double length = ab.norm();
  if (length < 1e-12) return (p - a).norm();
  return std::abs(cross(ab, p - a)) / length;
}

/// Appends to `cuts` the split points of points[first..last] (Douglas–Peucker).
void split(std::span<const Vec2> points, std::size_t first, std::size_t last, double tolerance,
           std::vector<std::size_t>& cuts) {
  if (last <= first + 1) return;
  std::size_t worst = first;
  double worst_distance = 0.0;
  for (std::size_t i = first + 1; i < last; ++i) {
    const double d = distance_to_chord(points[i], points[first], points[last]);
    if (d > worst_distance) {
      worst_distance = d;
      worst = i;
    }
  }
  if (worst_distance <= tolerance) return;
  split(points, first, worst, tolerance, cuts);
  cuts.push_back(worst);
  split(points, worst, last, tolerance, cuts);
}

/// Convex hull of the points, each drawn toward its viewpoint by its noise bound, and of their
/// copies pushed `depth` beyond that bound; a square behind them when that is degenerate (one
/// point, or points along a beam).
geometry::Polygon piece(std::span<const Vec2> points, std::span<const Vec2> viewpoints,
                        std::span<const double> noise_bounds, double depth) {
  std::vector<Vec2> near(points.size());
  std::vector<Vec2> pushed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec2& p = points[i];
    const Vec2 away = p - viewpoints[i];
    const double n = away.norm();
    const Vec2 direction = n > 1e-12 ? Vec2(away / n) : Vec2::UnitX();
    near[i] = p - noise_bounds[i] * direction;
    pushed[i] = p + (noise_bounds[i] + depth) * direction;
  }
  const double min_area_m2 = 0.5e-4 * depth * depth;
  // Seen from one viewpoint, in scan order (a cluster), the face and its pushed copy are each
  // ordered round the viewpoint, and their hull needs no sort.
  const bool one_viewpoint = std::all_of(viewpoints.begin(), viewpoints.end(),
                                         [&](const Vec2& v) { return v == viewpoints.front(); });
  std::optional<std::vector<Vec2>> ordered_hull;
  if (one_viewpoint && !points.empty()) {
    ordered_hull = geometry::convex_hull_of_rays(near, pushed, viewpoints.front());
  }
  std::optional<geometry::Polygon> hull;
  if (ordered_hull) {
    hull = geometry::Polygon::from_hull(std::move(*ordered_hull), min_area_m2);
  } else {
    std::vector<Vec2> cloud;
    cloud.reserve(2 * points.size());
    cloud.insert(cloud.end(), near.begin(), near.end());
    cloud.insert(cloud.end(), pushed.begin(), pushed.end());
    hull = geometry::Polygon::hull_of(cloud, min_area_m2);
  }
  if (hull) return std::move(*hull);
  // The obstacle lies beyond what was seen: a square behind the points' centre, its near side
  // centred there, facing the mean viewpoint.
  Vec2 centre = Vec2::Zero();
  Vec2 viewpoint = Vec2::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    centre += near[i] / static_cast<double>(points.size());
    viewpoint += viewpoints[i] / static_cast<double>(points.size());
  }
  const Vec2 away = centre - viewpoint;
  const Vec2 a = away.norm() > 1e-12 ? Vec2(away.normalized()) : Vec2::UnitX();
  const Vec2 b = 0.5 * depth * Vec2(-a.y(), a.x());
  const Vec2 back = centre + depth * a;
  return geometry::Polygon({centre - b, back - b, back + b, centre + b});
}

}  // namespace

void ClusterParams::validate() const {
  require_parameter(jump_m >= 0.0, "perception", "jump_m", ">= 0");
  require_parameter(jump_spacings >= 0.0, "perception", "jump_spacings", ">= 0");
  require_parameter(max_gap_beams >= 0, "perception", "max_gap_beams", ">= 0");
  require_parameter(min_points >= 1, "perception", "min_points", ">= 1");
  require_parameter(teammate_margin_m >= 0.0, "perception", "teammate_margin_m", ">= 0");
  require_parameter(split_tolerance_m > 0.0, "perception", "split_tolerance_m", "> 0");
  require_parameter(thickness_m > 0.0, "perception", "thickness_m", "> 0");
  require_parameter(noise_sigmas >= 0.0, "perception", "noise_sigmas", ">= 0");
}

std::vector<Cluster> cluster_scan(const Scan& scan, std::span<const geometry::Disc> teammates,
                                  const ClusterParams& params) {
  const std::size_t beams = scan.ranges_m.size();
  // Which beams carry a usable (non-teammate) return.
  std::vector<char> usable(beams, 0);
  for (std::size_t k = 0; k < beams; ++k) {
    if (!scan.hit(k)) continue;
    const Vec2 p = scan.point_m(k);
    usable[k] = std::none_of(teammates.begin(), teammates.end(), [&](const geometry::Disc& d) {
      const double reach = d.radius_m + params.teammate_margin_m;
      return (p - d.center_m).squaredNorm() <= reach * reach;
    });
  }
  const bool full_circle = std::abs(static_cast<double>(beams) * scan.angle_step_rad -
                                    2.0 * 3.14159265358979323846) < 1e-9;
  // Start right after a break so that a cluster wrapping past the last beam stays whole.
  std::size_t start = 0;
  if (full_circle) {  // (a full ring of returns starts anywhere)
    const auto empty = std::find(usable.begin(), usable.end(), 0);
    if (empty != usable.end()) start = static_cast<std::size_t>(empty - usable.begin());
  }
  std::vector<Cluster> clusters;
  Cluster current;
  double last_range = 0.0;
  int gap = 0;
  const auto close = [&] {
    if (static_cast<int>(current.points_m.size()) >= params.min_points) {
      clusters.push_back(std::move(current));
    }
    current = Cluster{};
  };
  for (std::size_t i = 0, k = start; i < beams; ++i, k = k + 1 == beams ? 0 : k + 1) {
    if (!usable[k]) {
      ++gap;
      if (gap > params.max_gap_beams && !current.beams.empty()) close();
      continue;
    }
    const double r = scan.ranges_m[k];
    if (!current.beams.empty()) {
      const auto skipped = static_cast<double>(gap + 1);
      const double allowed = params.jump_m + params.jump_spacings * skipped *
                                                 std::max(r, last_range) * scan.angle_step_rad;
      if (std::abs(r - last_range) > allowed) close();
    }
    if (!current.beams.empty()) current.missing_beams += gap;
    gap = 0;
    current.beams.push_back(k);
    current.points_m.push_back(scan.point_m(k));
    current.max_range_m = std::max(current.max_range_m, r);
    last_range = r;
  }
  if (!current.beams.empty()) close();
  // Whether the end beam `end` of a cluster, continued by `step` (±1) and preceded by `inner`,
  // is a silhouette. Continued at the rate its range grows toward the end, the surface may leave
  // the sensor's range at the next beam.
  const auto silhouette = [&](std::size_t end, std::size_t inner, int step) {
    const double r = scan.ranges_m[end];
    const double growth = std::max(0.0, r - scan.ranges_m[inner]);
    if (r + growth + kRangeLimitBandM > scan.max_range_m) return false;
    const auto next = static_cast<std::ptrdiff_t>(end) + step;
    const auto count = static_cast<std::ptrdiff_t>(beams);
    if (!full_circle && (next < 0 || next >= count)) return false;  // the field of view's edge
    const auto k = static_cast<std::size_t>((next + count) % count);
    if (!scan.hit(k)) return true;
    return usable[k] && scan.ranges_m[k] > r;  // a teammate or a nearer return occludes it
  };
  for (Cluster& c : clusters) {
    const std::size_t n = c.beams.size();
    c.first_is_silhouette =
        silhouette(c.beams.front(), c.beams[std::min<std::size_t>(1, n - 1)], -1);
    c.last_is_silhouette = silhouette(c.beams.back(), c.beams[n >= 2 ? n - 2 : 0], +1);
  }
  return clusters;
}

std::vector<BoundaryRun> boundary_runs(std::span<const Vec2> points_m, double tolerance_m) {
  std::vector<BoundaryRun> runs;
  if (points_m.empty()) return runs;
  std::vector<std::size_t> cuts{0};
  split(points_m, 0, points_m.size() - 1, tolerance_m, cuts);
  cuts.push_back(points_m.size() - 1);
  for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
    runs.push_back({cuts[c], cuts[c + 1] - cuts[c] + 1});
  }
  return runs;
}

std::vector<geometry::Polygon> boundary_pieces(std::span<const Vec2> points,
                                               std::span<const Vec2> viewpoints,
                                               std::span<const double> noise_bounds,
                                               const ClusterParams& params) {
  if (viewpoints.size() != points.size() || noise_bounds.size() != points.size()) {
    throw Error("boundary_pieces: one viewpoint and one noise bound per point are required");
  }
  std::vector<geometry::Polygon> pieces;
  for (const BoundaryRun& run : boundary_runs(points, params.split_tolerance_m)) {
    pieces.push_back(piece(points.subspan(run.first, run.count),
                           viewpoints.subspan(run.first, run.count),
                           noise_bounds.subspan(run.first, run.count), params.thickness_m));
  }
  return pieces;
}

std::vector<geometry::Polygon> cluster_pieces(const Cluster& cluster, const Vec2& sensor_m,
                                              double range_noise_m, const ClusterParams& params) {
  const std::vector<Vec2> viewpoints(cluster.points_m.size(), sensor_m);
  const std::vector<double> noise_bounds(cluster.points_m.size(),
                                         params.noise_sigmas * range_noise_m);
  return boundary_pieces(cluster.points_m, viewpoints, noise_bounds, params);
}

double sampling_margin_m(const Cluster& cluster, const Scan& scan) {
  return 0.5 * cluster.max_range_m * scan.angle_step_rad;
}

double cluster_confidence(const Cluster& cluster) {
  const auto returned = static_cast<double>(cluster.beams.size());
  return returned / (returned + static_cast<double>(cluster.missing_beams));
}

}  // namespace safeform::perception
