#pragma once
/// @file
/// Points bucketed on a square grid, for neighbourhood queries in O(1) per cell.

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "safeform/core/types.hpp"

namespace safeform::geometry {

/// Index of the grid line at or below `v` in a grid of `cell_m` [m]: ⌊v / cell_m⌋, clamped to
/// ±10¹⁸. Cheaper than std::floor where that is a library call; @pre cell_m > 0.
[[nodiscard]] inline std::int64_t grid_index(double v, double cell_m) {
  const double q = std::clamp(v / cell_m, -1e18, 1e18);
  const auto truncated = static_cast<std::int64_t>(q);
  return q < static_cast<double>(truncated) ? truncated - 1 : truncated;
}

/// The points of one build, bucketed on a dense grid over their bounding box (a counting sort:
/// O(points + cells), no hashing). Queries visit the points of the cells around a position.
class PointGrid {
 public:
  /// Most cells a grid may have; a wider spread of points gets coarser cells.
  static constexpr std::int64_t kMaxCells = std::int64_t{1} << 16;

  /// Buckets `points_m` into cells of `min_cell_m` [m], or of min_cell_m·2ᵏ for the smallest k
  /// that keeps the grid within kMaxCells.
  /// @throws safeform::Error if min_cell_m is not positive and finite, or a point is not finite.
  void build(std::span<const Vec2> points_m, double min_cell_m);

  /// Side of the cells of the last build [m].
  [[nodiscard]] double cell_m() const { return cell_m_; }

  /// Calls visit(i, p) for the index i and position p of every point in the (2·radius_cells + 1)²
  /// cells around the cell of `point_m`: this includes every point within radius_cells·cell_m() of
  /// it in x and y. Points are visited column by column (x), then row by row (y), then in input
  /// order, from memory laid out in that order.
  template <class Visit>
  void for_each_near(const Vec2& point_m, int radius_cells, Visit&& visit) const {
    if (columns_ == 0) return;
    const std::int64_t i = grid_index(point_m.x() - origin_m_.x(), cell_m_);
    const std::int64_t j = grid_index(point_m.y() - origin_m_.y(), cell_m_);
    const std::int64_t first_row = std::max<std::int64_t>(j - radius_cells, 0);
    const std::int64_t last_row = std::min<std::int64_t>(j + radius_cells, rows_ - 1);
    if (first_row > last_row) return;
    const std::int64_t last_column = std::min<std::int64_t>(i + radius_cells, columns_ - 1);
    for (std::int64_t column = std::max<std::int64_t>(i - radius_cells, 0); column <= last_column;
         ++column) {
      const auto cell = static_cast<std::size_t>(column * rows_);
      const std::uint32_t end = begin_[cell + static_cast<std::size_t>(last_row) + 1];
      for (std::uint32_t k = begin_[cell + static_cast<std::size_t>(first_row)]; k < end; ++k) {
        visit(static_cast<std::size_t>(items_[k]), points_[k]);
      }
    }
  }

 private:
  double cell_m_ = 1.0;
  Vec2 origin_m_ = Vec2::Zero();  // lower-left corner of cell (0, 0)
  std::int64_t columns_ = 0;
  std::int64_t rows_ = 0;
  std::vector<std::uint32_t>
      begin_;  // points of cell c (column-major) at items_[begin_[c], begin_[c + 1])
  std::vector<std::uint32_t> items_;          // point indices, grouped by cell
  std::vector<Vec2> points_;                  // their positions [m]
  std::vector<std::uint32_t> cell_of_point_;  // scratch of the build
};

}  // namespace safeform::geometry
