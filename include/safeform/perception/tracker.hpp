#pragma once
/// @file
/// One robot's obstacle estimator. Clusters of each scan are associated with tracks: a cluster
/// that the surface models of two tracks explain (obstacles touching in view) is first split
/// between them, the clusters are matched one to one to the nearest predicted centroid (gated),
/// and a cluster left over that a track's model explains is one more piece of that track (it is
/// split in view, say by a teammate passing in front), so re-segmentation never starts a new
/// track and never resets a mover's motion. Each track keeps a model of its surface in its own
/// frame, built up from every scan it was seen in (returns with local normals, one per cell, with
/// decay). Each scan is registered against that model (point-to-line ICP), which measures the
/// track's position without the bias a change of viewpoint gives a centroid; a scan that fits
/// neither where the motion predicts it nor, the next time, from where it was last seen restarts
/// the model. A constant-acceleration Kalman filter turns the positions into velocity and
/// acceleration. Along a flat face the registration leaves a direction unmeasured: there the shift
/// of the silhouette (the centroid of an evenly sampled cluster bounded by silhouette ends, else
/// those ends) is the measurement, and without a silhouette end in view the face is taken to be at
/// rest along itself.
/// Static tracks also remember, in the world frame, what earlier scans saw of them, so partly
/// observed geometry is reported as it builds up.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "safeform/geometry/lattice_index.hpp"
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
  double max_speed_mps = 0.6;         ///< estimated velocities are limited to this speed [m/s], > 0
  double registration_gate_m = 0.05;  ///< returns farther than this from the surface model (at the
                                      ///< predicted position) do not measure it [m], > 0
  double normal_radius_m = 0.08;    ///< local normals fit the returns within this distance [m], > 0
  int min_registration_points = 5;  ///< with fewer matched returns the position is predicted, ≥ 1
  double centroid_sigma_m = 0.02;   ///< noise of a silhouette's (centroid's or end's) shift between
                                    ///< scans, as a motion measurement [m], > 0; an end's is more
                                    ///< where its range noise or its beam's footprint on a surface
                                    ///< met at a grazing angle is
  double centroid_gate_m = 0.08;    ///< larger jumps of a silhouette's shift from its prediction
                                    ///< (re-segmentation) are not motion measurements [m], > 0
  double model_cell_m = 0.02;   ///< the surface model keeps one return per cell of this size [m]
  double jerk_density = 0.003;  ///< white-jerk process noise density of the filter [m²/s⁵], > 0
  double initial_velocity_sigma_mps = 0.3;  ///< velocity standard deviation of a new track, > 0
  double initial_acceleration_sigma_mps2 =
      0.2;                         ///< acceleration standard deviation of a new track, > 0
  double static_confirm_s = 1.0;   ///< a track must stay slow this long before it is remembered,
                                   ///< and is then remembered until it moves [s]
  double static_speed_mps = 0.03;  ///< moving above 2× this, static again below it [m/s]
  int min_updates_moving = 3;      ///< updates before a track may be classified moving, ≥ 1
  double mover_confirm_s =
      1.0;  ///< a track moving this long stays moving until it is released: a mover that slows to
            ///< reverse keeps its velocity and acceleration estimate [s], ≥ 0
  double mover_release_s = 3.0;  ///< a confirmed mover slow this long is static again [s], > 0
  double memory_s = 3.0;         ///< remembered points of static tracks fade over this [s]
  double memory_cell_m = 0.03;   ///< remembered points are kept one per cell of this size [m]
  /// A remembered point is the mean of the consistent returns in its cell, the last this many
  /// weighted as equals and older ones fading (docs/composed.md#what-the-robot-knows-of-a-wall),
  /// ≥ 1.
  int memory_average_cap = 25;

  /// @throws safeform::Error naming the first field out of range.
  void validate() const;
};

/// One estimated obstacle piece, as the controllers read it (converted to ObstacleEstimate).
struct EstimatedObstacle {
  geometry::Polygon polygon;              ///< convex piece of the estimated outline (world frame)
  Vec2 velocity_mps = Vec2::Zero();       ///< the track's velocity (zero for a static track) [m/s]
  Vec2 acceleration_mps2 = Vec2::Zero();  ///< its acceleration (zero for a static track) [m/s²]
  double margin_m = 0.0;                  ///< uncertainty inflation [m]
  double confidence = 1.0;                ///< in (0, 1]: returned fraction, times memory decay
  int track = -1;                         ///< id of the track it belongs to
};

