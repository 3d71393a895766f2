#include "safeform/geometry/point_grid.hpp"

#include <cmath>
#include <limits>

#include "safeform/core/error.hpp"

namespace safeform::geometry {

void PointGrid::build(std::span<const Vec2> points_m, double min_cell_m) {
  if (!(min_cell_m > 0.0) || !std::isfinite(min_cell_m)) {
    throw Error("PointGrid: the cell size must be positive and finite");
  }
  if (points_m.size() >= std::numeric_limits<std::uint32_t>::max()) {
    throw Error("PointGrid: too many points");
  }
  columns_ = 0;
  rows_ = 0;
  cell_m_ = min_cell_m;
  if (points_m.empty()) return;
  Vec2 low = points_m.front();
  Vec2 high = points_m.front();
  for (const Vec2& p : points_m) {
    if (!p.allFinite()) throw Error("PointGrid: every point must be finite");
    low = low.cwiseMin(p);
    high = high.cwiseMax(p);
  }
  origin_m_ = low;
  const Vec2 extent = high - low;
  const auto cells_along = [&](double length) { return grid_index(length, cell_m_) + 1; };
  while (static_cast<double>(cells_along(extent.x())) *
             static_cast<double>(cells_along(extent.y())) >
         static_cast<double>(kMaxCells)) {
    cell_m_ *= 2.0;
  }
  columns_ = cells_along(extent.x());
  rows_ = cells_along(extent.y());

  // Counting sort by cell. Cell c's count goes to begin_[c + 1]; after the prefix sum begin_[c + 1]
  // is the end of cell c, and filling each cell from its end, last point first, keeps input order
  // and leaves begin_[c + 1] at the start of cell c.
  begin_.assign(static_cast<std::size_t>(columns_ * rows_) + 1, 0);
  cell_of_point_.resize(points_m.size());
  for (std::size_t k = 0; k < points_m.size(); ++k) {
    const Vec2 offset = points_m[k] - origin_m_;
    const std::int64_t cell =
        grid_index(offset.x(), cell_m_) * rows_ + grid_index(offset.y(), cell_m_);
    cell_of_point_[k] = static_cast<std::uint32_t>(cell);
    ++begin_[static_cast<std::size_t>(cell) + 1];
  }
  for (std::size_t c = 1; c < begin_.size(); ++c) begin_[c] += begin_[c - 1];
  items_.resize(points_m.size());
  points_.resize(points_m.size());
  for (std::size_t k = points_m.size(); k-- > 0;) {
    const std::uint32_t slot = --begin_[cell_of_point_[k] + 1];
    items_[slot] = static_cast<std::uint32_t>(k);
    points_[slot] = points_m[k];
  }
  for (std::size_t c = 0; c + 1 < begin_.size(); ++c) begin_[c] = begin_[c + 1];
  begin_.back() = static_cast<std::uint32_t>(points_m.size());
}

}  // namespace safeform::geometry
