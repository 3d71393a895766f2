#pragma once
/// @file
/// From one scan to obstacle outlines, agent-locally: drop the returns of known teammates, split
/// the rest into clusters at range jumps and gaps, and turn each cluster into convex pieces that
/// follow its visible boundary (so a U seen from its mouth is not filled in).

#include <span>
#include <vector>

#include "safeform/geometry/polygon.hpp"
#include "safeform/geometry/raycast.hpp"
#include "safeform/perception/lidar.hpp"

namespace safeform::perception {

/// Parameters of clustering and outline building.
struct ClusterParams {
  double jump_m = 0.05;        ///< a range step larger than this plus ...
  double jump_spacings = 3.0;  ///< ... this many beam spacings (r·Δθ) starts a new cluster, ≥ 0
  int max_gap_beams = 1;       ///< missing returns a cluster may bridge, ≥ 0
  int min_points = 2;          ///< smaller clusters are dropped (noise), ≥ 1
  double teammate_margin_m =
      0.03;  ///< returns this close to a teammate's disc are dropped [m], ≥ 0
  double split_tolerance_m = 0.05;  ///< a piece's points stay this close to its chord [m]; above
                                    ///< noise_sigmas·σ, or a noisy flat face breaks into slivers

  double thickness_m = 0.05;  ///< depth given to a piece behind its visible face [m], > 0
  double noise_sigmas = 3.0;  ///< the margin's noise bound is this many σ, ≥ 0

  /// Calls v(name, field) for every field (scenario files).
  template <class Visitor>
  void visit(Visitor&& v) {
    v("jump_m", jump_m);
    v("jump_spacings", jump_spacings);
    v("max_gap_beams", max_gap_beams);
    v("min_points", min_points);
    v("teammate_margin_m", teammate_margin_m);
    v("split_tolerance_m", split_tolerance_m);
    v("thickness_m", thickness_m);
    v("noise_sigmas", noise_sigmas);
  }

  /// @throws safeform::Error naming the first field out of range.
  void validate() const;
};

/// Consecutive returns of one scan that belong together.
struct Cluster {
  std::vector<std::size_t> beams;  ///< beam indices in scan order
  std::vector<Vec2> points_m;      ///< their world points [m]
  double max_range_m = 0.0;        ///< farthest return in the cluster [m]
  int missing_beams = 0;           ///< gaps bridged inside the cluster
  /// Whether its first (last) return is the obstacle's silhouette: past it the beams return from
  /// farther away, or nothing within a range limit it is well short of. An end next to a nearer
  /// return or a teammate (occluded), or near the range limit, may not be the obstacle's end, and
  /// moves with the viewpoint.
  bool first_is_silhouette = false;
  bool last_is_silhouette = false;  ///< see first_is_silhouette
};

/// Splits `scan` into clusters. Returns within teammate_margin_m of a `teammates` disc are dropped
/// first and count as gaps (teammates are handled by the inter-robot barriers). For a full-circle
/// scan a cluster may wrap past the last beam, and no cluster is cut at a dropout where the ring
/// is joined. A field of view's edge is an occluded end. `range_noise_m` (the lidar's σ) bounds
/// how far a face's next return may step back and still be the same face (no silhouette).
[[nodiscard]] std::vector<Cluster> cluster_scan(const Scan& scan,
                                                std::span<const geometry::Disc> teammates,
                                                double range_noise_m, const ClusterParams& params);

/// cluster_scan's result with its scratch, kept between scans so that their storage is reused.
struct ScanClusters {
  std::vector<Cluster> clusters;  ///< the scan's clusters
  std::vector<char> usable;       ///< scratch: whether each beam carries a usable return
};

/// cluster_scan into `out.clusters`, reusing the storage of `out` and of its clusters.
void cluster_scan(const Scan& scan, std::span<const geometry::Disc> teammates, double range_noise_m,
                  const ClusterParams& params, ScanClusters& out);

/// One run of an ordered boundary: points [first, first + count).
struct BoundaryRun {
  std::size_t first = 0;  ///< index of its first point
  std::size_t count = 0;  ///< number of points, ≥ 1
};

/// Splits an ordered run of boundary points into runs that stay within `tolerance_m` of their
/// chords (Douglas–Peucker); consecutive runs share their end point.
[[nodiscard]] std::vector<BoundaryRun> boundary_runs(std::span<const Vec2> points_m,
                                                     double tolerance_m);

/// Convex pieces that follow a cluster's visible boundary: the ordered points are split
/// recursively where they leave the chord by more than split_tolerance_m, and each piece is the
/// convex hull of its points, each drawn toward `sensor_m` by the noise bound noise_sigmas·σ (a
/// return may be that much long), and of those points pushed thickness_m beyond it. A single point
/// gives a sliver 1 cm wide and thickness_m deep behind it, its near side centred on the point.
[[nodiscard]] std::vector<geometry::Polygon> cluster_pieces(const Cluster& cluster,
                                                            const Vec2& sensor_m,
                                                            double range_noise_m,
                                                            const ClusterParams& params);

/// Convex pieces along an ordered run of boundary points, each point seen from its own viewpoint:
/// it is drawn toward its viewpoint by its own noise bound and pushed thickness_m beyond that
/// bound to give the piece depth; cluster_pieces is this with one viewpoint and one bound.
/// `viewpoints_m` and `noise_bounds_m` have one entry per point; each bound ≥ 0 [m].
[[nodiscard]] std::vector<geometry::Polygon> boundary_pieces(std::span<const Vec2> points_m,
                                                             std::span<const Vec2> viewpoints_m,
                                                             std::span<const double> noise_bounds_m,
                                                             const ClusterParams& params);

/// An ordered chain of boundary points (means of returns, in order along the surface), each seen
/// from its own viewpoint with its own noise bound, and where the chain may fall short of the
/// surface by up to its points' spacing.
struct BoundaryChain {
  std::vector<Vec2> points_m;          ///< in order along the surface [m]
  std::vector<Vec2> viewpoints_m;      ///< where each point was seen from [m]
  std::vector<double> noise_bounds_m;  ///< how far each point may lie beyond the surface [m], ≥ 0
  /// 1 where the surface may reach out of the chain by up to its spacing: a convex turn where no
  /// corner was restored, an end not extended to a return, either end of a wide gap.
  std::vector<char> coarse;

