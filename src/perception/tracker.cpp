#include "safeform/perception/tracker.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <numeric>
#include <optional>

#include "safeform/core/error.hpp"
#include "safeform/geometry/lattice_index.hpp"

namespace safeform::perception {
namespace {

/// Variance floor of a point-to-line residual [m²], so that noise-free scans do not give the
/// filter infinite information.
constexpr double kRegistrationNoiseFloorM2 = 0.002 * 0.002;

/// Variance of a new track's position [m²]: its model frame is placed at its first centroid, and
/// its model is expressed in that frame, so the position is known by construction.
constexpr double kOriginVarianceM2 = 1e-8;

/// ICP re-matches at most this many times, and stops once the correction moves less than
/// kIcpConvergedM [m].
constexpr int kIcpIterations = 3;
constexpr double kIcpConvergedM = 1e-4;

/// Slack of the registration's matching [m]: the cells searched for a return's match reach this far
/// beyond the gate, so a return without a match is known to stay without one while the correction
/// moves less than this.
constexpr double kMatchSlackM = 0.01;

/// Safety margin of the tests that a match stands, against rounding [m].
constexpr double kMatchStableMarginM = 1e-9;

/// A scan registers against a track's model only if at least this fraction of its returns match.
constexpr double kMinMatchedFraction = 0.3;

/// The registration measures a direction only if its normals constrain it at least this fraction
/// as much as the best-constrained direction.
constexpr double kMinRelativeSupport = 0.1;
/// A model surfel is superseded by a newer one of the same stretch of surface facing within 18° of
/// it (the cosine of that angle). Wider, the blended normals at a corner let a face's newest view
/// drop the corner's older surfels, which alone register the motion along that face.
constexpr double kSupersedeMinCosine = 0.95;

/// A corner of a remembered outline is restored within this many memory cells of its means.
constexpr double kCornerReachCells = 2.0;

/// A restored corner or end is kept only while its noise bound is at most this many memory cells:
/// the half cell of margin that a face in view would otherwise keep for it.
constexpr double kMaxRestoredBoundCells = 0.5;

/// A chain's stretch, which takes the sampling margin of its farthest point, spans at most this
/// ratio of ranges from where its points were seen: a corridor's wall seen from inside reaches from
/// beside the robot, 0.14 m, to 2.5 m away, and its far end's margin, 2.2 cm, would close it.
constexpr double kMaxStretchRangeRatio = 2.0;

/// A silhouette end's footprint along its surface is taken to span at most r·Δθ/kMinFootprintSine
/// (a surface met within 3° of its beam).
constexpr double kMinFootprintSine = 0.05;

/// The returns' centroid of a cluster bounded by silhouettes measures its shift only while the
/// beams sample its outline about evenly: the stretch of surface one beam spans, r·Δθ/sin α for a
/// surface met at the angle α, varies by at most this factor along it. Beyond, the returns crowd
/// where the surface is nearest the sensor and their mean slides with the viewpoint (a corridor's
/// wall seen from inside spans 20 to 40; a 1.2 m wall seen head-on from 0.45 m, 3).
constexpr double kMaxEvenFootprintRatio = 4.0;

/// Key of the cell (i, j) of a grid: sorting keys orders cells by i, then j, so the cells (i, j..k)
/// have consecutive keys. Indices are clamped to ±2³⁰ (cells beyond are merged).
std::int64_t cell_key(std::int64_t i, std::int64_t j) {
  constexpr std::int64_t kLimit = std::int64_t{1} << 30;
  return std::clamp(i, -kLimit, kLimit) * (std::int64_t{1} << 32) +
         (std::clamp(j, -kLimit, kLimit) + (std::int64_t{1} << 31));
}

/// Key of the cell holding `point_m` in a grid of squares of 1/cells_per_m [m].
std::int64_t cell_of(const Vec2& point_m, double cells_per_m) {
  return cell_key(geometry::lattice_index(point_m.x(), cells_per_m),
                  geometry::lattice_index(point_m.y(), cells_per_m));
}

/// Calls visit(key) for the key of every cell within reach_cells cells of the one holding
/// `point_m` along each axis, the (2·reach_cells + 1)² of them in a fixed order.
template <class Visit>
void for_each_cell_around(const Vec2& point_m, double cells_per_m, int reach_cells,
                          const Visit& visit) {
  const std::int64_t i0 = geometry::lattice_index(point_m.x(), cells_per_m);
  const std::int64_t j0 = geometry::lattice_index(point_m.y(), cells_per_m);
  for (int di = -reach_cells; di <= reach_cells; ++di) {
    for (int dj = -reach_cells; dj <= reach_cells; ++dj) visit(cell_key(i0 + di, j0 + dj));
  }
}

/// An open-addressing table from cell keys to item indices (Fibonacci hashing, linear probing),
/// over storage that the caller keeps between uses.
class CellTable {
 public:
  using Entry = std::pair<std::int64_t, std::size_t>;  // (cell key, item index)

  /// An empty table for up to `keys` keys, in `storage`.
  CellTable(std::vector<Entry>& storage, std::size_t keys) : table_(storage) {
    while ((std::size_t{1} << bits_) < 2 * keys) ++bits_;
    mask_ = (std::size_t{1} << bits_) - 1;
    table_.assign(mask_ + 1, {kEmpty, 0});
  }

  /// The entry of `cell`, or the empty entry where it would go (its key is then kEmpty).
  Entry& slot(std::int64_t cell) {
    std::size_t at = static_cast<std::size_t>(
        (static_cast<std::uint64_t>(cell) * 0x9E3779B97F4A7C15ULL) >> (64 - bits_));
    while (table_[at].first != kEmpty && table_[at].first != cell) at = (at + 1) & mask_;
    return table_[at];
  }

  /// Files `index` under `cell` unless the cell already holds an item.
  void add(std::int64_t cell, std::size_t index) {
    Entry& entry = slot(cell);
    if (entry.first == kEmpty) entry = {cell, index};
  }

  /// The item filed under `cell`, if any.
  [[nodiscard]] std::optional<std::size_t> find(std::int64_t cell) {
    const Entry& entry = slot(cell);
    if (entry.first != cell) return std::nullopt;
    return entry.second;
  }

  /// The key of an empty entry (no cell_key).
  static constexpr std::int64_t kEmpty = std::numeric_limits<std::int64_t>::min();

