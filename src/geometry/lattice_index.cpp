#include "safeform/geometry/lattice_index.hpp"

#include <cmath>
#include <limits>

#include "safeform/core/error.hpp"

namespace safeform::geometry {

bool LatticeIndex::build(std::span<const Vec2> points_m, double cell_m, int max_radius_cells) {
  if (!(cell_m > 0.0) || !std::isfinite(cell_m)) {
    throw Error("LatticeIndex: the cell size must be positive and finite");
  }
  if (max_radius_cells < 0) throw Error("LatticeIndex: the query radius must be >= 0");
  if (points_m.size() >= std::numeric_limits<std::uint32_t>::max()) {
    throw Error("LatticeIndex: too many points");
  }
  cells_per_m_ = 1.0 / cell_m;
  max_radius_ = max_radius_cells;
  columns_ = rows_ = 0;  // an empty index: every query returns at once
  cells_.clear();
  points_.assign(points_m.begin(), points_m.end());
  empty_slot_ = static_cast<std::uint32_t>(points_m.size());
  points_.emplace_back(kFar, kFar);
  if (points_m.empty()) return true;
  Vec2 low = points_m.front();
  Vec2 high = points_m.front();
  for (const Vec2& p : points_m) {
    if (!p.allFinite()) throw Error("LatticeIndex: every point must be finite");
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  // (the lattice index is monotone, so the box's corners give the cells' range)
  const std::int64_t low_i = lattice_index(low.x(), cells_per_m_);
  const std::int64_t high_i = lattice_index(high.x(), cells_per_m_);
  const std::int64_t low_j = lattice_index(low.y(), cells_per_m_);
  const std::int64_t high_j = lattice_index(high.y(), cells_per_m_);
  // Padded by twice the query radius on every side (see for_each_cell_near).
  const std::int64_t pad = 2 * static_cast<std::int64_t>(max_radius_cells);
  const double columns = static_cast<double>(high_i - low_i) + 1.0 + 2.0 * static_cast<double>(pad);
  const double rows = static_cast<double>(high_j - low_j) + 1.0 + 2.0 * static_cast<double>(pad);
  if (columns * rows > static_cast<double>(kMaxCells)) return false;
  first_column_ = low_i - pad;
  first_row_ = low_j - pad;
  columns_ = static_cast<std::int64_t>(columns);
  rows_ = static_cast<std::int64_t>(rows);
  cells_.assign(static_cast<std::size_t>(columns_ * rows_), empty_slot_);
  for (std::size_t k = 0; k < points_m.size(); ++k) {
    const std::int64_t i = lattice_index(points_m[k].x(), cells_per_m_) - first_column_;
    const std::int64_t j = lattice_index(points_m[k].y(), cells_per_m_) - first_row_;
    cells_[static_cast<std::size_t>(i * rows_ + j)] = static_cast<std::uint32_t>(k);
  }
  return true;
}

}  // namespace safeform::geometry
