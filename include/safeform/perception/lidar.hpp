#pragma once
/// @file
/// A simulated 2D lidar: beams cast at the sensor pose against polygons and robot discs, with
/// seeded Gaussian range noise and dropouts. The simulator owns the truth it is given; a scan is
/// what one robot's sensor returns.

#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <vector>

#include "safeform/core/random.hpp"
#include "safeform/core/types.hpp"
#include "safeform/geometry/polygon.hpp"
#include "safeform/geometry/raycast.hpp"

namespace safeform::perception {

/// The most beams a scan may have (`beams`).
inline constexpr int kMaxBeams = 10000;

/// Parameters of the range sensor.
struct LidarParams {
  int beams = 360;                                          ///< beams per scan, 1..kMaxBeams
  double field_of_view_rad = 2.0 * 3.14159265358979323846;  ///< in (0, 2π], centred ahead
  double max_range_m = 1.5;            ///< returns beyond this are "no return" [m], > 0
  Vec2 mount_offset_m = Vec2::Zero();  ///< sensor position in the body frame [m]
  double mount_yaw_rad = 0.0;          ///< sensor heading in the body frame [rad]
  double range_noise_m = 0.01;         ///< σ of the additive Gaussian range noise [m], ≥ 0
  double dropout_probability = 0.0;    ///< chance a beam returns nothing, in [0, 1)

  /// Calls v(name, field) for every field but the mounting pose (scenario files, metrics.json).
  template <class Visitor>
  void visit(Visitor&& v) {
    v("beams", beams);
    v("field_of_view_rad", field_of_view_rad);
    v("max_range_m", max_range_m);
    v("range_noise_m", range_noise_m);
    v("dropout_probability", dropout_probability);
  }

  /// @throws safeform::Error naming the first field out of range.
  void validate() const;
};

/// One scan. Beam k points at sensor heading + first_angle_rad + k·angle_step_rad; its range is
/// +∞ for no return (nothing within range, or a dropout).
struct Scan {
  Pose2 sensor_pose;               ///< sensor pose in the world frame when the scan was taken
  double first_angle_rad = 0.0;    ///< angle of beam 0 relative to the sensor heading [rad]
  double angle_step_rad = 0.0;     ///< angle between consecutive beams [rad]
  std::vector<double> ranges_m;    ///< one per beam [m]; +∞ for no return
  std::vector<Vec2> directions;    ///< world unit direction of each beam
  double max_range_m = kNoReturn;  ///< the sensor's range: nothing beyond it returns [m]

  /// Whether the beams go round the full circle (beam 0 follows the last one).
  [[nodiscard]] bool full_circle() const {
    return std::abs(static_cast<double>(ranges_m.size()) * angle_step_rad -
                    2.0 * std::numbers::pi) < 1e-9;
  }
  /// Whether beam k returned.
  [[nodiscard]] bool hit(std::size_t k) const { return ranges_m[k] < kNoReturn; }
  /// World direction of beam k (unit).
  [[nodiscard]] const Vec2& direction(std::size_t k) const { return directions[k]; }
  /// World point of beam k's return [m]; @pre hit(k).
  [[nodiscard]] Vec2 point_m(std::size_t k) const {
    return sensor_pose.position_m + ranges_m[k] * direction(k);
  }

  /// The range of a beam that returned nothing.
  static constexpr double kNoReturn = std::numeric_limits<double>::infinity();
};

/// Casts the scan of a sensor mounted on a robot at `body_pose` (world frame).
class Lidar {
 public:
  /// @throws safeform::Error for invalid parameters.
  explicit Lidar(LidarParams params);

  /// Scans `polygons` (at their true current pose) and `discs` (the other robots) into `out`,
  /// reusing its storage. Noise and dropouts are drawn for the beams that hit, in beam order.
  /// Shapes beyond range are skipped, and each shape is tested only by the beams inside the angular
  /// interval of its bounding box, so a scan costs about (beams covered by shapes) ray–shape tests,
  /// not beams × shapes.
  void scan(const Pose2& body_pose, std::span<const geometry::Polygon> polygons,
            std::span<const geometry::Disc> discs, Rng& rng, Scan& out) const;

  /// The parameters.
  [[nodiscard]] const LidarParams& params() const { return params_; }

 private:
  LidarParams params_;
};

}  // namespace safeform::perception
