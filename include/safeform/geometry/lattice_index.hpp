#pragma once
/// @file
/// Points that each occupy their own cell of a square lattice, indexed densely for window queries.

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "safeform/core/types.hpp"

namespace safeform::geometry {

/// Index of the lattice line at or below `v` [m] for `cells_per_m` cells per metre (the inverse of
/// the cell size): ⌊v · cells_per_m⌋, clamped to ±10¹⁸. Cheaper than std::floor where that is a
/// library call; @pre cells_per_m > 0.
[[nodiscard]] inline std::int64_t lattice_index(double v, double cells_per_m) {
  const double q = std::clamp(v * cells_per_m, -1e18, 1e18);
  const auto truncated = static_cast<std::int64_t>(q);
  return truncated - static_cast<std::int64_t>(q < static_cast<double>(truncated));  // no branch
}

/// Points at most one per cell of the lattice of `cell_m` squares (cell (i, j) holds the points
/// whose lattice_index, for 1/cell_m, is i for x and j for y), on a dense grid over their cells'
/// bounding box padded by twice the largest query radius. A query reads the (2r + 1)² cells around
/// a position directly: no search, no bounds checks.
class LatticeIndex {
 public:
  /// Most cells the grid may have.
  static constexpr std::int64_t kMaxCells = std::int64_t{1} << 20;

  /// Indexes `points_m` for queries of up to `max_radius_cells`. A later point in a cell replaces
  /// an earlier one. Returns false, and indexes nothing, when the grid would need more than
  /// kMaxCells cells (points spread too wide for the cell size).
  /// @throws safeform::Error if cell_m is not positive and finite, max_radius_cells is negative,
  ///         or a point is not finite.
  bool build(std::span<const Vec2> points_m, double cell_m, int max_radius_cells);

  /// Marks an empty cell in for_each_cell_near.
  static constexpr std::size_t kEmpty = static_cast<std::size_t>(-1);

  /// Calls visit(i, p) for each of the (2·radius_cells + 1)² cells around the cell of `point_m`,
  /// column by column (x), then row by row (y): with the index i and position p of the cell's
  /// point, or with i = kEmpty and p = (kFar, kFar) for an empty cell, so that a nearest-point
  /// search needs no branch on emptiness. The cells hold every point within
  /// radius_cells·cell_m of `point_m` in x and y. Far from every point it calls nothing.
  /// @pre radius_cells ≤ the build's max_radius_cells.
  template <class Visit>
  void for_each_cell_near(const Vec2& point_m, int radius_cells, Visit&& visit) const {
    (void)each_cell_near(point_m, radius_cells, [&](std::uint32_t k) {
      visit(k == empty_slot_ ? kEmpty : static_cast<std::size_t>(k), points_[k]);
      return false;
    });
  }

  /// Whether accept(i, p) holds for a point of the (2·radius_cells + 1)² cells around the cell of
  /// `point_m` (index i, position p), visited in for_each_cell_near's order and stopping at the
  /// first accepted one; empty cells are passed over.
  /// @pre radius_cells ≤ the build's max_radius_cells.
  template <class Accept>
  [[nodiscard]] bool any_point_near(const Vec2& point_m, int radius_cells, Accept&& accept) const {
    return each_cell_near(point_m, radius_cells, [&](std::uint32_t k) {
      return k != empty_slot_ && accept(static_cast<std::size_t>(k), points_[k]);
    });
  }

  /// Coordinate of the position given for empty cells [m]: far from any point.
  static constexpr double kFar = 1e30;

 private:
  /// Calls cell(k) with the slot k of each cell of the window (empty_slot_ when empty), in
  /// for_each_cell_near's order, until it returns true; returns whether one did.
  template <class Cell>
  bool each_cell_near(const Vec2& point_m, int radius_cells, Cell&& cell) const {
    const std::int64_t i = lattice_index(point_m.x(), cells_per_m_) - first_column_;
    const std::int64_t j = lattice_index(point_m.y(), cells_per_m_) - first_row_;
    // Beyond the padding no point is within max_radius_ cells.
    if (i < max_radius_ || i >= columns_ - max_radius_ || j < max_radius_ ||
        j >= rows_ - max_radius_) {
      return false;
    }
    for (std::int64_t column = i - radius_cells; column <= i + radius_cells; ++column) {
      const std::uint32_t* slots = &cells_[static_cast<std::size_t>(column * rows_ + j)];
      for (int row = -radius_cells; row <= radius_cells; ++row) {
        if (cell(slots[row])) return true;
      }
    }
    return false;
  }

  double cells_per_m_ = 1.0;
  int max_radius_ = 0;
  std::int64_t first_column_ = 0;  // lattice index of grid column 0
  std::int64_t first_row_ = 0;     // lattice index of grid row 0
  std::int64_t columns_ = 0;
  std::int64_t rows_ = 0;
  std::vector<std::uint32_t> cells_;  // column-major; the point index, empty_slot_ when empty
  std::vector<Vec2> points_;      // the indexed points [m], then (kFar, kFar) at index empty_slot_
  std::uint32_t empty_slot_ = 0;  // the points' count
};

}  // namespace safeform::geometry