 private:
  std::vector<Entry>& table_;
  int bits_ = 4;
  std::size_t mask_ = 0;
};

/// Adds each of `fresh` to `items`: one item per cell (Item::cell, a cell key). Each fresh item
/// is filed under the cell refile(item, held) names, where held(cell) is the item a cell holds
/// so far (nullptr for none); an item filed under a cell that already holds one is merged into it
/// with merge(held, fresh). The items' order is unchanged and new cells are appended in order.
/// `storage` is the cell table's scratch. `placed`, when given, receives the index each fresh
/// item ended in.
template <class Item, class Merge, class Refile>
void merge_by_cell(std::vector<Item>& items, std::span<const Item> fresh,
                   std::vector<CellTable::Entry>& storage, const Merge& merge, const Refile& refile,
                   std::vector<std::size_t>* placed = nullptr) {
  if (placed != nullptr) placed->clear();
  CellTable table(storage, items.size() + fresh.size());
  for (std::size_t i = 0; i < items.size(); ++i) table.add(items[i].cell, i);
  const auto held = [&](std::int64_t cell) -> const Item* {
    const std::optional<std::size_t> at = table.find(cell);
    return at ? &items[*at] : nullptr;
  };
  for (const Item& item : fresh) {
    const std::int64_t cell = refile(item, held);
    auto& entry = table.slot(cell);
    if (entry.first == cell) {
      merge(items[entry.second], item);
    } else {
      entry = {cell, items.size()};
      items.push_back(item);
      items.back().cell = cell;
    }
    if (placed != nullptr) placed->push_back(entry.second);
  }
}

/// merge_by_cell keeping the newest item of each cell.
template <class Item>
void keep_newest_in_cell(std::vector<Item>& items, std::span<const Item> fresh,
                         std::vector<std::pair<std::int64_t, std::size_t>>& table) {
  merge_by_cell(
      items, fresh, table, [](Item& held, const Item& item) { held = item; },
      [](const Item& item, const auto& /*held*/) { return item.cell; });
}

/// Sorts a track's clusters (indices into `clusters`) in scan order round the sensor. On a full
/// ring, which has no first beam, they start after the widest gap between them, so that the first
/// and the last are the track's outer ends in view.
void order_round_sensor(std::vector<std::size_t>& of, const std::vector<Cluster>& clusters,
                        const Scan& scan) {
  if (of.size() < 2) return;
  std::sort(of.begin(), of.end(), [&](std::size_t a, std::size_t b) {
    return clusters[a].beams.front() < clusters[b].beams.front();
  });
  if (!scan.full_circle()) return;
  const std::size_t beams = scan.ranges_m.size();
  std::size_t first = 0;
  std::size_t widest = 0;
  for (std::size_t i = 0; i < of.size(); ++i) {
    const std::size_t next = (i + 1) % of.size();
    const std::size_t gap =
        (clusters[of[next]].beams.front() + beams - clusters[of[i]].beams.back()) % beams;
    if (gap > widest) {
      widest = gap;
      first = next;
    }
  }
  std::rotate(of.begin(), of.begin() + static_cast<std::ptrdiff_t>(first), of.end());
}

/// The covariance with its variances raised to at least `floor_m2` in every direction.
Eigen::Matrix2d at_least(const Eigen::Matrix2d& covariance_m2, double floor_m2) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> principal;
  principal.computeDirect(covariance_m2);
  const Eigen::Vector2d variances = principal.eigenvalues().cwiseMax(floor_m2);
  return principal.eigenvectors() * variances.asDiagonal() * principal.eigenvectors().transpose();
}

/// Whether the beams sample the ordered returns `points` of one cluster about evenly
/// (kMaxEvenFootprintRatio), judged where `normals` (their local surface normals) are known.
bool sampled_evenly(const std::vector<Vec2>& points, const std::vector<Vec2>& normals,
                    const Vec2& sensor_m) {
  double least = std::numeric_limits<double>::infinity();
  double most = 0.0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (normals[k].isZero()) continue;
    const Vec2 ray = points[k] - sensor_m;
    const double range_m = ray.norm();
    // r / sin α, with sin α = |n·ray| / r floored at kMinFootprintSine.
    const double span =
        range_m * range_m / std::max(std::abs(normals[k].dot(ray)), kMinFootprintSine * range_m);
    least = std::min(least, span);
    most = std::max(most, span);
  }
  return most <= kMaxEvenFootprintRatio * least;
}

/// Mean of the returns: where a track is looked for in the next scan.
Vec2 centroid(const std::vector<Vec2>& points) {
  Vec2 mean = Vec2::Zero();
  for (const Vec2& p : points) mean += p;
  return mean / static_cast<double>(points.size());
}

/// How far a return may lie from the mean of `count` earlier returns in a memory cell of side
/// `cell_m` and still be the same stretch of surface: the cell's diagonal plus the noise bound of
/// their difference [m].
double consistency_bound_m(double cell_m, double noise_bound_m, int count) {
  return std::numbers::sqrt2 * cell_m +
         noise_bound_m * std::sqrt(1.0 + 1.0 / static_cast<double>(count));
}

/// Two cell means are twins, one stretch of surface on either side of a cell border, only where
/// their normals agree within 30°: a return at a cluster's end faces the sensor for want of a
/// normal, and at a grazing view that is far off the surface's, so that a neighbour along the
/// surface looked like one across it.
constexpr double kTwinNormalCos = 0.866;

/// The beam of `scan` that points nearest to `point_m` from the sensor, if the point lies within
/// the scan's field of view.
std::optional<std::size_t> beam_toward(const Scan& scan, const Vec2& point_m) {
  const Vec2 offset = point_m - scan.sensor_pose.position_m;
  const auto beams = static_cast<long>(scan.ranges_m.size());
  if (beams == 0 || offset.squaredNorm() < 1e-18) return std::nullopt;
  const double from_first =
      std::atan2(offset.y(), offset.x()) - scan.sensor_pose.heading_rad - scan.first_angle_rad;
  if (scan.full_circle()) {
    const long k = std::lround(from_first / scan.angle_step_rad) % beams;
    return static_cast<std::size_t>(k < 0 ? k + beams : k);
  }
  const long k =
      std::lround(std::remainder(from_first, 2.0 * std::numbers::pi) / scan.angle_step_rad);
  if (k < 0 || k >= beams) return std::nullopt;
  return static_cast<std::size_t>(k);
}

/// The range [m] at which the ray from the sensor toward `point_m` meets the segment between the
/// returns of beam k, the beam nearest that ray, and of its neighbour on the point's side, where
/// both returned from one cluster (`beam_cluster`: the cluster of each beam's return, −1 for none):
/// the surface this scan sees along that ray, whatever the angle the beams meet it at.
std::optional<double> interpolated_range_m(const Scan& scan, std::span<const int> beam_cluster,
                                           std::size_t k, const Vec2& point_m) {
  const Vec2& sensor = scan.sensor_pose.position_m;
  const Vec2 toward = (point_m - sensor).normalized();
  const auto beams = scan.ranges_m.size();
  const bool counter_clockwise = cross(scan.direction(k), toward) >= 0.0;
  std::size_t j = 0;
  if (counter_clockwise) {
    if (k + 1 == beams && !scan.full_circle()) return std::nullopt;
    j = (k + 1) % beams;
  } else {
    if (k == 0 && !scan.full_circle()) return std::nullopt;
    j = (k + beams - 1) % beams;
  }
  if (!scan.hit(k) || !scan.hit(j) || beam_cluster[k] < 0 || beam_cluster[k] != beam_cluster[j]) {
    return std::nullopt;
  }
  const Vec2 a = scan.point_m(k);
  const Vec2 along = scan.point_m(j) - a;
  const double denominator = cross(toward, along);
  if (std::abs(denominator) < 1e-12) return std::nullopt;
  return cross(a - sensor, along) / denominator;
}

}  // namespace

void TrackerParams::validate() const {
  clusters.validate();
  require_parameter(association_gate_m > 0.0, "perception", "association_gate_m", "> 0");
  require_parameter(max_speed_mps > 0.0, "perception", "max_speed_mps", "> 0");
  require_parameter(registration_gate_m > 0.0, "perception", "registration_gate_m", "> 0");
  require_parameter(normal_radius_m > 0.0, "perception", "normal_radius_m", "> 0");
  require_parameter(min_registration_points >= 1, "perception", "min_registration_points", ">= 1");
  require_parameter(model_cell_m > 0.0, "perception", "model_cell_m", "> 0");
  require_parameter(centroid_sigma_m > 0.0, "perception", "centroid_sigma_m", "> 0");
  require_parameter(centroid_gate_m > 0.0, "perception", "centroid_gate_m", "> 0");
  require_parameter(jerk_density > 0.0, "perception", "jerk_density", "> 0");
  require_parameter(initial_velocity_sigma_mps > 0.0, "perception", "initial_velocity_sigma_mps",
                    "> 0");
  require_parameter(initial_acceleration_sigma_mps2 > 0.0, "perception",
                    "initial_acceleration_sigma_mps2", "> 0");
  require_parameter(static_confirm_s >= 0.0, "perception", "static_confirm_s", ">= 0");
  require_parameter(static_speed_mps >= 0.0, "perception", "static_speed_mps", ">= 0");
  require_parameter(min_updates_moving >= 1, "perception", "min_updates_moving", ">= 1");
  require_parameter(mover_confirm_s >= 0.0, "perception", "mover_confirm_s", ">= 0");
  require_parameter(mover_release_s > 0.0, "perception", "mover_release_s", "> 0");
  require_parameter(memory_s > 0.0, "perception", "memory_s", "> 0");
  require_parameter(memory_cell_m > 0.0, "perception", "memory_cell_m", "> 0");
  require_parameter(memory_average_cap >= 1, "perception", "memory_average_cap", ">= 1");
}

ObstacleTracker::ObstacleTracker(const TrackerParams& params, double range_noise_m)
    : params_(params), range_noise_m_(range_noise_m) {
  params_.validate();
  if (!(range_noise_m >= 0.0)) throw Error("perception: range noise must be >= 0");
  const double noise_bound_m = params_.clusters.noise_sigmas * range_noise_m;
  if (!(params_.clusters.split_tolerance_m > noise_bound_m)) {
    throw Error(fmt::format(
        "perception parameter split_tolerance_m ({} m) must exceed the noise bound noise_sigmas·σ "
        "({} m), or noisy faces break into slivers",
        params_.clusters.split_tolerance_m, noise_bound_m));
  }
}

