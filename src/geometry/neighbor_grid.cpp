#include "safeform/geometry/neighbor_grid.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "safeform/core/error.hpp"
#include "safeform/geometry/lattice_index.hpp"

namespace safeform::geometry {
namespace {

// The table has at least this many slots per point, so that probes stay short.
constexpr std::size_t kSlotsPerPoint = 2;
constexpr std::size_t kMinSlots = 16;

std::size_t cell_hash(std::int64_t column, std::int64_t row) {
  const auto c = static_cast<std::uint64_t>(column) * 0x9E3779B97F4A7C15ULL;
  const auto r = static_cast<std::uint64_t>(row) * 0xC2B2AE3D27D4EB4FULL;
  const std::uint64_t h = c ^ (r + (c >> 29));
  return static_cast<std::size_t>(h ^ (h >> 32));
}

// ‖p − c‖ ≤ r, as the norm would decide it, with the square root taken only within round-off
// of the boundary.
bool within_radius(const Vec2& p, const Vec2& center, double radius_squared, double radius) {
  constexpr double kBand = 1e-12;
  const double d2 = (p - center).squaredNorm();
  if (d2 < radius_squared * (1.0 - kBand)) return true;
  if (d2 > radius_squared * (1.0 + kBand)) return false;
  return std::sqrt(d2) <= radius;
}

}  // namespace

std::size_t NeighborGrid::slot_of(std::int64_t column, std::int64_t row) const {
  std::size_t slot = cell_hash(column, row) & slot_mask_;
  while (slots_[slot].count != 0 && (slots_[slot].column != column || slots_[slot].row != row)) {
    slot = (slot + 1) & slot_mask_;
  }
  return slot;
}

void NeighborGrid::build(std::span<const Vec2> points_m, double cell_m) {
  if (!(cell_m > 0.0)) {
    throw Error(fmt::format("NeighborGrid: cell size must be > 0 (got {})", cell_m));
  }
  if (points_m.size() >= std::numeric_limits<std::uint32_t>::max()) {
    throw Error(fmt::format("NeighborGrid: {} points are more than it indexes", points_m.size()));
  }
  points_ = points_m;
  cells_per_m_ = 1.0 / cell_m;  // 0 for an infinite cell: every point in one
  const std::size_t slots = std::bit_ceil(std::max(kMinSlots, kSlotsPerPoint * points_m.size()));
  slot_mask_ = slots - 1;
  slots_.assign(slots, Slot{});
  occupied_cells_ = 0;
  point_slot_.resize(points_m.size());
  for (std::size_t k = 0; k < points_m.size(); ++k) {
    const std::int64_t column = lattice_index(points_m[k].x(), cells_per_m_);
    const std::int64_t row = lattice_index(points_m[k].y(), cells_per_m_);
    const std::size_t slot = slot_of(column, row);
    Slot& cell = slots_[slot];
    if (cell.count == 0) {
      cell.column = column;
      cell.row = row;
      ++occupied_cells_;
    }
    ++cell.count;
    point_slot_[k] = static_cast<std::uint32_t>(slot);
  }
  std::uint32_t start = 0;
  for (Slot& cell : slots_) {
    cell.start = start;
    start += cell.count;
  }
  // Points in index order, each at its cell's next place; each start is left one cell on.
  order_.resize(points_m.size());
  for (std::size_t k = 0; k < points_m.size(); ++k) {
    order_[slots_[point_slot_[k]].start++] = static_cast<std::uint32_t>(k);
  }
  for (Slot& cell : slots_) cell.start -= cell.count;
}

void NeighborGrid::within(const Vec2& center_m, double radius_m,
                          std::vector<std::size_t>& out) const {
  out.clear();
  if (!(radius_m >= 0.0) || points_.empty() || center_m.hasNaN()) return;
  const double radius_squared = radius_m * radius_m;
  // Cells that may hold a point within the radius; where there are more of them than occupied
  // cells, every point is tested instead, in index order.
  const double reach = cells_per_m_ == 0.0 ? 0.0 : std::ceil(radius_m * cells_per_m_);
  const double window = (2.0 * reach + 1.0) * (2.0 * reach + 1.0);
  if (window > static_cast<double>(occupied_cells_)) {
    for (std::size_t k = 0; k < points_.size(); ++k) {
      if (within_radius(points_[k], center_m, radius_squared, radius_m)) out.push_back(k);
    }
    return;
  }
  const auto cells = static_cast<std::int64_t>(reach);
  const std::int64_t column = lattice_index(center_m.x(), cells_per_m_);
  const std::int64_t row = lattice_index(center_m.y(), cells_per_m_);
  for (std::int64_t c = column - cells; c <= column + cells; ++c) {
    for (std::int64_t r = row - cells; r <= row + cells; ++r) {
      const Slot& cell = slots_[slot_of(c, r)];
      const std::uint32_t* first = order_.data() + cell.start;
      for (const std::uint32_t* k = first; k != first + cell.count; ++k) {
        if (within_radius(points_[*k], center_m, radius_squared, radius_m)) out.push_back(*k);
      }
    }
  }
  std::sort(out.begin(), out.end());
}

}  // namespace safeform::geometry
