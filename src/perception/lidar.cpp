#include "safeform/perception/lidar.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <utility>

#include "safeform/core/angles.hpp"
#include "safeform/core/error.hpp"

namespace safeform::perception {
namespace {

/// Beam indices [first, last] (possibly wrapping past the end for a full circle) whose angles lie
/// in the arc [centre − half_width, centre + half_width], angles relative to the sensor heading
/// (not wrapped here: the caller tries the shifts it needs).
struct BeamRange {
  long first = 0;
  long last = -1;  // empty when last < first
};

BeamRange beams_in_arc(double centre_rad, double half_width_rad, const Scan& scan, int beams,
                       bool full_circle) {
  const double step = scan.angle_step_rad;
  double from = centre_rad - half_width_rad - scan.first_angle_rad;  // from beam 0
  if (full_circle) from = std::fmod(from + 4.0 * std::numbers::pi, 2.0 * std::numbers::pi);
  BeamRange range{static_cast<long>(std::ceil(from / step - 1e-9)),
                  static_cast<long>(std::floor((from + 2.0 * half_width_rad) / step + 1e-9))};
  if (full_circle) {
    range.last = std::min(range.last, range.first + beams - 1);  // indices wrap modulo beams
  } else {
    range.first = std::max(range.first, 0L);
    range.last = std::min(range.last, static_cast<long>(beams) - 1);
  }
  return range;
}

}  // namespace

void LidarParams::validate() const {
  require_parameter(beams >= 1 && beams <= kMaxBeams, "lidar", "beams",
                    fmt::format("in [1, {}]", kMaxBeams));
  require_parameter(field_of_view_rad > 0.0 && field_of_view_rad <= 2.0 * std::numbers::pi + 1e-12,
                    "lidar", "field_of_view_rad", "in (0, 2π]");
  require_parameter(max_range_m > 0.0 && std::isfinite(max_range_m), "lidar", "max_range_m",
                    "> 0 and finite");
  require_parameter(mount_offset_m.allFinite() && std::isfinite(mount_yaw_rad), "lidar",
                    "mount pose", "finite");
  require_parameter(range_noise_m >= 0.0 && std::isfinite(range_noise_m), "lidar", "range_noise_m",
                    ">= 0");
  require_parameter(dropout_probability >= 0.0 && dropout_probability < 1.0, "lidar",
                    "dropout_probability", "in [0, 1)");
}

Lidar::Lidar(LidarParams params) : params_(std::move(params)) {
  params_.validate();
}

void Lidar::scan(const Pose2& body_pose, std::span<const geometry::Polygon> polygons,
                 std::span<const geometry::Disc> discs, Rng& rng, Scan& out) const {
  const int beams = params_.beams;
  const bool full_circle = params_.field_of_view_rad >= 2.0 * std::numbers::pi - 1e-12;
  out.sensor_pose = {body_pose.transform(params_.mount_offset_m),
                     body_pose.heading_rad + params_.mount_yaw_rad};
  out.angle_step_rad = params_.field_of_view_rad / beams;
  out.max_range_m = params_.max_range_m;
  out.first_angle_rad =
      full_circle ? -std::numbers::pi : -0.5 * params_.field_of_view_rad + 0.5 * out.angle_step_rad;
  out.ranges_m.assign(static_cast<std::size_t>(beams), Scan::kNoReturn);
  out.directions.resize(static_cast<std::size_t>(beams));
  // Beam directions by rotating the first one step by step (one cos/sin pair per scan; the
  // accumulated error over 360 beams is ~1e-14).
  const double first = out.sensor_pose.heading_rad + out.first_angle_rad;
  const Vec2 turn(std::cos(out.angle_step_rad), std::sin(out.angle_step_rad));
  Vec2 next(std::cos(first), std::sin(first));
  for (Vec2& direction : out.directions) {
    direction = next;
    next =
        Vec2(turn.x() * next.x() - turn.y() * next.y(), turn.y() * next.x() + turn.x() * next.y());
  }
  const Vec2 origin = out.sensor_pose.position_m;
  const double max_range = params_.max_range_m;

  // Each shape only meets the beams inside its angular interval (relative to the heading). A
  // field of view short of a full circle is tested at the arc and at the arc ±2π, since the arc
  // may straddle ±π.
  const auto cast_range = [&](BeamRange range, const auto& intersect) {
    for (long i = range.first; i <= range.last; ++i) {
      const auto k = static_cast<std::size_t>(((i % beams) + beams) % beams);
      const double limit = std::min(out.ranges_m[k], max_range);
      if (const auto d = intersect(out.direction(k), limit)) out.ranges_m[k] = *d;
    }
  };
  const auto cast_arc = [&](double centre_rad, double half_width_rad, const auto& intersect) {
    for (const double shift : {0.0, -2.0 * std::numbers::pi, 2.0 * std::numbers::pi}) {
      if (full_circle && shift != 0.0) break;
      const double centre = full_circle ? centre_rad : wrap_angle(centre_rad) + shift;
      cast_range(beams_in_arc(centre, half_width_rad, out, beams, full_circle), intersect);
    }
  };
  const auto cast_all = [&](const auto& intersect) { cast_range({0, beams - 1}, intersect); };
  for (const geometry::Polygon& polygon : polygons) {
    const geometry::Aabb& box = polygon.bounds();
    const Vec2 nearest = origin.cwiseMax(box.min_m).cwiseMin(box.max_m);
    if ((nearest - origin).norm() > max_range) continue;
    const std::span<const geometry::Polygon> one(&polygon, 1);
    const auto intersect = [&](const Vec2& direction, double limit) -> std::optional<double> {
      const auto hit = geometry::cast_ray(origin, direction, limit, one, {});
      return hit ? std::optional<double>(hit->distance_m) : std::nullopt;
    };
    if ((nearest - origin).squaredNorm() == 0.0) {  // inside the box: every beam
      cast_all(intersect);
    } else {  // outside the box: the arc of its corners
      const Vec2 centre = 0.5 * (box.min_m + box.max_m) - origin;
      const double centre_angle = std::atan2(centre.y(), centre.x());
      double half_width = 0.0;
      const std::array<Vec2, 4> corners{box.min_m, box.max_m, Vec2(box.min_m.x(), box.max_m.y()),
                                        Vec2(box.max_m.x(), box.min_m.y())};
      for (const Vec2& corner : corners) {
        const Vec2 c = corner - origin;
        half_width =
            std::max(half_width, std::abs(wrap_angle(std::atan2(c.y(), c.x()) - centre_angle)));
      }
      cast_arc(centre_angle - out.sensor_pose.heading_rad, half_width, intersect);
    }
  }
  for (const geometry::Disc& disc : discs) {
    const Vec2 centre = disc.center_m - origin;
    const double distance = centre.norm();
    if (distance - disc.radius_m > max_range) continue;
    const std::span<const geometry::Disc> one(&disc, 1);
    const auto intersect = [&](const Vec2& direction, double limit) -> std::optional<double> {
      const auto hit = geometry::cast_ray(origin, direction, limit, {}, one);
      return hit ? std::optional<double>(hit->distance_m) : std::nullopt;
    };
    if (distance <= disc.radius_m) {
      cast_all(intersect);
    } else {
      cast_arc(std::atan2(centre.y(), centre.x()) - out.sensor_pose.heading_rad,
               std::asin(disc.radius_m / distance), intersect);
    }
  }
  for (double& range : out.ranges_m) {
    if (range == Scan::kNoReturn) continue;
    if (params_.dropout_probability > 0.0 && rng.bernoulli(params_.dropout_probability)) {
      range = Scan::kNoReturn;
      continue;
    }
    if (params_.range_noise_m > 0.0) {
      range = std::max(0.0, range + rng.normal(0.0, params_.range_noise_m));
    }
    if (range > max_range) range = Scan::kNoReturn;
  }
}

}  // namespace safeform::perception
