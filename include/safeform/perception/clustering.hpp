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
/// gives a square of side thickness_m behind it, its near side centred on the point.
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

/// The margin to add to clearances for a cluster's pieces: half the beam spacing at its farthest
/// return (a feature thinner than the spacing can hide between beams, and the outline between two
/// returns can cut a corner by that much). The range noise is in the pieces themselves [m].
[[nodiscard]] double sampling_margin_m(const Cluster& cluster, const Scan& scan);

/// Fraction of the beams spanned by the cluster that returned, in (0, 1].
[[nodiscard]] double cluster_confidence(const Cluster& cluster);

}  // namespace safeform::perception
