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
  /// cells of `cell_m`, in a hash table of the occupied cells: no sort, and no allocation once
  /// the grid has held as many points. A query of radius r reads the (2⌈r / cell_m⌉ + 1)² cells
  /// around its position, or every point where fewer cells are occupied.
  /// cell_m may be +∞ (one cell holds every point).
  /// @throws safeform::Error if cell_m is not positive, or for 2³² − 1 points or more.
  void build(std::span<const Vec2> points_m, double cell_m);

  /// Sets `out` to the index of every point p with ‖p − center_m‖ ≤ radius_m (the centre's own
  /// point included when it is one), in increasing index order, so that a loop over them visits
  /// the same points in the same order as one over all points with the same test.
  void within(const Vec2& center_m, double radius_m, std::vector<std::size_t>& out) const;

 private:
  // The slot of cell (column, row) in the hash table, or the empty slot where it would go.
  [[nodiscard]] std::size_t slot_of(std::int64_t column, std::int64_t row) const;

  // An occupied cell (count > 0) of the hash table: where its points start in order_, and how
  // many there are.
  struct Slot {
    std::int64_t column = 0;
    std::int64_t row = 0;
    std::uint32_t start = 0;
    std::uint32_t count = 0;
  };

  std::span<const Vec2> points_;
  double cells_per_m_ = 1.0;
  // The occupied cells, in an open-addressing table of a power-of-two size, at least twice their
  // number.
  std::vector<Slot> slots_;
  std::size_t slot_mask_ = 0;
  std::size_t occupied_cells_ = 0;
  std::vector<std::uint32_t> point_slot_;  // each point's slot
  std::vector<std::uint32_t> order_;       // point indices by slot, increasing within a cell
};

}  // namespace safeform::geometry
