#include "safeform/planning/occupancy_grid.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "safeform/core/error.hpp"

namespace safeform::planning {
namespace {

constexpr double kSamplesPerCell = 2.0;  // outline and segment samples per cell width

}  // namespace

OccupancyGrid::OccupancyGrid(const Vec2& lower_m, const Vec2& upper_m, double cell_m,
                             double inflation_m, double near_m)
    : origin_m_(lower_m), cell_m_(cell_m) {
  if (!(cell_m > 0.0) || !std::isfinite(cell_m)) {
    throw Error(fmt::format("occupancy grid: cell width {} m must be finite and > 0", cell_m));
  }
  if (!(inflation_m >= 0.0) || !std::isfinite(inflation_m)) {
    throw Error(fmt::format("occupancy grid: inflation {} m must be finite and >= 0", inflation_m));
  }
  if (!(near_m >= inflation_m) || !std::isfinite(near_m)) {
    throw Error(fmt::format("occupancy grid: near radius {} m must be finite and >= the inflation",
                            near_m));
  }
  if (!lower_m.allFinite() || !upper_m.allFinite() || !(upper_m.x() > lower_m.x()) ||
      !(upper_m.y() > lower_m.y())) {
    throw Error("occupancy grid: the box must be finite and non-empty");
  }
  const double columns = std::ceil((upper_m.x() - lower_m.x()) / cell_m);
  const double rows = std::ceil((upper_m.y() - lower_m.y()) / cell_m);
  if (columns * rows > static_cast<double>(kMaxCells)) {
    throw Error(
        fmt::format("occupancy grid: {:.0f} x {:.0f} cells of {} m exceed the limit of {} cells",
                    columns, rows, cell_m, kMaxCells));
  }
  columns_ = static_cast<int>(columns);
  rows_ = static_cast<int>(rows);
  const auto cells = static_cast<std::size_t>(columns_) * static_cast<std::size_t>(rows_);
  occupied_.assign(cells, 0);
  inflated_.assign(cells, 0);
  near_.assign(cells, 0);
  stamp_.assign(cells, 0);
  const auto disc = [&](double radius_m, std::vector<Cell>& stencil) {
    const int reach = static_cast<int>(std::floor(radius_m / cell_m));
    for (int dr = -reach; dr <= reach; ++dr) {
      for (int dc = -reach; dc <= reach; ++dc) {
        if ((dc * dc + dr * dr) * cell_m * cell_m <= radius_m * radius_m) {
          stencil.push_back({dc, dr});
        }
      }
    }
  };
  disc(inflation_m, stencil_);
  disc(near_m, near_stencil_);
}

std::optional<Cell> OccupancyGrid::cell_of(const Vec2& point_m) const {
  if (empty() || !point_m.allFinite()) return std::nullopt;
  const double x = std::floor((point_m.x() - origin_m_.x()) / cell_m_);
  const double y = std::floor((point_m.y() - origin_m_.y()) / cell_m_);
  if (x < 0.0 || y < 0.0 || x >= columns_ || y >= rows_) return std::nullopt;
  return Cell{static_cast<int>(x), static_cast<int>(y)};
}

Vec2 OccupancyGrid::centre_of(const Cell& cell) const {
  return origin_m_ + cell_m_ * Vec2(cell.column + 0.5, cell.row + 0.5);
}

void OccupancyGrid::set_occupied(int index, bool occupied) {
  occupied_[static_cast<std::size_t>(index)] = occupied ? 1 : 0;
  ++version_;
  const Cell c = cell_at(index);
  const auto stamp_disc = [&](const std::vector<Cell>& stencil, std::vector<std::uint16_t>& layer) {
    for (const Cell& offset : stencil) {
      const int column = c.column + offset.column;
      const int row = c.row + offset.row;
      if (column < 0 || row < 0 || column >= columns_ || row >= rows_) continue;
      std::uint16_t& count = layer[static_cast<std::size_t>(index_of({column, row}))];
      count = static_cast<std::uint16_t>(occupied ? count + 1 : count - 1);
    }
  };
  stamp_disc(stencil_, inflated_);
  stamp_disc(near_stencil_, near_);
}

int OccupancyGrid::mark_outline(const geometry::Polygon& polygon, std::uint32_t stamp) {
  if (empty()) return 0;
  int added = 0;
  const std::vector<Vec2>& v = polygon.vertices();
  for (std::size_t e = 0; e < v.size(); ++e) {
    const Vec2& a = v[e];
    const Vec2& b = v[(e + 1) % v.size()];
    const int samples =
        std::max(1, static_cast<int>(std::ceil((b - a).norm() * kSamplesPerCell / cell_m_)));
    for (int s = 0; s < samples; ++s) {
      const std::optional<Cell> cell = cell_of(a + (b - a) * (static_cast<double>(s) / samples));
      if (!cell) continue;
      const int index = index_of(*cell);
      if (occupied_[static_cast<std::size_t>(index)] == 0) {
        set_occupied(index, true);
        ++added;
      }
      stamp_[static_cast<std::size_t>(index)] = stamp;
    }
  }
  return added;
}

int OccupancyGrid::clear_unseen(const Vec2& centre_m, double radius_m, std::uint32_t stamp,
                                const std::function<bool(const Vec2&)>& in_view) {
  if (empty() || !centre_m.allFinite() || !(radius_m >= 0.0)) return 0;
  const auto clamped = [&](double offset_m, int cells) {
    return static_cast<int>(std::clamp(std::floor(offset_m / cell_m_), 0.0, cells - 1.0));
  };
  const Cell lo{clamped(centre_m.x() - radius_m - origin_m_.x(), columns_),
                clamped(centre_m.y() - radius_m - origin_m_.y(), rows_)};
  const Cell hi{clamped(centre_m.x() + radius_m - origin_m_.x(), columns_),
                clamped(centre_m.y() + radius_m - origin_m_.y(), rows_)};
  int cleared = 0;
  for (int row = lo.row; row <= hi.row; ++row) {
    const std::uint8_t* line = occupied_.data() + static_cast<std::size_t>(index_of({0, row}));
    for (int column = lo.column; column <= hi.column; ++column) {
      // Most cells are free: eight at a time are skipped while they are.
      constexpr int kWord = sizeof(std::uint64_t);
      for (std::uint64_t word = 0; column + kWord <= hi.column + 1; column += kWord) {
        std::memcpy(&word, line + column, kWord);
        if (word != 0) break;
      }
      if (column > hi.column) break;
      const int index = index_of({column, row});
      if (line[column] == 0 || stamp_[static_cast<std::size_t>(index)] == stamp ||
          (centre_of({column, row}) - centre_m).norm() > radius_m) {
        continue;
      }
      bool seen_beside = false;
      for (int dr = -1; dr <= 1 && !seen_beside; ++dr) {
        for (int dc = -1; dc <= 1 && !seen_beside; ++dc) {
          const int c = column + dc;
          const int r = row + dr;
          if (c < 0 || r < 0 || c >= columns_ || r >= rows_) continue;
          const auto k = static_cast<std::size_t>(index_of({c, r}));
          seen_beside = occupied_[k] != 0 && stamp_[k] == stamp;
        }
      }
      if (seen_beside || !in_view(centre_of({column, row}))) continue;
      set_occupied(index, false);
      ++cleared;
    }
  }
  return cleared;
}

bool OccupancyGrid::blocked_at(const Vec2& point_m) const {
  const std::optional<Cell> cell = cell_of(point_m);
  return cell && blocked(index_of(*cell));
}

bool OccupancyGrid::segment_free(const Vec2& from_m, const Vec2& to_m,
                                 double ignore_near_from_m) const {
  if (empty()) return true;
  const double length = (to_m - from_m).norm();
  const int samples = std::max(1, static_cast<int>(std::ceil(length * kSamplesPerCell / cell_m_)));
  for (int s = 0; s <= samples; ++s) {
    const double along = length * s / samples;
    if (along < ignore_near_from_m) continue;
    if (blocked_at(from_m + (to_m - from_m) * (static_cast<double>(s) / samples))) return false;
  }
  return true;
}

}  // namespace safeform::planning
