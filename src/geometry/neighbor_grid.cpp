#include "safeform/geometry/neighbor_grid.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "safeform/core/error.hpp"
#include "safeform/geometry/lattice_index.hpp"

namespace safeform::geometry {
namespace {

// The cell table is kept while the occupied box has at most this many cells per point, plus
// this many.
constexpr double kDenseCellsPerPoint = 4.0;
constexpr double kDenseExtraCells = 64.0;

}  // namespace

void NeighborGrid::build(std::span<const Vec2> points_m, double cell_m) {
  if (!(cell_m > 0.0)) {
    throw Error(fmt::format("NeighborGrid: cell size must be > 0 (got {})", cell_m));
  }
  points_ = points_m;
  cells_per_m_ = 1.0 / cell_m;  // 0 for an infinite cell: every point in one
  entries_.clear();
  entries_.reserve(points_m.size());
  for (std::size_t k = 0; k < points_m.size(); ++k) {
    entries_.push_back({lattice_index(points_m[k].x(), cells_per_m_),
                        lattice_index(points_m[k].y(), cells_per_m_), k});
  }
  std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) {
    return std::tie(a.column, a.row, a.index) < std::tie(b.column, b.row, b.index);
  });
  cell_start_.clear();
  if (entries_.empty()) return;
  first_column_ = entries_.front().column;
  const std::int64_t columns = entries_.back().column - first_column_ + 1;
  std::int64_t last_row = entries_.front().row;
  first_row_ = last_row;
  for (const Entry& e : entries_) {
    first_row_ = std::min(first_row_, e.row);
    last_row = std::max(last_row, e.row);
  }
  rows_ = last_row - first_row_ + 1;
  // Column and row spans are at most 2·10¹⁸ (lattice_index clamps): compared as doubles first.
  const double cells = static_cast<double>(columns) * static_cast<double>(rows_);
  if (cells > kDenseCellsPerPoint * static_cast<double>(entries_.size()) + kDenseExtraCells) return;
  // Entries sorted by (column, row) are in the column-major order of the cells.
  cell_start_.assign(static_cast<std::size_t>(columns * rows_) + 1, 0);
  for (const Entry& e : entries_) {
    ++cell_start_[static_cast<std::size_t>((e.column - first_column_) * rows_ + e.row -
                                           first_row_) +
                  1];
  }
  for (std::size_t k = 1; k < cell_start_.size(); ++k) cell_start_[k] += cell_start_[k - 1];
}

void NeighborGrid::within(const Vec2& center_m, double radius_m,
                          std::vector<std::size_t>& out) const {
  out.clear();
  if (!(radius_m >= 0.0) || entries_.empty()) return;
  // Cells that may hold a point within the radius; a radius wider than every point's spread
  // reads every entry once.
  constexpr double kWidest = 1e12;  // more columns than any point set spans
  const double columns = cells_per_m_ == 0.0 ? 0.0 : std::ceil(radius_m * cells_per_m_);
  const auto reach = static_cast<std::int64_t>(std::min(columns, kWidest));
  const std::int64_t column = lattice_index(center_m.x(), cells_per_m_);
  const std::int64_t row = lattice_index(center_m.y(), cells_per_m_);
  const auto first_column = std::max(entries_.front().column, column - reach);
  const auto last_column = std::min(entries_.back().column, column + reach);
  const auto keep = [&](const Entry& e) {
    if ((points_[e.index] - center_m).norm() <= radius_m) out.push_back(e.index);
  };
  if (!cell_start_.empty()) {
    const std::int64_t first_row = std::max(first_row_, row - reach);
    const std::int64_t last_row = std::min(first_row_ + rows_ - 1, row + reach);
    for (std::int64_t c = first_column; c <= last_column && first_row <= last_row; ++c) {
      const std::int64_t base = (c - first_column_) * rows_ - first_row_;
      const std::size_t end = cell_start_[static_cast<std::size_t>(base + last_row) + 1];
      for (std::size_t k = cell_start_[static_cast<std::size_t>(base + first_row)]; k < end; ++k) {
        keep(entries_[k]);
      }
    }
  } else if (last_column - first_column + 1 > static_cast<std::int64_t>(entries_.size())) {
    for (const Entry& e : entries_) keep(e);  // fewer entries than columns to search
  } else {
    for (std::int64_t c = first_column; c <= last_column; ++c) {
      auto at =
          std::lower_bound(entries_.begin(), entries_.end(), std::pair{c, row - reach},
                           [](const Entry& e, const std::pair<std::int64_t, std::int64_t>& key) {
                             return std::tie(e.column, e.row) < std::tie(key.first, key.second);
                           });
      for (; at != entries_.end() && at->column == c && at->row <= row + reach; ++at) keep(*at);
    }
  }
  std::sort(out.begin(), out.end());
}

}  // namespace safeform::geometry
