#pragma once
/// @file
/// A robot's map for guidance (docs/planning.md): a fixed grid of square cells over a box of the
/// plane, each cell occupied when an obstacle outline passes through it, an inflated layer that
/// blocks every cell whose centre lies within the inflation radius of an occupied cell's centre,
/// and a wider "near" layer of the cells within the preferred clearance, which paths avoid where
/// they can. Cells outside the box are free. Marks are outlines only: a closed outline blocks its
/// interior from the outside, which is all a path search needs.

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "safeform/core/types.hpp"
#include "safeform/geometry/polygon.hpp"

namespace safeform::planning {

/// A cell's column and row in an OccupancyGrid.
struct Cell {
  int column = 0;  ///< 0 at the box's lower x
  int row = 0;     ///< 0 at the box's lower y
};

/// The occupied and inflated cells of a map.
class OccupancyGrid {
 public:
  /// An empty grid of no cells (everything free).
  OccupancyGrid() = default;
  /// A grid covering [lower_m, upper_m] with cells `cell_m` wide, every cell free; occupied
  /// cells block within `inflation_m` and are near within `near_m`.
  /// @throws safeform::Error if cell_m ≤ 0, inflation_m < 0, near_m < inflation_m, the box is
  ///         empty or not finite, or it would hold more than kMaxCells cells.
  OccupancyGrid(const Vec2& lower_m, const Vec2& upper_m, double cell_m, double inflation_m,
                double near_m);

  /// The most cells a grid may hold (16 M: 64 MB of layers).
  static constexpr long kMaxCells = 16L << 20;

  /// True for the default-constructed grid of no cells.
  [[nodiscard]] bool empty() const { return columns_ == 0; }
  /// Cells along x.
  [[nodiscard]] int columns() const { return columns_; }
  /// Cells along y.
  [[nodiscard]] int rows() const { return rows_; }
  /// Cell width [m].
  [[nodiscard]] double cell_m() const { return cell_m_; }
  /// Lower corner of the box [m].
  [[nodiscard]] const Vec2& origin_m() const { return origin_m_; }

  /// The cell holding `point_m`, or nullopt outside the box (or for a non-finite point).
  [[nodiscard]] std::optional<Cell> cell_of(const Vec2& point_m) const;
  /// The centre of `cell` [m].
  [[nodiscard]] Vec2 centre_of(const Cell& cell) const;
  /// Row-major index of `cell`; @pre the cell is in the grid.
  [[nodiscard]] int index_of(const Cell& cell) const { return cell.row * columns_ + cell.column; }
  /// The cell of a row-major index.
  [[nodiscard]] Cell cell_at(int index) const { return {index % columns_, index / columns_}; }

  /// Marks every cell the outline of `polygon` passes through as occupied (it stays so until
  /// cleared) and as seen at `stamp`. Returns how many cells were newly occupied.
  int mark_outline(const geometry::Polygon& polygon, std::uint32_t stamp);
  /// Clears every occupied cell whose centre is within `radius_m` of `centre_m`, was last marked
  /// before `stamp`, has no neighbour marked at `stamp`, and is `in_view` (called with the cell's
  /// centre [m]: whether the sensor saw that far, so that an obstacle there would be marked).
  /// Returns how many were cleared.
  int clear_unseen(const Vec2& centre_m, double radius_m, std::uint32_t stamp,
                   const std::function<bool(const Vec2&)>& in_view);

  /// True when an obstacle outline passes through the cell.
  [[nodiscard]] bool occupied(int index) const { return occupied_[index] != 0; }
  /// True when the cell is within the inflation radius of an occupied cell.
  [[nodiscard]] bool blocked(int index) const { return inflated_[index] != 0; }
  /// True when the cell is within the preferred clearance of an occupied cell.
  [[nodiscard]] bool near(int index) const { return near_[index] != 0; }
  /// True when `point_m` lies in a blocked cell (false outside the box).
  [[nodiscard]] bool blocked_at(const Vec2& point_m) const;
  /// True when no blocked cell lies on the segment from `from_m` to `to_m`, apart from those
  /// within `ignore_near_from_m` of `from_m` (where a robot near a wall stands).
  [[nodiscard]] bool segment_free(const Vec2& from_m, const Vec2& to_m,
                                  double ignore_near_from_m) const;
  /// Counts every change of the occupied layer (a map version: plans older than it may be stale).
  [[nodiscard]] long version() const { return version_; }

 private:
  void set_occupied(int index, bool occupied);

  Vec2 origin_m_ = Vec2::Zero();
  double cell_m_ = 1.0;
  int columns_ = 0;
  int rows_ = 0;
  std::vector<std::uint8_t> occupied_;
  std::vector<std::uint16_t> inflated_;  // occupied cells whose inflation disc covers the cell
  std::vector<std::uint16_t> near_;      // occupied cells whose near disc covers the cell
  std::vector<std::uint32_t> stamp_;     // when each occupied cell was last marked
  std::vector<Cell> stencil_;            // cell offsets within the inflation radius
  std::vector<Cell> near_stencil_;       // cell offsets within the near radius
  long version_ = 0;
};

}  // namespace safeform::planning
