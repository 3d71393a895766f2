#include "safeform/perception/clustering.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "safeform/core/angles.hpp"
#include "safeform/core/error.hpp"
#include "safeform/geometry/convex_hull.hpp"
#include "safeform/geometry/polygon.hpp"

namespace safeform::perception {
namespace {

/// A cluster's end whose range, extrapolated one beam on, comes this close to the sensor's range
/// may continue out of range (range noise) [m].
constexpr double kRangeLimitBandM = 0.03;

/// Missing returns past a cluster's end after which the same surface resuming shows them to be
/// dropouts (a run of 5 dropouts at a 5 % rate is a 3e-7 event).
constexpr int kResumeBeams = 4;

/// cluster_scan passes over exact copies of a teammate disc among at most this many discs.
constexpr std::size_t kMaxDiscsChecked = 64;

/// A cluster end's range growth a beam is the mean over this many beams toward its end.
constexpr std::size_t kGrowthBeams = 3;

/// Half the width of the piece behind a lone point [m]: a sliver, so that the piece has an area.
constexpr double kSliverHalfWidthM = 0.005;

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
/// copies pushed `depth` beyond that bound; a sliver behind them when that is degenerate (one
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
  // The obstacle lies beyond what was seen: a sliver behind the points' centre, its near side
  // centred there, facing the mean viewpoint. What was seen says only that a surface passes
  // there; how far it runs to either side is the margin's to cover (the beam spacing in view, a
  // cell out of view), not the piece's.
  Vec2 centre = Vec2::Zero();
  Vec2 viewpoint = Vec2::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    centre += near[i] / static_cast<double>(points.size());
    viewpoint += viewpoints[i] / static_cast<double>(points.size());
  }
  const Vec2 away = centre - viewpoint;
  const Vec2 a = away.norm() > 1e-12 ? Vec2(away.normalized()) : Vec2::UnitX();
  const Vec2 b = kSliverHalfWidthM * Vec2(-a.y(), a.x());
  const Vec2 back = centre + depth * a;
  return geometry::Polygon({centre - b, back - b, back + b, centre + b});
}

/// Below this sine of the angle between two face lines their meeting point is no corner (15°).
constexpr double kMinCornerSine = 0.2588;

/// Below this sine of the angle between a beam and an end segment their meeting point is too
/// sensitive to the segment's noise to extend the end to (20°).
constexpr double kMinEndSine = 0.342;

/// How much a point at parameter u along the line through two points (0 at the first, 1 at the
/// second) may move when each of them moves by 1.
double extrapolation_factor(double u) {
  return std::abs(1.0 - u) + std::abs(u);
}

/// A restored corner: where two face lines meet, and its noise bound [m].
struct Corner {
  Vec2 point_m;
  double noise_bound_m;
};

/// Where the line through points a0, a1 of the chain meets the line through b0, b1, with the noise
/// bound that the four points' bounds give it, if the lines meet at kMinCornerSine or more.
std::optional<Corner> meet(const BoundaryChain& chain, std::size_t a0, std::size_t a1,
                           std::size_t b0, std::size_t b1) {
  const auto& p = chain.points_m;
  const auto& bound = chain.noise_bounds_m;
  const Vec2 ea = p[a1] - p[a0];
  const Vec2 eb = p[b1] - p[b0];
  const double turn = cross(ea, eb);
  const double lengths = ea.norm() * eb.norm();
  if (lengths < 1e-18 || std::abs(turn) < kMinCornerSine * lengths) return std::nullopt;
  const double u = cross(p[b0] - p[a0], eb) / turn;
  const Vec2 x = p[a0] + u * ea;
  const double v = (x - p[b0]).dot(eb) / eb.squaredNorm();
  // A line moved by δ across itself moves the meeting point by δ/sin φ along the other.
  const double moved = extrapolation_factor(u) * std::max(bound[a0], bound[a1]) +
                       extrapolation_factor(v) * std::max(bound[b0], bound[b1]);
  return Corner{x, moved * lengths / std::abs(turn)};
}