void ObstacleTracker::local_normals(const std::vector<Vec2>& points, std::vector<Vec2>& normals) {
  // The normal of each inner return is the minor axis of the returns within normal_radius_m of it
  // along the boundary. The windows' moments come from prefix sums, taken relative to the first
  // return to keep them small.
  const std::size_t n = points.size();
  normals.assign(n, Vec2::Zero());
  if (n < 3) return;
  prefix_.assign(n + 1, PrefixMoments{});
  const Vec2& reference = points.front();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 q = points[i] - reference;
    const PrefixMoments& before = prefix_[i];
    prefix_[i + 1] = {before.sum + q, before.xx + q.x() * q.x(), before.xy + q.x() * q.y(),
                      before.yy + q.y() * q.y()};
  }
  const double radius_squared = params_.normal_radius_m * params_.normal_radius_m;
  for (std::size_t j = 1; j + 1 < n; ++j) {
    std::size_t first = j;
    while (first > 0 && (points[first - 1] - points[j]).squaredNorm() <= radius_squared) --first;
    std::size_t last = j;
    while (last + 1 < n && (points[last + 1] - points[j]).squaredNorm() <= radius_squared) ++last;
    if (last - first < 2) continue;
    const PrefixMoments& lo = prefix_[first];
    const PrefixMoments& hi = prefix_[last + 1];
    const auto count = static_cast<double>(last - first + 1);
    const Vec2 mean = (hi.sum - lo.sum) / count;
    const double xx = hi.xx - lo.xx - count * mean.x() * mean.x();
    const double xy = hi.xy - lo.xy - count * mean.x() * mean.y();
    const double yy = hi.yy - lo.yy - count * mean.y() * mean.y();
    // The major axis is at half the angle of (xx − yy, 2xy); the normal is perpendicular to it.
    const double spread = std::sqrt((xx - yy) * (xx - yy) + 4.0 * xy * xy);
    const double cos_double = spread > 0.0 ? (xx - yy) / spread : 1.0;
    const Eigen::Array2d halves =
        Eigen::Array2d(0.5 * (1.0 + cos_double), 0.5 * (1.0 - cos_double)).max(0.0).sqrt();
    normals[j] = Vec2(-std::copysign(halves[1], xy), halves[0]);
  }
}

void ObstacleTracker::compute_surfels(const std::vector<Vec2>& points,
                                      const std::vector<Vec2>& normals, double time_s) {
  for (std::size_t j = 0; j < points.size(); ++j) {
    if (!normals[j].isZero()) surfels_.push_back({points[j], normals[j], time_s});
  }
}

Eigen::Matrix2d ObstacleTracker::end_covariance(const Cluster& cluster, bool first,
                                                const Scan& scan) const {
  const std::size_t n = cluster.points_m.size();
  const std::size_t k = first ? cluster.beams.front() : cluster.beams.back();
  const Vec2& beam = scan.direction(k);
  Eigen::Matrix2d covariance = range_noise_m_ * range_noise_m_ * beam * beam.transpose();
  if (n < 2) return covariance;
  const Vec2& end = first ? cluster.points_m.front() : cluster.points_m.back();
  const Vec2& inner = first ? cluster.points_m[1] : cluster.points_m[n - 2];
  const Vec2 along = end - inner;
  if (along.norm() < 1e-12) return covariance;
  const Vec2 tangent = along.normalized();
  // One beam spacing at the end's range spans r·Δθ/sin α of a surface met at an angle α.
  const double sine = std::max(std::abs(cross(beam, tangent)), kMinFootprintSine);
  const double footprint_m = scan.ranges_m[k] * scan.angle_step_rad / sine;
  return covariance + footprint_m * footprint_m / 12.0 * tangent * tangent.transpose();
}

void ObstacleTracker::predict(TrackState& state, double dt_s) const {
  Matrix6d f = Matrix6d::Identity();
  const Eigen::Matrix2d i2 = Eigen::Matrix2d::Identity();
  f.block<2, 2>(0, 2) = dt_s * i2;
  f.block<2, 2>(0, 4) = 0.5 * dt_s * dt_s * i2;
  f.block<2, 2>(2, 4) = dt_s * i2;
  // White jerk of density q.
  const double q = params_.jerk_density;
  const double t2 = dt_s * dt_s;
  const double t3 = t2 * dt_s;
  Eigen::Matrix3d block;
  block << t3 * t2 / 20.0, t2 * t2 / 8.0, t3 / 6.0, t2 * t2 / 8.0, t3 / 3.0, t2 / 2.0, t3 / 6.0,
      t2 / 2.0, dt_s;
  Matrix6d noise;
  for (Eigen::Index r = 0; r < 3; ++r) {
    for (Eigen::Index c = 0; c < 3; ++c) noise.block<2, 2>(2 * r, 2 * c) = q * block(r, c) * i2;
  }
  state.state = f * state.state;
  state.covariance = f * state.covariance * f.transpose() + noise;
}

