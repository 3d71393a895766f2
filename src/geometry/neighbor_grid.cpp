#include "safeform/geometry/neighbor_grid.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "safeform/core/error.hpp"
#include "safeform/geometry/lattice_index.hpp"

namespace safeform::geometry {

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
  if (last_column - first_column + 1 > static_cast<std::int64_t>(entries_.size())) {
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