/// Signed distance of x from the chord through points i and j of the chain, positive toward
/// their viewpoints (outside the surface).
double outward_offset(const BoundaryChain& chain, const Vec2& x, std::size_t i, std::size_t j) {
  const Vec2& a = chain.points_m[i];
  const Vec2 chord = chain.points_m[j] - a;
  const double length = chord.norm();
  if (length < 1e-12) return 0.0;
  const Vec2 view = 0.5 * (chain.viewpoints_m[i] + chain.viewpoints_m[j]);
  const double side = cross(chord, view - a) >= 0.0 ? 1.0 : -1.0;
  return side * cross(chord, x - a) / length;
}

}  // namespace

void BoundaryChain::push_back(const Vec2& point_m, const Vec2& viewpoint_m, double noise_bound_m,
                              bool is_coarse) {
  points_m.push_back(point_m);
  viewpoints_m.push_back(viewpoint_m);
  noise_bounds_m.push_back(noise_bound_m);
  coarse.push_back(is_coarse ? 1 : 0);
}

void BoundaryChain::clear() {
  points_m.clear();
  viewpoints_m.clear();
  noise_bounds_m.clear();
  coarse.clear();
}

BoundaryChain restore_corners(const BoundaryChain& chain, double reach_m,
                              double max_noise_bound_m) {
  BoundaryChain out;
  restore_corners(chain, reach_m, max_noise_bound_m, out);
  return out;
}

void restore_corners(const BoundaryChain& chain, double reach_m, double max_noise_bound_m,
                     BoundaryChain& out) {
  const std::size_t m = chain.size();
  const auto& p = chain.points_m;
  const auto& bound = chain.noise_bounds_m;
  // Whether point k lies on the line through points a and b, within their noise bounds (a face
  // line, not one tilted through a mean that straddles a corner). Points off the chain pass.
  const auto on_line = [&](std::ptrdiff_t k, std::size_t a, std::size_t b) {
    if (k < 0 || static_cast<std::size_t>(k) >= m) return true;
    const auto i = static_cast<std::size_t>(k);
    return std::abs(outward_offset(chain, p[i], a, b)) <= bound[i] + bound[a] + bound[b];
  };
  out.clear();
  // One pass: whether a corner was restored at or next to points i − 1, i and i + 1 (a corner at
  // i marks all three), and where point i − 1 went in `out`. Point i − 1's turn is judged once
  // the corner at i is decided, the last that can mark it.
  bool restored_before = false;
  bool restored_here = false;
  bool restored_after = false;
  std::size_t placed_before = 0;
  for (std::size_t i = 0; i < m; ++i) {
    const std::size_t placed_here = out.size();
    out.push_back(p[i], chain.viewpoints_m[i], bound[i], chain.coarse[i] != 0);
    if (i >= 1 && (p[i] - p[i - 1]).norm() > reach_m) {
      out.coarse[placed_before] = out.coarse[placed_here] = 1;  // both ends of a long segment
    }
    // The faces on either side, one point away, each a line through two points that a third
    // continues, meet beyond point i (a mean that straddles the corner, or the last before it).
    if (i >= 2 && i + 2 < m) {
      const auto k = static_cast<std::ptrdiff_t>(i);
      if (on_line(k - 3, i - 2, i - 1) && on_line(k + 3, i + 1, i + 2)) {
        const std::optional<Corner> corner = meet(chain, i - 2, i - 1, i + 1, i + 2);
        if (corner && corner->noise_bound_m <= max_noise_bound_m &&
            (corner->point_m - p[i]).norm() <= reach_m &&
            outward_offset(chain, corner->point_m, i - 1, i + 1) > 0.0) {
          out.push_back(corner->point_m, chain.viewpoints_m[i], corner->noise_bound_m, false);
          restored_before = restored_here = restored_after = true;
        }
      }
    }
    // A convex turn at point i − 1 left without a restored corner.
    if (i >= 2) {
      const std::size_t j = i - 1;
      const double turn_m = outward_offset(chain, p[j], j - 1, j + 1);
      if (turn_m > bound[j - 1] + bound[j] + bound[j + 1] && !restored_before) {
        out.coarse[placed_before] = 1;
      }
    }
    restored_before = restored_here;
    restored_here = restored_after;
    restored_after = false;
    placed_before = placed_here;
  }
}