ObstacleTracker::Registration ObstacleTracker::correct(TrackState& state,
                                                       const std::vector<Vec2>& points,
                                                       const std::optional<Shift>& shift,
                                                       double dt_s) {
  const Vec2 predicted = state.state.head<2>();
  // Each matched return measures the normal offset with the noise of two returns (the scan's and
  // the model's).
  const double noise_m2 = 2.0 * range_noise_m_ * range_noise_m_ + kRegistrationNoiseFloorM2;
  const Eigen::Matrix2d position_information = state.covariance.topLeftCorner<2, 2>().inverse();
  // Point-to-line normal equations a·Δ = b for the correction Δ of the predicted position,
  // re-matched a few times (ICP). Each match uses the most probable Δ so far, given the
  // prediction's uncertainty, so that a direction the normals barely constrain stays put.
  Vec2 correction = Vec2::Zero();
  Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
  Vec2 b = Vec2::Zero();
  const bool registrable =
      !state.model.empty() && static_cast<int>(points.size()) >= params_.min_registration_points;
  // The model, one surfel per model cell, indexed on those cells: the (2r + 1)² cells around a
  // return hold every surfel within gate + kMatchSlackM of it (at least). A model spread too wide
  // for the index is searched whole.
  const double gate = params_.registration_gate_m;
  const double cell = params_.model_cell_m;
  const int reach_cells = static_cast<int>(std::ceil((gate + kMatchSlackM) / cell - 1e-9));
  bool indexed = false;
  if (registrable) indexed = index_model(state, reach_cells);
  // Matches the return `point` at the current correction: its nearest surfel within the gate, and
  // how near any other surfel may be (the runner-up, or the nearest when none is within the gate;
  // at most as far as the cells searched reach). The 3 × 3 cells around the return are searched
  // first: a surfel found within one cell of it is the nearest of all; otherwise the (2r + 1)²
  // cells are.
  const auto match = [&](const Vec2& point, const Vec2& correction_now, Match& m) {
    const Vec2 local = point - predicted - correction_now;
    std::size_t nearest = geometry::LatticeIndex::kEmpty;
    double nearest_squared = std::numeric_limits<double>::infinity();
    double runner_up_squared = std::numeric_limits<double>::infinity();
    const auto visit = [&](std::size_t k, const Vec2& at) {  // (an empty cell is far away)
      const double squared = (local - at).squaredNorm();
      const bool nearer = squared <= nearest_squared;
      runner_up_squared = std::min(runner_up_squared, nearer ? nearest_squared : squared);
      nearest_squared = nearer ? squared : nearest_squared;
      nearest = nearer ? k : nearest;
    };
    double covered = std::numeric_limits<double>::infinity();  // no unvisited surfel is nearer [m]
    if (!indexed) {
      for (std::size_t k = 0; k < model_points_.size(); ++k) visit(k, model_points_[k]);
    } else {
      covered = cell;
      model_index_.for_each_cell_near(local, 1, visit);
      if (!(nearest_squared <= covered * covered)) {
        nearest = geometry::LatticeIndex::kEmpty;
        nearest_squared = runner_up_squared = std::numeric_limits<double>::infinity();
        covered = reach_cells * cell;
        model_index_.for_each_cell_near(local, reach_cells, visit);
      }
    }
    m.at = correction_now;
    if (nearest_squared <= gate * gate) {
      m.surfel = &state.model[nearest];
      m.others_m = std::min(std::sqrt(runner_up_squared), covered);
    } else {
      m.surfel = nullptr;
      m.others_m = std::min(std::sqrt(nearest_squared), covered);
    }
  };
  // Whether the match of the return `point`, found at m.at, is still what match() would find at
  // the current correction: every other surfel is still farther than the matched one, or than the
  // gate when there is none.
  const auto still_matched = [&](const Vec2& point, const Match& m) {
    const double others_now = m.others_m - (correction - m.at).norm() - kMatchStableMarginM;
    if (m.surfel == nullptr) return others_now > gate;
    const double squared = (point - predicted - correction - m.surfel->point_m).squaredNorm();
    return squared <= gate * gate && others_now > 0.0 && squared < others_now * others_now;
  };
  matches_.assign(points.size(), Match{});
  for (int iteration = 0; registrable && iteration < kIcpIterations; ++iteration) {
    // Returns whose match provably stands keep it; the others are matched again. When none is,
    // the solution below would repeat the last one: the ICP has converged.
    bool rematched = false;
    for (std::size_t p = 0; p < points.size(); ++p) {
      Match& m = matches_[p];
      if (iteration > 0 && still_matched(points[p], m)) continue;
      match(points[p], correction, m);
      rematched = true;
    }
    if (!rematched) break;
    Eigen::Matrix2d a_next = Eigen::Matrix2d::Zero();
    Vec2 b_next = Vec2::Zero();
    int matched = 0;
    for (std::size_t p = 0; p < points.size(); ++p) {
      const Surfel* nearest = matches_[p].surfel;
      if (nearest == nullptr) continue;
      const Vec2& n = nearest->normal;
      a_next += n * n.transpose();
      b_next += n * n.dot(points[p] - predicted - nearest->point_m);
      ++matched;
    }
    if (matched < params_.min_registration_points ||
        matched < kMinMatchedFraction * static_cast<double>(points.size())) {
      if (iteration == 0) return Registration::Mismatch;
      break;  // the previous match stands
    }
    // A principal direction constrained far less than the best one is left out: on a flat face
    // it is the face's own direction, which only the normals' noise seems to measure.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> principal;
    principal.computeDirect(a_next);
    const double strongest = principal.eigenvalues()[1];
    a.setZero();
    b.setZero();
    for (int k = 0; k < 2; ++k) {
      const double lambda = principal.eigenvalues()[k];
      if (lambda < kMinRelativeSupport * strongest) continue;
      const Vec2 e = principal.eigenvectors().col(k);
      a += lambda * e * e.transpose();
      b += e * e.dot(b_next);
    }
    const Vec2 previous = correction;
    correction = (a / noise_m2 + position_information).ldlt().solve(b / noise_m2);
    if (correction.norm() > gate) return Registration::Mismatch;
    if ((correction - previous).norm() < kIcpConvergedM) break;  // the matches would not change
  }
  // The filter update, in covariance form with the two measurements stacked: the registered
  // position (information a/σ², possibly singular) and the centroid's mean velocity (below).
  Eigen::Matrix<double, 4, 6> h = Eigen::Matrix<double, 4, 6>::Zero();  // measured quantities
  h.block<2, 2>(0, 0).setIdentity();
  h.block<2, 2>(2, 2).setIdentity();
  h.block<2, 2>(2, 4) = -0.5 * dt_s * Eigen::Matrix2d::Identity();
  Eigen::Matrix4d weight = Eigen::Matrix4d::Zero();    // information of the measurements
  Eigen::Vector4d weighted = Eigen::Vector4d::Zero();  // weight times the measured values
  const Eigen::Matrix2d registration_information = a / noise_m2;
  weight.topLeftCorner<2, 2>() = registration_information;
  weighted.head<2>() = (a * predicted + b) / noise_m2;
  // Directions the registration leaves unmeasured get a mean-velocity measurement of weight
  // c / (c + λ) per principal direction, for the information c of one shift, so that they do not
  // drift: the shift of what moves with the obstacle, short of jumps (re-segmentation). Without
  // one, the visible part is bounded by occlusions or the range limit and slides with the
  // viewpoint: a face without visible ends cannot show its motion along itself, so a registered
  // surface is taken to be at rest along its weak directions, and a cluster too small to
  // register keeps its prediction.
  // With C the shift's information and R the registration's, the weight is C(C + R)⁻¹C: C where
  // the registration measures nothing, c²/(c + λ) along a principal direction of both.
  const Vec2 predicted_shift = dt_s * (h.bottomRows<2>() * state.state);
  const bool shift_measures =
      shift && (shift->shift_m - predicted_shift).norm() <= params_.centroid_gate_m;
  if (dt_s > 0.0 && (shift_measures || (registrable && !shift))) {
    const double floor_m2 = params_.centroid_sigma_m * params_.centroid_sigma_m;
    const Eigen::Matrix2d shift_information =
        shift_measures ? Eigen::Matrix2d(shift->covariance_m2.inverse())
                       : Eigen::Matrix2d(Eigen::Matrix2d::Identity() / floor_m2);
    const Eigen::Matrix2d shift_weight =  // on the shift [1/m²]
        shift_information *
        (shift_information + registration_information).ldlt().solve(shift_information);
    const Eigen::Matrix2d velocity_weight = dt_s * dt_s * shift_weight;  // on the mean velocity
    weight.bottomRightCorner<2, 2>() = velocity_weight;
    if (shift_measures) weighted.tail<2>() = velocity_weight * (shift->shift_m / dt_s);
  }
  // With P the covariance, H the measured quantities and W their information:
  // P⁺ = (P⁻¹ + HᵀWH)⁻¹ = P − PHᵀS⁻¹WHP and x⁺ = x + PHᵀS⁻¹(w − WHx), S = I + WHPHᵀ,
  // which holds for a singular W (an unmeasured direction).
  const Eigen::Matrix<double, 6, 4> p_ht = state.covariance * h.transpose();
  const Eigen::Matrix4d s = Eigen::Matrix4d::Identity() + weight * (h * p_ht);
  const Eigen::Matrix<double, 6, 4> gain = p_ht * s.inverse();
  state.state += gain * (weighted - weight * (h * state.state));
  state.covariance -= gain * weight * p_ht.transpose();
  state.covariance = 0.5 * (state.covariance + state.covariance.transpose()).eval();
  return a.isZero() ? Registration::Unmeasured : Registration::Measured;
}

ObstacleTracker::Vector6d ObstacleTracker::initial_variances() const {
  const double sv = params_.initial_velocity_sigma_mps;
  const double sa = params_.initial_acceleration_sigma_mps2;
  Vector6d variances;
  variances << kOriginVarianceM2, kOriginVarianceM2, sv * sv, sv * sv, sa * sa, sa * sa;
  return variances;
}

bool ObstacleTracker::index_model(const TrackState& state, int reach_cells) {
  model_points_.clear();
  for (const Surfel& m : state.model) model_points_.push_back(m.point_m);
  return model_index_.build(model_points_, params_.model_cell_m, reach_cells);
}

double ObstacleTracker::averaged_noise_bound(int count) const {
  return params_.clusters.noise_sigmas * range_noise_m_ / std::sqrt(static_cast<double>(count));
}

void ObstacleTracker::add_chain_pieces(const BoundaryChain& chain, double beam_spacing_rad,
                                       double coarse_margin_m, double confidence, int track) {
  const double cell = params_.memory_cell_m;
  BoundaryChain& restored = restored_scratch_;
  restore_corners(chain, kCornerReachCells * cell, kMaxRestoredBoundCells * cell, restored);
  const std::size_t n = restored.size();
  const auto range_m = [&](std::size_t k) {
    return (restored.points_m[k] - restored.viewpoints_m[k]).norm();
  };
  const auto add = [&](std::size_t first, std::size_t count, bool coarse) {
    const auto span = [&](const auto& v) { return std::span(v).subspan(first, count); };
    double farthest_m = 0.0;
    for (std::size_t k = first; k < first + count; ++k) {
      farthest_m = std::max(farthest_m, range_m(k));
    }
    const double margin_m =
        sampling_margin_m(farthest_m, beam_spacing_rad) + (coarse ? coarse_margin_m : 0.0);
    for (geometry::Polygon& piece :
         boundary_pieces(span(restored.points_m), span(restored.viewpoints_m),
                         span(restored.noise_bounds_m), params_.clusters)) {
      estimates_.push_back(
          {std::move(piece), Vec2::Zero(), Vec2::Zero(), margin_m, confidence, track});
    }
  };
  if (n == 1) {
    add(0, 1, restored.coarse[0] != 0);
    return;
  }
  // Stretches of segments alike in coarseness (a segment is coarse where either end is) and
  // within a factor kMaxStretchRangeRatio in range from where their points were seen, each with
  // its own margin; neighbouring stretches share their end point.
  const auto coarse_segment = [&](std::size_t k) {
    return restored.coarse[k] != 0 || restored.coarse[k + 1] != 0;
  };
  std::size_t first = 0;
  double nearest_m = std::min(range_m(0), range_m(1));
  double farthest_m = std::max(range_m(0), range_m(1));
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double next_m = range_m(k + 1);
    const bool too_wide =
        beam_spacing_rad > 0.0 &&
        std::max(farthest_m, next_m) > kMaxStretchRangeRatio * std::min(nearest_m, next_m);
    if (coarse_segment(k) != coarse_segment(first) || too_wide) {
      add(first, k - first + 1, coarse_segment(first));
      first = k;
      nearest_m = farthest_m = range_m(k);
    }
    nearest_m = std::min(nearest_m, next_m);
    farthest_m = std::max(farthest_m, next_m);
  }
  add(first, n - first, coarse_segment(first));
}