  /// Appends a point.
  void push_back(const Vec2& point_m, const Vec2& viewpoint_m, double noise_bound_m,
                 bool is_coarse);
  /// Removes every point, keeping the storage.
  void clear();
  /// Number of points.
  [[nodiscard]] std::size_t size() const { return points_m.size(); }
};

/// Restores the convex corners that a chain of means cuts (a mean of a cell that straddles a
/// corner lies inside it, and a segment across a corner cuts it): where the faces on either side
/// of a point, one point away (each the line through two points that the next point out
/// continues within their noise bounds), meet outside the chain within `reach_m` of the point at
/// an angle of at least 15°, the meeting point is inserted after it, its noise bound that of a
/// point extrapolated from those lines, if that bound is at most `max_noise_bound_m`. A convex
/// turn left without a restored corner and both ends of a segment longer than `reach_m` are
/// marked coarse; the other points keep their marks.
[[nodiscard]] BoundaryChain restore_corners(const BoundaryChain& chain, double reach_m,
                                            double max_noise_bound_m);

/// restore_corners written into `out` (cleared first), in its storage.
void restore_corners(const BoundaryChain& chain, double reach_m, double max_noise_bound_m,
                     BoundaryChain& out);

/// Extends one end of a chain (`front`: its first point, else its last) along its end segment to
/// where the end's beam, from `sensor_m` through `return_m`, meets that segment's line, and
/// clears the end's coarse mark, when the beam meets the line at 20° or more within the return's
/// `return_bound_m` plus the line's own noise bound, at most `reach_m` beyond the end, and the
/// extrapolated point's noise bound is at most `max_noise_bound_m`. An end already past its beam
/// is cleared as is. Returns whether the end was cleared.
bool extend_end_to_beam(BoundaryChain& chain, bool front, const Vec2& sensor_m,
                        const Vec2& return_m, double return_bound_m, double reach_m,
                        double max_noise_bound_m);

/// The margin to add to clearances for a cluster's pieces: half the beam spacing at its farthest
/// return (a feature thinner than the spacing can hide between beams, and the outline between two
/// returns can cut a corner by that much). The range noise is in the pieces themselves [m].
[[nodiscard]] double sampling_margin_m(const Cluster& cluster, const Scan& scan);

/// The same margin for a stretch of surface whose farthest point lies `range_m` [m] from where it
/// was seen, with beams `beam_spacing_rad` [rad] apart: half their spacing there [m].
[[nodiscard]] double sampling_margin_m(double range_m, double beam_spacing_rad);

/// Fraction of the beams spanned by the cluster that returned, in (0, 1].
[[nodiscard]] double cluster_confidence(const Cluster& cluster);

}  // namespace safeform::perception