bool extend_end_to_beam(BoundaryChain& chain, bool front, const Vec2& sensor_m,
                        const Vec2& return_m, double return_bound_m, double reach_m,
                        double max_noise_bound_m) {
  const std::size_t m = chain.size();
  if (m < 2) return false;
  const std::size_t end = front ? 0 : m - 1;
  const std::size_t inner = front ? 1 : m - 2;
  const Vec2& a = chain.points_m[end];
  const Vec2 along = a - chain.points_m[inner];  // outward along the end segment
  const double length = along.norm();
  const Vec2 beam = return_m - sensor_m;
  const double range = beam.norm();
  if (length < 1e-12 || range < 1e-12) return false;
  const Vec2 direction = beam / range;
  const double sine = cross(direction, along) / length;
  if (std::abs(sine) < kMinEndSine) return false;
  const double t = cross(a - sensor_m, along) / (sine * length);  // along the beam [m]
  const Vec2 meeting = sensor_m + t * direction;
  const double beyond = (meeting - a).dot(along) / length;
  const double segment_bound = std::max(chain.noise_bounds_m[end], chain.noise_bounds_m[inner]) *
                               extrapolation_factor(1.0 + std::max(0.0, beyond) / length);
  if (beyond > reach_m || segment_bound > max_noise_bound_m ||
      std::abs(t - range) > return_bound_m + segment_bound / std::abs(sine)) {
    return false;
  }
  chain.coarse[end] = 0;
  if (beyond <= 0.0) return true;
  const auto at = [&](auto& v) { return front ? v.begin() : v.end(); };
  chain.points_m.insert(at(chain.points_m), meeting);
  chain.viewpoints_m.insert(at(chain.viewpoints_m), sensor_m);
  chain.noise_bounds_m.insert(at(chain.noise_bounds_m), segment_bound);
  chain.coarse.insert(at(chain.coarse), 0);
  return true;
}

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

namespace {

// Marks unusable the returns of `scan` within `margin_m` of teammate disc `d`; `farthest_m` is at
// least the range of every return. Only the beams whose direction can pass within that reach are
// tested: those within asin(reach / distance) of the disc's bearing (bounded above by
// tan(asin(reach / distance)) plus approximate_atan2's error), one beam more either side against
// round-off, a turn either way included (the interval may straddle beam 0); all of them when the
// sensor is within reach, and none when the disc is out of the returns' reach.
void drop_returns_within(const Scan& scan, const geometry::Disc& d, double margin_m,
                         double farthest_m, std::vector<char>& usable) {
  const double reach = d.radius_m + margin_m;
  const auto test = [&](std::size_t k) {
    if (usable[k] != 0 && (scan.point_m(k) - d.center_m).squaredNorm() <= reach * reach) {
      usable[k] = 0;
    }
  };
  const auto beams = static_cast<std::ptrdiff_t>(usable.size());
  const Vec2 to_disc = d.center_m - scan.sensor_pose.position_m;
  // (squared distances: no square root on the way to the common early return)
  const double distance_squared = to_disc.squaredNorm();
  const double out_of_reach = farthest_m + reach;
  if (beams == 0 || !(distance_squared <= out_of_reach * out_of_reach)) return;
  const double step = scan.angle_step_rad;
  if (!(distance_squared > reach * reach) || !(step > 0.0)) {
    for (std::size_t k = 0; k < usable.size(); ++k) test(k);
    return;
  }
  // tan(asin(reach / distance)) ≥ asin(reach / distance), plus the bearing's error [rad]
  const double half =
      reach / std::sqrt(distance_squared - reach * reach) + kApproximateAtan2ErrorRad;
  // The bearing from beam 0, in [0, 2π); beams lie in [0, 2π) from it. In beams below.
  constexpr double kTurn = 2.0 * std::numbers::pi;
  const Vec2& beam0 = scan.direction(0);
  double bearing = approximate_atan2(cross(beam0, to_disc), beam0.dot(to_disc));
  if (bearing < 0.0) bearing += kTurn;
  const double per_rad = 1.0 / step;
  const double half_beams = half * per_rad;
  const double last_beam = static_cast<double>(beams - 1);
  for (const double turns : {-1.0, 0.0, 1.0}) {
    const double centre = (bearing + turns * kTurn) * per_rad;
    const double low = centre - half_beams - 1.0;
    const double high = centre + half_beams + 1.0;
    if (high < 0.0 || low > last_beam) continue;  // (wholly before beam 0 or past the last)
    const auto first = static_cast<std::ptrdiff_t>(std::max(0.0, std::floor(low)));
    const auto last = static_cast<std::ptrdiff_t>(std::min(last_beam, std::ceil(high)));
    for (std::ptrdiff_t k = first; k <= last; ++k) test(static_cast<std::size_t>(k));
  }
}

}  // namespace