void ObstacleTracker::merge_twins(std::vector<Remembered>& memory, std::vector<std::size_t>& placed,
                                  double normal_reach_m, int reach_cells) {
  const double cells_per_m = 1.0 / params_.memory_cell_m;
  const double tangent_reach_m = 0.5 * params_.memory_cell_m;
  CellTable by_cell(by_cell_scratch_, memory.size());  // the first item of each cell
  for (std::size_t i = 0; i < memory.size(); ++i) by_cell.add(memory[i].cell, i);
  // survivor_scratch_[i]: the item that item i was merged into (i itself while it stands).
  survivor_scratch_.resize(memory.size());
  std::iota(survivor_scratch_.begin(), survivor_scratch_.end(), std::size_t{0});
  const auto standing = [&](std::size_t i) {
    while (survivor_scratch_[i] != i) i = survivor_scratch_[i];
    return i;
  };
  for (const std::size_t seen : placed) {
    const std::size_t a = standing(seen);
    for_each_cell_around(memory[a].point_m, cells_per_m, reach_cells, [&](std::int64_t key) {
      const std::optional<std::size_t> other = by_cell.find(key);
      if (!other || standing(*other) != *other || *other == standing(a)) return;
      const std::size_t keep_index = standing(a);
      const Remembered& twin = memory[*other];
      const Remembered& kept = memory[keep_index];
      const Vec2 offset = twin.point_m - kept.point_m;
      if (std::abs(kept.normal.dot(twin.normal)) < kTwinNormalCos ||
          std::abs(kept.normal.dot(offset)) > normal_reach_m ||
          std::abs(cross(kept.normal, offset)) > tangent_reach_m) {
        return;
      }
      // The lighter joins the heavier, each weighted by its count; the merged point was seen
      // now, from where this scan saw it.
      const bool twin_keeps = twin.count > kept.count;
      const std::size_t into = twin_keeps ? *other : keep_index;
      const std::size_t from = twin_keeps ? keep_index : *other;
      Remembered& target = memory[into];
      const Remembered& source = memory[from];
      const int total = target.count + source.count;
      target.point_m = (target.count * target.point_m + source.count * source.point_m) / total;
      target.count = std::min(total, params_.memory_average_cap);
      target.seen_s = std::max(target.seen_s, source.seen_s);
      target.viewpoint_m = memory[keep_index].viewpoint_m;
      target.normal = memory[keep_index].normal;
      survivor_scratch_[from] = into;
    });
  }
  for (std::size_t& k : placed) k = standing(k);
  // Drop the merged items, keeping the order of the rest.
  index_scratch_.assign(memory.size(), 0);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < memory.size(); ++i) {
    if (survivor_scratch_[i] != i) continue;
    index_scratch_[i] = kept;
    if (kept != i) memory[kept] = memory[i];
    ++kept;
  }
  memory.resize(kept);
  for (std::size_t& k : placed) k = index_scratch_[k];
}

void ObstacleTracker::restart(TrackState& state, const Vec2& centroid_m,
                              const std::vector<Surfel>& seen, double time_s, bool keep_motion) {
  if (!keep_motion) state.state.setZero();
  state.state.head<2>() = centroid_m;
  state.covariance = initial_variances().asDiagonal();
  state.model.clear();
  remember_surface(state, seen, time_s);
}

void ObstacleTracker::remember_surface(TrackState& state, const std::vector<Surfel>& seen,
                                       double time_s) {
  const Vec2 origin = state.state.head<2>();
  const double cells_per_m = 1.0 / params_.model_cell_m;
  surfel_scratch_.clear();
  for (const Surfel& s : seen) {
    const Vec2 local = s.point_m - origin;
    surfel_scratch_.push_back({local, s.normal, s.seen_s, cell_of(local, cells_per_m)});
  }
  supersede(state.model, surfel_scratch_);
  keep_newest_in_cell(state.model, std::span<const Surfel>(surfel_scratch_), cell_scratch_);
  std::erase_if(state.model, [&](const Surfel& m) { return time_s - m.seen_s > params_.memory_s; });
}

void ObstacleTracker::supersede(std::vector<Surfel>& model, const std::vector<Surfel>& fresh) {
  if (fresh.empty() || model.empty()) return;
  const double gate = params_.registration_gate_m;
  const double cell = params_.model_cell_m;
  const int reach_cells = static_cast<int>(std::ceil(gate / cell - 1e-9));
  Eigen::AlignedBox2d reach;
  model_points_.clear();
  for (const Surfel& s : fresh) {
    model_points_.push_back(s.point_m);
    reach.extend(s.point_m);
  }
  reach.min().array() -= gate;
  reach.max().array() += gate;
  const bool indexed = model_index_.build(model_points_, cell, reach_cells);
  const auto superseded = [&](const Surfel& old) {
    if (!reach.contains(old.point_m)) return false;
    const auto sees_again = [&](std::size_t k, const Vec2& at) {
      const Vec2& normal = fresh[k].normal;
      const Vec2 offset = old.point_m - at;
      return normal.dot(old.normal) >= kSupersedeMinCosine &&
             std::abs(normal.dot(offset)) <= gate && std::abs(cross(normal, offset)) <= cell;
    };
    if (indexed) return model_index_.any_point_near(old.point_m, reach_cells, sees_again);
    for (std::size_t k = 0; k < fresh.size(); ++k) {
      if (sees_again(k, fresh[k].point_m)) return true;
    }
    return false;
  };
  std::erase_if(model, superseded);
}

Vec2 ObstacleTracker::predicted_origin(const TrackState& state, double time_s) {
  const double dt = time_s - state.track.last_seen_s;
  return state.state.head<2>() + dt * state.state.segment<2>(2) +
         0.5 * dt * dt * state.state.segment<2>(4);
}

void ObstacleTracker::predict_model_boxes(double time_s) {
  model_boxes_.clear();
  const double gate = params_.registration_gate_m;
  for (const TrackState& state : states_) {
    Eigen::AlignedBox2d box;  // (empty for an empty model)
    const Vec2 origin = predicted_origin(state, time_s);
    for (const Surfel& m : state.model) box.extend(origin + m.point_m);
    if (!box.isEmpty()) {
      box.min().array() -= gate;
      box.max().array() += gate;
    }
    model_boxes_.push_back(box);
  }
}

void ObstacleTracker::find_explaining_tracks(const std::vector<Cluster>& clusters,
                                             std::span<const char> needed, double time_s) {
  explainer_.assign(clusters.size(), {});
  const double gate = params_.registration_gate_m;
  const double cell = params_.model_cell_m;
  const int reach_cells = static_cast<int>(std::ceil(gate / cell - 1e-9));
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    if (needed[c]) explainer_[c].assign(clusters[c].points_m.size(), Explained{});
  }
  for (std::size_t s = 0; s < states_.size(); ++s) {
    const TrackState& state = states_[s];
    const Eigen::AlignedBox2d& box = model_boxes_[s];
    if (box.isEmpty()) continue;
    const Vec2 origin = predicted_origin(state, time_s);
    bool indexed = false;
    for (std::size_t c = 0; c < clusters.size(); ++c) {
      if (!needed[c]) continue;
      const std::vector<Vec2>& points = clusters[c].points_m;
      std::vector<Explained>& best = explainer_[c];
      for (std::size_t p = 0; p < points.size(); ++p) {
        if (!box.contains(points[p])) continue;
        if (!indexed) {
          if (!index_model(state, reach_cells)) break;  // too wide: skipped
          indexed = true;
        }
        const Vec2 local = points[p] - origin;
        double nearest_squared = gate * gate;
        model_index_.for_each_cell_near(local, reach_cells, [&](std::size_t, const Vec2& at) {
          nearest_squared = std::min(nearest_squared, (local - at).squaredNorm());
        });
        if (!(nearest_squared < gate * gate)) continue;
        Explained& e = best[p];
        if (nearest_squared < e.distance_squared_m2) {
          e = {static_cast<int>(s), nearest_squared, e.state};
        } else if (e.other < 0) {
          e.other = static_cast<int>(s);
        }
      }
    }
  }
}