/// A tracked obstacle.
struct Track {
  int id = -1;                            ///< unique, increasing
  Vec2 centroid_m = Vec2::Zero();         ///< centroid of the last associated returns [m]
  Vec2 velocity_mps = Vec2::Zero();       ///< filtered velocity [m/s]
  Vec2 acceleration_mps2 = Vec2::Zero();  ///< filtered acceleration [m/s²]
  int updates = 0;                        ///< scans associated with it
  double last_seen_s = 0.0;               ///< time of the last associated scan [s]
  bool moving = false;                    ///< classified moving
  double moving_since_s = 0.0;            ///< since when it has been classified moving [s]
  bool confirmed_mover = false;  ///< moved for mover_confirm_s: classified moving until released
  double slow_since_s = 0.0;     ///< since when it has been slower than static_speed_mps [s]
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
    Vec2 viewpoint_m;            // where it was seen from: the obstacle lies beyond it
    double seen_s = 0.0;         // when it was last seen
    std::int64_t cell = 0;       // key of its memory cell
    Vec2 normal = Vec2::Zero();  // local surface normal at the latest return (unit)
    int count = 1;  // consistent returns averaged into point_m (capped: memory_average_cap)
  };
  struct Surfel {  // a return with its local surface normal
    Vec2 point_m;
    Vec2 normal;
    double seen_s;
    std::int64_t cell = 0;  // key of its model cell (in a track's model)
  };
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  struct ViewEnds {  // a track's outer returns in one scan (scan order), and which are silhouettes
    Vec2 first_m = Vec2::Zero();
    Vec2 last_m = Vec2::Zero();
    bool first_is_silhouette = false;  // (and its cluster large enough to register)
    bool last_is_silhouette = false;
    // How far each may lie from the obstacle's true end, as a covariance [m²]: the range noise
    // along its beam, and the beam's footprint along the surface (the end lies between this beam
    // and the next, which missed).
    Eigen::Matrix2d first_covariance_m2 = Eigen::Matrix2d::Zero();
    Eigen::Matrix2d last_covariance_m2 = Eigen::Matrix2d::Zero();
  };
  struct Shift {  // the shift since the last scan of something that moves with the obstacle
    Vec2 shift_m = Vec2::Zero();
    Eigen::Matrix2d covariance_m2 = Eigen::Matrix2d::Zero();  // of its noise
  };
  struct TrackState {
    Track track;
    ViewEnds ends;                           // in the last scan it was seen in
    bool mismatched = false;                 // the last scan did not fit the model where predicted
    Vector6d state = Vector6d::Zero();       // position of the model frame, velocity, acceleration
    Matrix6d covariance = Matrix6d::Zero();  // of state
    std::vector<Surfel> model;               // surface model, in the model frame
    std::vector<Remembered> memory;
    bool remembering = false;  // slow for static_confirm_s since it last moved: memory is kept
  };

  /// The noise bound 3σ/√n of a mean of `count` returns [m].
  [[nodiscard]] double averaged_noise_bound(int count) const;
  /// Adds static estimates along a chain of averaged points, its convex corners restored
  /// (restore_corners): each point drawn toward its viewpoint by its own noise bound, each piece's
  /// margin the sampling margin at its farthest point for beams `beam_spacing_rad` apart (0: none,
  /// for points averaged over many views), plus `coarse_margin_m` along the stretches next to a
  /// coarse point (docs/composed.md#what-the-robot-knows-of-a-wall).
  void add_chain_pieces(const BoundaryChain& chain, double beam_spacing_rad, double coarse_margin_m,
                        double confidence, int track);
  /// Sets `normals` to the local surface normal of each of the ordered returns (unit; zero at the
  /// ends and where fewer than three returns lie within normal_radius_m).
  void local_normals(const std::vector<Vec2>& points, std::vector<Vec2>& normals);
  /// Appends to surfels_ the returns of one cluster with their local normals (`normals`, from
  /// local_normals; the returns without one are left out).
  void compute_surfels(const std::vector<Vec2>& points, const std::vector<Vec2>& normals,
                       double time_s);
  /// Where the state's model frame is predicted to be at time_s.
  static Vec2 predicted_origin(const TrackState& state, double time_s);
  /// Sets model_boxes_ to each track's model bounds at its predicted position at time_s, padded by
  /// the registration gate (empty for an empty model).
  void predict_model_boxes(double time_s);
  /// Sets explainer_[c], for each needed cluster c, to the track whose predicted model has the
  /// nearest surfel within the registration gate of each of its returns (−1 for none).
  void find_explaining_tracks(const std::vector<Cluster>& clusters, std::span<const char> needed,
                              double time_s);
  /// How many returns of cluster c each track explains (from explainer_).
  [[nodiscard]] std::vector<int> claims(std::size_t cluster) const;
  /// Splits each cluster that two tracks' models or more explain (each with at least
  /// min_registration_points returns) into contiguous runs by explaining track; `owner` gets each
  /// resulting cluster's track (−1 for a cluster left whole).
  void split_merged(std::vector<Cluster>& clusters, std::vector<int>& owner, double time_s);
  void predict(TrackState& state, double dt_s) const;
  enum class Registration {
    Measured,    // the position was measured and the filter updated
    Unmeasured,  // too few returns, or no direction constrained: the prediction stands
    Mismatch,    // the returns do not fit the model
  };
  /// Registers the returns against the model and updates the filter with that and, along the
  /// directions the registration leaves unmeasured, with `shift`: the shift since the last scan
  /// of something that moves with the obstacle (its centroid or its silhouette ends), if any.
  [[nodiscard]] Registration correct(TrackState& state, const std::vector<Vec2>& points,
                                     const std::optional<Shift>& shift, double dt_s);
  /// The covariance of a cluster's first (or last) return as the obstacle's end in `scan`.
  [[nodiscard]] Eigen::Matrix2d end_covariance(const Cluster& cluster, bool first,
                                               const Scan& scan) const;
  /// The filter's variances for a new track: its position known (its model frame is placed on
  /// it), its velocity and acceleration not.
  [[nodiscard]] Vector6d initial_variances() const;
  /// Sets model_points_ to the state's model and indexes them (model_index_) for queries of up to
  /// `reach_cells`; false when the model is spread too wide for the index.
  bool index_model(const TrackState& state, int reach_cells);
  /// Starts the model frame at `centroid_m` with the initial uncertainty and the model `seen`;
  /// at rest, or with the current velocity and acceleration when `keep_motion`.
  void restart(TrackState& state, const Vec2& centroid_m, const std::vector<Surfel>& seen,
               double time_s, bool keep_motion);
  void remember_surface(TrackState& state, const std::vector<Surfel>& seen, double time_s);
  /// Drops from `model` (the track's frame) every surfel that a `fresh` one (same frame) sees
  /// again: within one model cell of it across its normal and the registration gate along it,
  /// facing the same way (of the fresh surfels in one cell, the last stands for all). The newest
  /// view of a stretch of surface replaces the older ones, so that the model stays one layer
  /// thick. Uses the registration's scratch index.
  void supersede(std::vector<Surfel>& model, const std::vector<Surfel>& fresh);
  /// Merges into each remembered point that this scan refreshed (`placed`, indices into
  /// `memory`, updated) its twins: points of the same stretch of surface (within normal_reach_m
  /// along its normal and half a cell along the surface, in cells up to reach_cells away), filed
  /// in a neighbouring cell. The lighter joins the heavier, weighted by their counts.
  void merge_twins(std::vector<Remembered>& memory, std::vector<std::size_t>& placed,
                   double normal_reach_m, int reach_cells);

  TrackerParams params_;
  double range_noise_m_;
  std::vector<TrackState> states_;
  std::vector<Track> tracks_;
  std::vector<EstimatedObstacle> estimates_;
  struct PrefixMoments {  // sums of q, q.x², q.x·q.y and q.y² over a prefix of a cluster
    Vec2 sum = Vec2::Zero();
    double xx = 0.0;
    double xy = 0.0;
    double yy = 0.0;
  };
  // Scratch of the surfel computation: its result and its prefix sums.
  std::vector<Surfel> surfels_;
  std::vector<PrefixMoments> prefix_;
  std::vector<std::vector<Vec2>> cluster_normals_;  // local_normals of each of this scan's clusters
  ScanClusters scan_clusters_;  // this scan's clusters (split where tracks touch)
  // Scratch of the model and memory updates.
  std::vector<std::pair<std::int64_t, std::size_t>> cell_scratch_;
  std::vector<Surfel> surfel_scratch_;
  std::vector<Remembered> memory_scratch_;
  // Scratch of merge_twins: its table from cell keys to items, what each item was merged into,
  // and the items' new indices.
  std::vector<std::pair<std::int64_t, std::size_t>> by_cell_scratch_;
  std::vector<std::size_t> survivor_scratch_;
  std::vector<std::size_t> index_scratch_;
  std::vector<int> beam_cluster_scratch_;  // the cluster of each beam's return this scan (−1: none)
  BoundaryChain chain_scratch_;            // a face's or a memory run's chain, before its corners
  BoundaryChain restored_scratch_;         // add_chain_pieces' chain with its corners restored
  struct Match {  // a return's nearest surfel within the registration gate, if any
    const Surfel* surfel = nullptr;
    Vec2 at = Vec2::Zero();  // the correction it was found at
    double others_m = 0.0;   // at `at`, no other surfel is nearer (none matched: no surfel) [m]
  };
  // Scratch of the registration: the model's points, their index, each return's match.
  std::vector<Vec2> model_points_;
  geometry::LatticeIndex model_index_;
  std::vector<Match> matches_;
  struct Explained {  // the track whose model explains a return best, and how closely
    int state = -1;
    double distance_squared_m2 = std::numeric_limits<double>::infinity();
    int other = -1;  // another track that explains it too (−1: none)
  };
  // Scratch of the split and merge handling: each track's predicted model bounds, and for each
  // cluster the track explaining each of its returns.
  std::vector<Eigen::AlignedBox2d> model_boxes_;
  std::vector<std::vector<Explained>> explainer_;
  int next_id_ = 0;
};

}  // namespace safeform::perception