std::vector<Cluster> cluster_scan(const Scan& scan, std::span<const geometry::Disc> teammates,
                                  double range_noise_m, const ClusterParams& params) {
  ScanClusters out;
  cluster_scan(scan, teammates, range_noise_m, params, out);
  return std::move(out.clusters);
}

void cluster_scan(const Scan& scan, std::span<const geometry::Disc> teammates, double range_noise_m,
                  const ClusterParams& params, ScanClusters& out) {
  const std::size_t beams = scan.ranges_m.size();
  // Which beams carry a usable (non-teammate) return.
  std::vector<char>& usable = out.usable;
  usable.resize(beams);
  double farthest_m = 0.0;
  for (std::size_t k = 0; k < beams; ++k) {
    usable[k] = scan.hit(k) ? 1 : 0;
    if (usable[k] != 0) farthest_m = std::max(farthest_m, scan.ranges_m[k]);
  }
  // A teammate often comes twice, from its message and from its beacon, at one position: the
  // copy would test the same beams again. Past kMaxDiscsChecked the pairwise check would cost
  // about what it saves, and copies are tested again.
  const bool check_copies = teammates.size() <= kMaxDiscsChecked;
  for (std::size_t a = 0; a < teammates.size(); ++a) {
    const geometry::Disc& d = teammates[a];
    const auto same = [&](const geometry::Disc& e) {
      return e.center_m == d.center_m && e.radius_m == d.radius_m;
    };
    if (check_copies && std::any_of(teammates.begin(), teammates.begin() + a, same)) continue;
    drop_returns_within(scan, d, params.teammate_margin_m, farthest_m, usable);
  }
  const bool full_circle = scan.full_circle();
  // Whether a return at range r starts a new cluster after one at last_range with `gap` unusable
  // beams between them.
  const auto jumps = [&](double r, double last_range, std::ptrdiff_t gap) {
    const auto skipped = static_cast<double>(gap + 1);
    const double allowed = params.jump_m + params.jump_spacings * skipped *
                                               std::max(r, last_range) * scan.angle_step_rad;
    return std::abs(r - last_range) > allowed;
  };
  const auto breaks = [&](double r, double last_range, int gap) {
    return gap > params.max_gap_beams || jumps(r, last_range, gap);
  };
  // A full ring starts at a break, so that no cluster is cut where the ring is joined: after a gap
  // too wide to bridge or at a range jump, not at a dropout inside a face. (A ring without a
  // break is one cluster, from beam 0.)
  std::size_t start = 0;
  if (full_circle) {
    std::optional<std::size_t> previous;  // the last usable beam before beam 0, if any
    for (std::size_t k = beams; k-- > 0;) {
      if (usable[k]) {
        previous = k;
        break;
      }
    }
    for (std::size_t k = 0; previous && k < beams; ++k) {
      if (!usable[k]) continue;
      const auto gap = static_cast<int>((k + beams - *previous - 1) % beams);
      if (breaks(scan.ranges_m[k], scan.ranges_m[*previous], gap)) {
        start = k;
        break;
      }
      previous = k;
    }
  }
  // The cluster being built is clusters[kept], in storage kept from earlier scans where there is.
  std::vector<Cluster>& clusters = out.clusters;
  std::size_t kept = 0;
  const auto current = [&]() -> Cluster& { return clusters[kept]; };
  const auto restart = [&] {
    if (kept == clusters.size()) clusters.emplace_back();
    Cluster& c = current();
    c.beams.clear();
    c.points_m.clear();
    c.max_range_m = 0.0;
    c.missing_beams = 0;
    c.first_is_silhouette = c.last_is_silhouette = false;
  };
  restart();
  double last_range = 0.0;
  int gap = 0;
  const auto close = [&] {
    if (static_cast<int>(current().points_m.size()) >= params.min_points) ++kept;
    restart();
  };
  for (std::size_t i = 0, k = start; i < beams; ++i, k = k + 1 == beams ? 0 : k + 1) {
    if (!usable[k]) {
      ++gap;
      if (gap > params.max_gap_beams && !current().beams.empty()) close();
      continue;
    }
    const double r = scan.ranges_m[k];
    if (!current().beams.empty() && breaks(r, last_range, gap)) close();
    Cluster& c = current();
    if (!c.beams.empty()) c.missing_beams += gap;
    gap = 0;
    c.beams.push_back(k);
    c.points_m.push_back(scan.point_m(k));
    c.max_range_m = std::max(c.max_range_m, r);
    last_range = r;
  }
  if (!current().beams.empty()) close();
  clusters.resize(kept);
  // Whether a cluster's first (or last) return is a silhouette. Its range grows toward the end
  // by `growth` a beam (the mean over its last kGrowthBeams): continued at that rate, the surface
  // may leave the sensor's range at the next beam, or go on to the next return, farther but
  // within twice that growth and the noise bound of a range step (a face met at a grazing angle,
  // cut at a range jump). Where the same surface resumes past a few missing returns, they were
  // dropouts. In each case the end is no silhouette.
  const auto count = static_cast<std::ptrdiff_t>(beams);
  const auto beam_after = [&](std::size_t end,
                              std::ptrdiff_t offset) -> std::optional<std::size_t> {
    const std::ptrdiff_t k = static_cast<std::ptrdiff_t>(end) + offset;
    if (!full_circle && (k < 0 || k >= count)) return std::nullopt;  // the field of view's edge
    return static_cast<std::size_t>(((k % count) + count) % count);
  };
  const double step_noise_m = std::numbers::sqrt2 * params.noise_sigmas * range_noise_m;
  const auto silhouette = [&](const Cluster& c, bool first) {
    const std::size_t n = c.beams.size();
    const std::size_t end = first ? c.beams.front() : c.beams.back();
    const std::ptrdiff_t step = first ? -1 : +1;
    const std::size_t back = std::min<std::size_t>(kGrowthBeams, n - 1);
    const std::size_t inner = first ? c.beams[back] : c.beams[n - 1 - back];
    const double r = scan.ranges_m[end];
    const double growth =
        back == 0 ? 0.0 : std::max(0.0, (r - scan.ranges_m[inner]) / static_cast<double>(back));
    if (r + growth + kRangeLimitBandM > scan.max_range_m) return false;
    const std::optional<std::size_t> next = beam_after(end, step);
    if (!next) return false;
    if (scan.hit(*next)) {
      if (!usable[*next]) return false;  // a teammate occludes it
      const double beyond = scan.ranges_m[*next];
      return beyond > r && beyond - r > 2.0 * growth + step_noise_m;  // (nearer: it occludes)
    }
    for (std::ptrdiff_t missing = 1; missing <= kResumeBeams; ++missing) {
      const std::optional<std::size_t> k = beam_after(end, step * (missing + 1));
      if (!k) return true;
      if (!scan.hit(*k)) continue;
      const double beyond = scan.ranges_m[*k];
      return usable[*k] && jumps(beyond, r, missing) && beyond > r;
    }
    return true;
  };
  for (Cluster& c : clusters) {
    c.first_is_silhouette = silhouette(c, true);
    c.last_is_silhouette = silhouette(c, false);
  }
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
  return sampling_margin_m(cluster.max_range_m, scan.angle_step_rad);
}

double sampling_margin_m(double range_m, double beam_spacing_rad) {
  return 0.5 * range_m * beam_spacing_rad;
}

double cluster_confidence(const Cluster& cluster) {
  const auto returned = static_cast<double>(cluster.beams.size());
  return returned / (returned + static_cast<double>(cluster.missing_beams));
}

}  // namespace safeform::perception
