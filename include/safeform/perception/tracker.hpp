#pragma once
/// @file
/// One robot's obstacle estimator: clusters of each scan are associated with tracks (nearest
/// predicted centroid, gated), each track's centroid of returns runs a constant-velocity α–β
/// filter (a change of viewpoint shifts that centroid, so static/moving uses hysteresis), and
/// static tracks remember what earlier scans saw of them (with decay), so partly observed
/// geometry builds up as the robot moves.

#include <span>
#include <vector>

#include "safeform/geometry/polygon.hpp"
#include "safeform/geometry/raycast.hpp"
#include "safeform/perception/clustering.hpp"
#include "safeform/perception/lidar.hpp"

namespace safeform::perception {

/// Parameters of the tracker.
struct TrackerParams {
  ClusterParams clusters;  ///< clustering and outline building
  double association_gate_m =
      0.15;  ///< clusters farther than this from a track's prediction start a new track [m]
  double max_speed_mps = 0.6;  ///< estimated velocities are limited to this speed [m/s], > 0
  double residual_gate_m =
      0.08;  ///< larger centroid jumps (merges, splits) do not update the velocity [m]
  double static_confirm_s = 1.0;   ///< a track must stay slow this long before it is remembered [s]
  double alpha = 0.5;              ///< α of the α–β filter, in (0, 1]
  double beta = 0.2;               ///< β of the α–β filter, in (0, 2)
  double static_speed_mps = 0.05;  ///< moving above 2× this, static again below it [m/s]
  int min_updates_moving = 3;      ///< updates before a track may be classified moving, ≥ 1
  double memory_s = 3.0;           ///< remembered points of static tracks fade over this [s]
  double memory_cell_m = 0.03;     ///< remembered points are kept one per cell of this size [m]

  /// @throws safeform::Error naming the first field out of range.
  void validate() const;
};

/// One estimated obstacle piece, as the controllers read it (converted to ObstacleEstimate).
struct EstimatedObstacle {
  geometry::Polygon polygon;         ///< convex piece of the estimated outline (world frame)
  Vec2 velocity_mps = Vec2::Zero();  ///< the track's velocity (zero for a static track)
  double margin_m = 0.0;             ///< uncertainty inflation [m]
  double confidence = 1.0;           ///< in (0, 1]: returned fraction, times memory decay
  int track = -1;                    ///< id of the track it belongs to
};

/// A tracked obstacle.
struct Track {
  int id = -1;                       ///< unique, increasing
  Vec2 centroid_m = Vec2::Zero();    ///< filtered centroid of the current returns [m]
  Vec2 velocity_mps = Vec2::Zero();  ///< filtered velocity [m/s]
  int updates = 0;                   ///< scans associated with it
  double last_seen_s = 0.0;          ///< time of the last associated scan [s]
  bool moving = false;               ///< classified moving
  double slow_since_s = 0.0;         ///< since when it has been slower than static_speed_mps [s]
};

/// Estimates obstacles from one robot's scans.
class ObstacleTracker {
 public:
  /// @throws safeform::Error for invalid parameters.
  explicit ObstacleTracker(const TrackerParams& params = {}, double range_noise_m = 0.0);

  /// Takes the scan taken at `time_s`; returns of the `teammates` discs are ignored.
  void update(const Scan& scan, std::span<const geometry::Disc> teammates, double time_s);

  /// The current estimates (pieces of every live track).
  [[nodiscard]] const std::vector<EstimatedObstacle>& estimates() const { return estimates_; }
  /// The live tracks.
  [[nodiscard]] const std::vector<Track>& tracks() const { return tracks_; }

 private:
  struct Remembered {
    Vec2 point_m;
    Vec2 viewpoint_m;  // where it was seen from: the obstacle lies beyond it
    double seen_s;
  };
  struct TrackState {
    Track track;
    std::vector<Remembered> memory;
  };

  TrackerParams params_;
  double range_noise_m_;
  std::vector<TrackState> states_;
  std::vector<Track> tracks_;
  std::vector<EstimatedObstacle> estimates_;
  int next_id_ = 0;
};

}  // namespace safeform::perception
