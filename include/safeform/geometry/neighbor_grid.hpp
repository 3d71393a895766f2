#pragma once
/// @file
/// Points bucketed in square cells, for the points within a radius of a position (the robots a
/// robot can sense, hear or hit with its lidar) at a cost that grows with the neighbourhood, not
/// with the number of points.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "safeform/core/types.hpp"

namespace safeform::geometry {

/// A bucket grid over a set of points, rebuilt whenever they move.
class NeighborGrid {
 public:
  /// Buckets `points_m` (kept by reference: they must outlive the queries and not change) in
  /// cells of `cell_m`; a query of radius r reads the (2⌈r / cell_m⌉ + 1) columns of cells around
  /// its position.
  /// cell_m may be +∞ (one cell holds every point).
  /// @throws safeform::Error if cell_m is not positive.
  void build(std::span<const Vec2> points_m, double cell_m);

  /// Sets `out` to the index of every point p with ‖p − center_m‖ ≤ radius_m (the centre's own
  /// point included when it is one), in increasing index order, so that a loop over them visits
  /// the same points in the same order as one over all points with the same test.
  void within(const Vec2& center_m, double radius_m, std::vector<std::size_t>& out) const;

 private:
  struct Entry {
    std::int64_t column;
    std::int64_t row;
    std::size_t index;
  };
  std::span<const Vec2> points_;
  double cells_per_m_ = 1.0;
  std::vector<Entry> entries_;  // sorted by (column, row, index)
  // Where the occupied cells' bounding box is small (at most a few cells per point): the box's
  // first column and row, its height in rows, and for each cell (column-major) where its entries
  // start (cell_start_[k + 1] is where they end); empty otherwise, and a query searches entries_.
  std::int64_t first_column_ = 0;
  std::int64_t first_row_ = 0;
  std::int64_t rows_ = 0;
  std::vector<std::size_t> cell_start_;
};

}  // namespace safeform::geometry