std::vector<int> ObstacleTracker::claims(std::size_t cluster) const {
  std::vector<int> counts(states_.size(), 0);
  for (const Explained& e : explainer_[cluster]) {
    if (e.state >= 0) ++counts[static_cast<std::size_t>(e.state)];
  }
  return counts;
}

void ObstacleTracker::split_merged(std::vector<Cluster>& clusters, std::vector<int>& owner,
                                   double time_s) {
  owner.assign(clusters.size(), -1);
  // Clusters whose returns reach into the models of two tracks or more.
  std::vector<char> needed(clusters.size(), 0);
  bool any = false;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    Eigen::AlignedBox2d extent;
    for (const Vec2& p : clusters[c].points_m) extent.extend(p);
    int near = 0;
    for (const Eigen::AlignedBox2d& box : model_boxes_) {
      near += !box.isEmpty() && box.intersects(extent) ? 1 : 0;
    }
    needed[c] = near >= 2 ? 1 : 0;
    any = any || needed[c];
  }
  if (!any) return;
  find_explaining_tracks(clusters, needed, time_s);
  std::vector<Cluster> result;
  std::vector<int> result_owner;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    Cluster& cluster = clusters[c];
    const std::vector<int> counts = needed[c] ? claims(c) : std::vector<int>{};
    const auto claimed = [&](int s) { return s >= 0 && counts[static_cast<std::size_t>(s)] > 0; };
    const auto claimants = std::count_if(counts.begin(), counts.end(), [](int n) { return n > 0; });
    if (claimants < 2) {
      result.push_back(std::move(cluster));
      result_owner.push_back(-1);
      continue;
    }
    // Each return that one claimant alone explains is its; runs of the others between two runs of
    // one claimant are its too, and between runs of two claimants they are cut at their widest
    // step (where one surface ends and the other begins). Leading and trailing ones go with
    // their neighbouring run.
    const std::vector<Explained>& best = explainer_[c];
    const std::vector<Vec2>& returns = cluster.points_m;
    std::vector<int> label(best.size(), -1);
    for (std::size_t p = 0; p < best.size(); ++p) {
      if (claimed(best[p].state) && !claimed(best[p].other)) label[p] = best[p].state;
    }
    std::size_t previous = label.size();  // the last labelled return so far, if any
    for (std::size_t p = 0; p < label.size(); ++p) {
      if (label[p] < 0) continue;
      const std::size_t from = previous == label.size() ? 0 : previous;
      std::size_t cut = p;  // returns [from, cut) take the earlier label, [cut, p) this one
      if (previous != label.size() && label[previous] != label[p]) {
        double widest = -1.0;
        for (std::size_t q = previous + 1; q <= p; ++q) {
          const double step = (returns[q] - returns[q - 1]).squaredNorm();
          if (step > widest) {
            widest = step;
            cut = q;
          }
        }
      } else if (previous == label.size()) {
        cut = 0;
      }
      for (std::size_t q = from; q < p; ++q) {
        if (label[q] < 0) label[q] = q < cut ? label[previous] : label[p];
      }
      previous = p;
    }
    for (std::size_t q = previous + 1; q < label.size(); ++q) label[q] = label[previous];
    for (std::size_t p = 0; p < label.size();) {
      Cluster piece;
      std::size_t q = p;
      for (; q < label.size() && label[q] == label[p]; ++q) {
        piece.beams.push_back(cluster.beams[q]);
        piece.points_m.push_back(cluster.points_m[q]);
      }
      piece.max_range_m = cluster.max_range_m;
      // Where it touches another obstacle in view, an end is no silhouette.
      piece.first_is_silhouette = p == 0 && cluster.first_is_silhouette;
      piece.last_is_silhouette = q == label.size() && cluster.last_is_silhouette;
      result.push_back(std::move(piece));  // (however small: its track is known)
      result_owner.push_back(label[p]);
      p = q;
    }
  }
  clusters = std::move(result);
  owner = std::move(result_owner);
}

void ObstacleTracker::update(const Scan& scan, std::span<const geometry::Disc> teammates,
                             double time_s) {
  cluster_scan(scan, teammates, range_noise_m_, params_.clusters, scan_clusters_);
  std::vector<Cluster>& clusters = scan_clusters_.clusters;
  // A cluster that several tracks' models explain (obstacles that now touch in view) is split
  // between them.
  predict_model_boxes(time_s);
  std::vector<int> cluster_state;
  split_merged(clusters, cluster_state, time_s);
  std::vector<Vec2> centres;
  centres.reserve(clusters.size());
  for (const Cluster& c : clusters) centres.push_back(centroid(c.points_m));

  // Greedy one-to-one association by distance to each track's predicted centroid, within the gate.
  struct Pair {
    double distance;
    std::size_t cluster;
    std::size_t state;
  };
  std::vector<char> state_taken(states_.size(), 0);
  for (const int s : cluster_state) {
    if (s >= 0) state_taken[static_cast<std::size_t>(s)] = 1;
  }
  std::vector<Pair> pairs;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    if (cluster_state[c] >= 0) continue;
    for (std::size_t s = 0; s < states_.size(); ++s) {
      if (state_taken[s]) continue;
      const Track& t = states_[s].track;
      const Vec2 predicted = t.centroid_m + (time_s - t.last_seen_s) * t.velocity_mps;
      const double d = (centres[c] - predicted).norm();
      if (d <= params_.association_gate_m) pairs.push_back({d, c, s});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    return a.distance < b.distance || (a.distance == b.distance && a.cluster < b.cluster);
  });
  for (const Pair& p : pairs) {
    if (cluster_state[p.cluster] >= 0 || state_taken[p.state]) continue;
    cluster_state[p.cluster] = static_cast<int>(p.state);
    state_taken[p.state] = 1;
  }
  // A cluster left over that a track's model explains is a piece of it (the track split in view:
  // something passes in front of it), and moves with it.
  {
    std::vector<char> needed(clusters.size(), 0);
    bool any = false;
    for (std::size_t c = 0; c < clusters.size(); ++c) {
      needed[c] = cluster_state[c] < 0 ? 1 : 0;
      any = any || needed[c];
    }
    if (any) {
      find_explaining_tracks(clusters, needed, time_s);
      for (std::size_t c = 0; c < clusters.size(); ++c) {
        if (!needed[c]) continue;
        const std::vector<int> counts = claims(c);
        const auto best = std::max_element(counts.begin(), counts.end());
        const auto size = static_cast<int>(clusters[c].points_m.size());
        if (best != counts.end() && *best >= std::min(params_.min_registration_points, size) &&
            *best >= kMinMatchedFraction * static_cast<double>(size)) {
          cluster_state[c] = static_cast<int>(best - counts.begin());
        }
      }
    }
  }
  for (std::size_t c = 0; c < clusters.size(); ++c) {  // the rest start new tracks
    if (cluster_state[c] >= 0) continue;
    TrackState fresh;
    fresh.track = {.id = next_id_++,
                   .centroid_m = centres[c],
                   .updates = 0,
                   .last_seen_s = time_s,
                   .slow_since_s = time_s};
    cluster_state[c] = static_cast<int>(states_.size());
    states_.push_back(std::move(fresh));
  }

  // Each track seen now is updated with all its clusters' returns.
  const Vec2 sensor = scan.sensor_pose.position_m;
  cluster_normals_.resize(clusters.size());
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    local_normals(clusters[c].points_m, cluster_normals_[c]);
  }
  std::vector<std::vector<std::size_t>> clusters_of(states_.size());
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    clusters_of[static_cast<std::size_t>(cluster_state[c])].push_back(c);
  }
  for (std::vector<std::size_t>& of : clusters_of) order_round_sensor(of, clusters, scan);
  std::vector<Vec2> returns;
  for (std::size_t s = 0; s < states_.size(); ++s) {
    if (clusters_of[s].empty()) continue;
    returns.clear();
    surfels_.clear();
    for (const std::size_t c : clusters_of[s]) {
      const std::vector<Vec2>& piece = clusters[c].points_m;
      returns.insert(returns.end(), piece.begin(), piece.end());
      compute_surfels(piece, cluster_normals_[c], time_s);
    }
    // The track's outer ends in view, and whether each is the obstacle's silhouette.
    const Cluster& first = clusters[clusters_of[s].front()];
    const Cluster& last = clusters[clusters_of[s].back()];
    // The ends of a cluster too small to register are too coarse to measure motion.
    const auto registrable = [&](const Cluster& c) {
      return static_cast<int>(c.points_m.size()) >= params_.min_registration_points;
    };
    const bool first_silhouette = first.first_is_silhouette && registrable(first);
    const bool last_silhouette = last.last_is_silhouette && registrable(last);
    // An end's covariance is read only where the end is a silhouette, in this scan and the last.
    const ViewEnds ends{
        first.points_m.front(),
        last.points_m.back(),
        first_silhouette,
        last_silhouette,
        first_silhouette ? end_covariance(first, true, scan) : Eigen::Matrix2d::Zero(),
        last_silhouette ? end_covariance(last, false, scan) : Eigen::Matrix2d::Zero()};
    const Vec2 centre = centroid(returns);
    const std::vector<Surfel>& seen = surfels_;
    TrackState& state = states_[s];
    Track& t = state.track;
    if (t.updates == 0) {  // a new track
      restart(state, centre, seen, time_s, false);
      state.ends = ends;
      t.updates = 1;
      continue;
    }
    const double dt = time_s - t.last_seen_s;
    const Vector6d prior = state.state;
    const Matrix6d prior_covariance = state.covariance;
    predict(state, dt);
    // What measures the motion the registration leaves unmeasured: the centroid's shift where one
    // cluster, sampled about evenly, is bounded by silhouette ends on both sides (the whole
    // visible outline moves with the obstacle), else the mean shift of its silhouette ends seen
    // in this scan and the last.
    std::optional<Shift> shift;
    // Its noise is centroid_sigma_m at least; an end's, more where the range noise or the beam's
    // footprint on the surface (end_covariance) make it so.
    const double floor_m2 = params_.centroid_sigma_m * params_.centroid_sigma_m;
    if (clusters_of[s].size() == 1 && ends.first_is_silhouette && ends.last_is_silhouette &&
        sampled_evenly(first.points_m, cluster_normals_[clusters_of[s].front()], sensor)) {
      shift = Shift{centre - t.centroid_m, floor_m2 * Eigen::Matrix2d::Identity()};
    } else {
      Shift sum{Vec2::Zero(), Eigen::Matrix2d::Zero()};
      int count = 0;
      if (ends.first_is_silhouette && state.ends.first_is_silhouette) {
        sum.shift_m += ends.first_m - state.ends.first_m;
        sum.covariance_m2 += ends.first_covariance_m2 + state.ends.first_covariance_m2;
        ++count;
      }
      if (ends.last_is_silhouette && state.ends.last_is_silhouette) {
        sum.shift_m += ends.last_m - state.ends.last_m;
        sum.covariance_m2 += ends.last_covariance_m2 + state.ends.last_covariance_m2;
        ++count;
      }
      if (count > 0) {
        const auto n = static_cast<double>(count);
        shift = Shift{sum.shift_m / n, at_least(sum.covariance_m2 / (n * n), floor_m2)};
      }
    }
    if (correct(state, returns, shift, dt) != Registration::Mismatch) {
      state.mismatched = false;
    } else {
      // The scan does not fit the model where the motion estimate predicts it: the outline
      // changed (an occlusion), or the estimate ran off (a reversal, a phantom). The first time,
      // the model starts again from this scan, and a moving track keeps its motion. When the scan
      // after that does not fit either, the motion estimate is at fault: the scan is registered
      // again from where the track was last seen, its motion unknown.
      bool registered = false;
      if (state.mismatched) {
        state.state = prior;
        state.state.tail<4>().setZero();
        state.covariance = prior_covariance;
        state.covariance.bottomRows<4>().setZero();
        state.covariance.rightCols<4>().setZero();
        state.covariance.diagonal().tail<4>() = initial_variances().tail<4>();
        predict(state, dt);
        registered = correct(state, returns, shift, dt) != Registration::Mismatch;
        if (!registered) state.state.tail<4>() = prior.tail<4>();
      }
      if (!registered) restart(state, centre, seen, time_s, t.moving);
      state.mismatched = !registered;
    }
    if (const double speed = state.state.segment<2>(2).norm(); speed > params_.max_speed_mps) {
      state.state.segment<2>(2) *= params_.max_speed_mps / speed;
    }
    remember_surface(state, seen, time_s);
    state.ends = ends;
    t.centroid_m = centre;
    t.velocity_mps = state.state.segment<2>(2);
    t.acceleration_mps2 = state.state.segment<2>(4);
    t.last_seen_s = time_s;
    ++t.updates;
    // Hysteresis: moving above static_speed_mps·2, static again below static_speed_mps. A
    // confirmed mover stays moving until it has been slow for mover_release_s.
    const double speed = t.velocity_mps.norm();
    if (speed >= params_.static_speed_mps) t.slow_since_s = time_s;
    const bool released = time_s - t.slow_since_s >= params_.mover_release_s;
    if (released) t.confirmed_mover = false;
    const bool was_moving = t.moving;
    t.moving =
        t.confirmed_mover ||
        (t.updates >= params_.min_updates_moving &&
         (t.moving ? speed > params_.static_speed_mps : speed > 2.0 * params_.static_speed_mps));
    if (t.moving && !was_moving) t.moving_since_s = time_s;
    t.confirmed_mover = t.moving && time_s - t.moving_since_s >= params_.mover_confirm_s;
  }
  // Memory: static tracks remember their returns (one per cell, the mean of the consistent
  // returns there); moving tracks keep only the current scan. Tracks unseen for memory_s are
  // dropped.
  const double cell = params_.memory_cell_m;
  const double cells_per_m = 1.0 / cell;
  const double noise_bound = params_.clusters.noise_sigmas * range_noise_m_;
  // How far across the surface a return may lie from the mean of its stretch [m].
  const double normal_reach_m = noise_bound + 0.5 * cell;
  const auto reach_cells = static_cast<int>(std::ceil(normal_reach_m * cells_per_m));
  // For each cluster of a remembering track: its returns replaced by their cells' means, with how
  // many returns each mean holds.
  std::vector<std::vector<Vec2>> averaged(clusters.size());
  std::vector<std::vector<int>> averaged_counts(clusters.size());
  std::vector<std::size_t> placed;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    TrackState& state = states_[static_cast<std::size_t>(cluster_state[c])];
    if (state.track.moving) {
      state.memory.clear();
      state.remembering = false;
      continue;
    }
    // Remembered once slow for static_confirm_s, and for as long as it is not moving: a static
    // track's speed estimate that strays above static_speed_mps (a face end sliding with the
    // viewpoint) does not drop it back to single scans.
    state.remembering =
        state.remembering || time_s - state.track.slow_since_s >= params_.static_confirm_s;
    if (!state.remembering) continue;  // not yet static
    memory_scratch_.clear();
    const std::vector<Vec2>& normals = cluster_normals_[c];
    for (std::size_t j = 0; j < clusters[c].points_m.size(); ++j) {
      const Vec2& p = clusters[c].points_m[j];
      // Where the returns round it give no normal (a cluster's ends), it faces the sensor.
      const Vec2 normal = normals[j].isZero() ? Vec2((sensor - p).normalized()) : normals[j];
      memory_scratch_.push_back({p, sensor, time_s, cell_of(p, cells_per_m), normal});
    }
    // A return consistent with a cell's mean (within the cell's diagonal plus the noise bound of
    // their difference) is averaged in; an inconsistent one starts the cell again.
    const auto consistent = [&](const Remembered& held, const Vec2& point_m) {
      return (point_m - held.point_m).norm() <= consistency_bound_m(cell, noise_bound, held.count);
    };
    // The range noise moves a return along its beam, so the cell a return falls in, near a cell
    // border across the surface, depends on its noise, and a mean of the returns that fell in one
    // cell would be biased toward its side of the border. A return is therefore filed by where it
    // lies along the surface, not across it: moved along its local normal onto the nearest mean
    // of its stretch of surface (the mean nearest along the surface among those within the noise
    // bound plus half a cell across it and a cell along it), if there is one. A cell's mean then
    // averages the returns of its stretch whatever their noise.
    const auto refile = [&](const Remembered& fresh, const auto& held_in) {
      double nearest_tangent_m = cell;
      std::optional<double> across_m;  // the nearest mean's offset along the normal
      for_each_cell_around(fresh.point_m, cells_per_m, reach_cells, [&](std::int64_t key) {
        const Remembered* held = held_in(key);
        if (held == nullptr) return;
        const Vec2 offset = held->point_m - fresh.point_m;
        const double normal_m = fresh.normal.dot(offset);
        const double tangent_m = std::abs(cross(fresh.normal, offset));
        if (std::abs(normal_m) <= normal_reach_m && tangent_m <= nearest_tangent_m) {
          nearest_tangent_m = tangent_m;
          across_m = normal_m;
        }
      });
      return across_m ? cell_of(fresh.point_m + *across_m * fresh.normal, cells_per_m) : fresh.cell;
    };
    merge_by_cell(
        state.memory, std::span<const Remembered>(memory_scratch_), cell_scratch_,
        [&](Remembered& held, const Remembered& fresh) {
          if (!consistent(held, fresh.point_m)) {
            const std::int64_t key = held.cell;
            held = fresh;
            held.cell = key;
            return;
          }
          held.count = std::min(held.count + 1, params_.memory_average_cap);
          held.point_m += (fresh.point_m - held.point_m) / held.count;
          held.viewpoint_m = fresh.viewpoint_m;
          held.normal = fresh.normal;
          held.seen_s = fresh.seen_s;
        },
        refile, &placed);
    merge_twins(state.memory, placed, normal_reach_m, reach_cells);
    for (const std::size_t k : placed) {
      const Remembered& r = state.memory[k];
      if (averaged[c].empty() || averaged[c].back() != r.point_m) {
        averaged[c].push_back(r.point_m);
        averaged_counts[c].push_back(r.count);
      }
    }
  }
  for (TrackState& state : states_) {
    std::erase_if(state.memory,
                  [&](const Remembered& r) { return time_s - r.seen_s > params_.memory_s; });
  }
  std::vector<int> remap(states_.size(), -1);
  std::size_t alive = 0;  // the tracks seen within memory_s, moved forward in order
  for (std::size_t s = 0; s < states_.size(); ++s) {
    if (time_s - states_[s].track.last_seen_s <= params_.memory_s) {
      remap[s] = static_cast<int>(alive);
      if (alive != s) states_[alive] = std::move(states_[s]);
      ++alive;
    }
  }
  states_.erase(states_.begin() + static_cast<std::ptrdiff_t>(alive), states_.end());
  for (int& s : cluster_state) s = remap[static_cast<std::size_t>(s)];

  // Estimates: the current pieces of every track seen now, and the remembered, currently unseen
  // part of every static track (older pieces fade in confidence).
  estimates_.clear();
  tracks_.clear();
  std::vector<char> seen_now(states_.size(), 0);
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    const auto s = static_cast<std::size_t>(cluster_state[c]);
    seen_now[s] = 1;
    const Track& t = states_[s].track;
    if (averaged[c].size() >= 2) {
      // A remembering track's face in view, through its cells' means in scan order, its ends
      // carried out to the cluster's end beams: between beams the outline can reach out by half
      // their spacing, and where a corner or an end could not be restored a mean can sit half a
      // cell inside it.
      BoundaryChain& chain = chain_scratch_;
      chain.clear();
      const std::size_t n = averaged[c].size();
      for (std::size_t k = 0; k < n; ++k) {
        chain.push_back(averaged[c][k], sensor, averaged_noise_bound(averaged_counts[c][k]),
                        k == 0 || k + 1 == n);
      }
      const double reach_m = kCornerReachCells * cell;
      for (const bool front : {true, false}) {
        const Vec2& end = front ? clusters[c].points_m.front() : clusters[c].points_m.back();
        extend_end_to_beam(chain, front, sensor, end, noise_bound, reach_m,
                           kMaxRestoredBoundCells * cell);
      }
      add_chain_pieces(chain, scan.angle_step_rad, 0.5 * cell, cluster_confidence(clusters[c]),
                       t.id);
      continue;
    }
    const double margin = sampling_margin_m(clusters[c], scan);
    for (geometry::Polygon& piece :
         cluster_pieces(clusters[c], sensor, range_noise_m_, params_.clusters)) {
      estimates_.push_back({std::move(piece), t.moving ? t.velocity_mps : Vec2::Zero(),
                            t.moving ? t.acceleration_mps2 : Vec2::Zero(), margin,
                            cluster_confidence(clusters[c]), t.id});
    }
  }
  // What this scan says of a remembered point of track s, along the ray toward it. Where the beams
  // either side of that ray returned from one cluster of the same track, its surface there is in
  // view: a remembered point in front of the surface between their returns was not met by them,
  // and this scan's pieces cover the stretch. Elsewhere, by the beam nearest the ray, within the
  // bound within which a return joins a cell's mean: a return of a static track just in front of
  // it is that stretch of surface seen again, which this scan's pieces cover; a return well beyond
  // it means the beam went through where it was. Either way its older view, drawn toward where it
  // was seen from by its own noise bound (3σ for a point seen once) and with a cell's margin where
  // it ends a chain, only reached past what the robot sees now: noisy returns that fell just past
  // a wall end's corner stood 2 cm into a gap, and points seen once at a corridor's mouth 3 cm
  // into the corridor.
  std::vector<int>& beam_cluster = beam_cluster_scratch_;
  beam_cluster.assign(scan.ranges_m.size(), -1);
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    for (const std::size_t k : clusters[c].beams) beam_cluster[k] = static_cast<int>(c);
  }
  const auto left_out = [&](const Remembered& r, std::size_t s) {
    const std::optional<std::size_t> k = beam_toward(scan, r.point_m);
    if (!k || !scan.hit(*k)) return false;
    const double range_m = (r.point_m - sensor).norm();
    const int in_front =
        beam_cluster[*k] < 0 ? -1 : cluster_state[static_cast<std::size_t>(beam_cluster[*k])];
    if (in_front == static_cast<int>(s)) {
      const std::optional<double> surface_m =
          interpolated_range_m(scan, beam_cluster, *k, r.point_m);
      if (surface_m && range_m < *surface_m) return true;
    }
    const double bound_m = consistency_bound_m(cell, noise_bound, r.count);
    const double behind_m = range_m - scan.ranges_m[*k];
    return behind_m < -bound_m ||
           (in_front >= 0 && !states_[static_cast<std::size_t>(in_front)].track.moving &&
            behind_m >= 0.0 && behind_m <= bound_m);
  };
  for (std::size_t s = 0; s < states_.size(); ++s) {
    TrackState& state = states_[s];
    tracks_.push_back(state.track);
    if (state.track.moving || state.memory.empty()) continue;
    // Remembered points not part of this scan, ordered round the track's centroid, split into
    // runs at gaps, each run into pieces pushed away from where each point was seen.
    const Vec2 c = state.track.centroid_m;
    std::vector<std::pair<double, const Remembered*>> by_angle;  // (bearing from c, point)
    for (const Remembered& r : state.memory) {
      if (r.seen_s < time_s || !seen_now[s]) {
        if (left_out(r, s)) continue;
        by_angle.emplace_back(std::atan2(r.point_m.y() - c.y(), r.point_m.x() - c.x()), &r);
      }
    }
    if (by_angle.empty()) continue;
    std::sort(by_angle.begin(), by_angle.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    BoundaryChain& chain = chain_scratch_;
    chain.clear();
    double oldest = time_s;
    const auto flush = [&] {
      if (chain.size() > 0) {
        const double confidence = std::max(0.05, 1.0 - (time_s - oldest) / params_.memory_s);
        // Where a corner or an end could not be restored, one cell of spacing between the
        // remembered points bounds how far an outline through them can cut inside it.
        chain.coarse.front() = chain.coarse.back() = 1;
        add_chain_pieces(chain, 0.0, cell, confidence, state.track.id);
      }
      chain.clear();
      oldest = time_s;
    };
    for (std::size_t i = 0; i < by_angle.size(); ++i) {
      const Remembered& r = *by_angle[i].second;
      if (i > 0 && (r.point_m - by_angle[i - 1].second->point_m).norm() >
                       4.0 * cell + params_.clusters.jump_m) {
        flush();
      }
      chain.push_back(r.point_m, r.viewpoint_m, averaged_noise_bound(r.count), false);
      oldest = std::min(oldest, r.seen_s);
    }
    flush();
  }
}

}  // namespace safeform::perception
