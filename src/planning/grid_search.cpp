#include "safeform/planning/grid_search.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <queue>
#include <utility>

namespace safeform::planning {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct Step {
  int dc;
  int dr;
  double length;  // in cells
};
constexpr std::array<Step, 8> kSteps{{{1, 0, 1.0},
                                      {-1, 0, 1.0},
                                      {0, 1, 1.0},
                                      {0, -1, 1.0},
                                      {1, 1, std::numbers::sqrt2},
                                      {1, -1, std::numbers::sqrt2},
                                      {-1, 1, std::numbers::sqrt2},
                                      {-1, -1, std::numbers::sqrt2}}};

// (priority, cell index), smallest priority first and then the lower index.
using Entry = std::pair<double, int>;
using MinQueue = std::priority_queue<Entry, std::vector<Entry>, std::greater<>>;

// Calls visit(neighbour index, step length in cells) for every move out of `index` that the
// passable test allows; a diagonal move needs both side cells passable too.
template <class Passable, class Visit>
void for_each_move(const OccupancyGrid& grid, int index, const Passable& passable,
                   const Visit& visit) {
  const Cell c = grid.cell_at(index);
  const auto inside = [&](int column, int row) {
    return column >= 0 && row >= 0 && column < grid.columns() && row < grid.rows();
  };
  for (const Step& s : kSteps) {
    const int column = c.column + s.dc;
    const int row = c.row + s.dr;
    if (!inside(column, row)) continue;
    const int next = grid.index_of({column, row});
    if (!passable(next)) continue;
    if (s.dc != 0 && s.dr != 0 &&
        (!passable(grid.index_of({c.column + s.dc, c.row})) ||
         !passable(grid.index_of({c.column, c.row + s.dr})))) {
      continue;
    }
    visit(next, s.length);
  }
}

double octile_cells(const Cell& a, const Cell& b) {
  const double dx = std::abs(a.column - b.column);
  const double dy = std::abs(a.row - b.row);
  return std::max(dx, dy) + (std::numbers::sqrt2 - 1.0) * std::min(dx, dy);
}

}  // namespace

std::optional<GridPath> shortest_path(const OccupancyGrid& grid, const Vec2& start_m,
                                      const Vec2& goal_m) {
  const std::optional<Cell> start = grid.cell_of(start_m);
  const std::optional<Cell> goal = grid.cell_of(goal_m);
  if (!start || !goal) return std::nullopt;
  const int goal_index = grid.index_of(*goal);
  if (grid.blocked(goal_index)) return std::nullopt;
  const int start_index = grid.index_of(*start);
  const auto cells = static_cast<std::size_t>(grid.columns()) * grid.rows();
  std::vector<double> cost(cells, kInfinity);
  std::vector<int> parent(cells, -1);
  std::vector<char> done(cells, 0);
  MinQueue open;
  cost[static_cast<std::size_t>(start_index)] = 0.0;
  open.emplace(octile_cells(*start, *goal), start_index);
  while (!open.empty()) {
    const int current = open.top().second;
    open.pop();
    if (done[static_cast<std::size_t>(current)] != 0) continue;
    done[static_cast<std::size_t>(current)] = 1;
    if (current == goal_index) break;
    // A blocked cell may be left (the start's), never entered from a free one.
    const bool from_blocked = grid.blocked(current);
    const auto passable = [&](int next) { return from_blocked || !grid.blocked(next); };
    const double here = cost[static_cast<std::size_t>(current)];
    for_each_move(grid, current, passable, [&](int next, double length) {
      const double through = here + length * (grid.near(next) ? kNearCellCost : 1.0);
      if (through < cost[static_cast<std::size_t>(next)]) {
        cost[static_cast<std::size_t>(next)] = through;
        parent[static_cast<std::size_t>(next)] = current;
        open.emplace(through + octile_cells(grid.cell_at(next), *goal), next);
      }
    });
  }
  if (done[static_cast<std::size_t>(goal_index)] == 0) return std::nullopt;
  std::vector<int> chain;
  for (int c = goal_index; c != start_index; c = parent[static_cast<std::size_t>(c)]) {
    chain.push_back(c);
  }
  std::reverse(chain.begin(), chain.end());
  GridPath path;
  path.points_m.push_back(start_m);
  for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
    path.points_m.push_back(grid.centre_of(grid.cell_at(chain[k])));
  }
  path.points_m.push_back(goal_m);
  path.arc_m.push_back(0.0);
  for (std::size_t k = 1; k < path.points_m.size(); ++k) {
    path.arc_m.push_back(path.arc_m.back() + (path.points_m[k] - path.points_m[k - 1]).norm());
  }
  while (path.first_free + 1 < path.points_m.size() &&
         grid.blocked_at(path.points_m[path.first_free])) {
    ++path.first_free;
  }
  return path;
}

std::vector<double> distance_field(const OccupancyGrid& grid, const Vec2& goal_m) {
  const std::optional<Cell> goal = grid.cell_of(goal_m);
  if (!goal) return {};
  const auto cells = static_cast<std::size_t>(grid.columns()) * grid.rows();
  std::vector<double> field(cells, kInfinity);
  const int goal_index = grid.index_of(*goal);
  if (grid.blocked(goal_index)) return field;
  MinQueue open;
  field[static_cast<std::size_t>(goal_index)] = (grid.centre_of(*goal) - goal_m).norm();
  open.emplace(field[static_cast<std::size_t>(goal_index)], goal_index);
  const auto passable = [&](int next) { return !grid.blocked(next); };
  while (!open.empty()) {
    const double distance = open.top().first;
    const int current = open.top().second;
    open.pop();
    if (distance > field[static_cast<std::size_t>(current)]) continue;
    for_each_move(grid, current, passable, [&](int next, double length) {
      const double through = distance + length * grid.cell_m();
      if (through < field[static_cast<std::size_t>(next)]) {
        field[static_cast<std::size_t>(next)] = through;
        open.emplace(through, next);
      }
    });
  }
  return field;
}

std::optional<double> field_distance(const OccupancyGrid& grid, const std::vector<double>& field,
                                     const Vec2& point_m) {
  const std::optional<Cell> cell = grid.cell_of(point_m);
  if (!cell || field.empty()) return std::nullopt;
  double best = kInfinity;
  for (int dr = -1; dr <= 1; ++dr) {
    for (int dc = -1; dc <= 1; ++dc) {
      const Cell near{cell->column + dc, cell->row + dr};
      if (near.column < 0 || near.row < 0 || near.column >= grid.columns() ||
          near.row >= grid.rows()) {
        continue;
      }
      const double value = field[static_cast<std::size_t>(grid.index_of(near))];
      best = std::min(best, value + (grid.centre_of(near) - point_m).norm());
    }
  }
  return std::isfinite(best) ? std::optional<double>(best) : std::nullopt;
}

void PathFollower::follow(GridPath path) {
  path_ = std::move(path);
  progress_ = 0;
}

void PathFollower::clear() {
  path_ = GridPath{};
  progress_ = 0;
}

double PathFollower::update(const Vec2& position_m, double search_ahead_m) {
  const std::vector<Vec2>& p = path_.points_m;
  std::size_t best = progress_;
  double best_m = (p[progress_] - position_m).norm();
  for (std::size_t j = progress_ + 1;
       j < p.size() && path_.arc_m[j] - path_.arc_m[progress_] <= search_ahead_m; ++j) {
    const double d = (p[j] - position_m).norm();
    if (d < best_m) {
      best_m = d;
      best = j;
    }
  }
  progress_ = best;
  return best_m;
}

Vec2 PathFollower::waypoint(const OccupancyGrid& grid, const Vec2& position_m, double lookahead_m,
                            double ignore_near_m) const {
  const std::vector<Vec2>& p = path_.points_m;
  std::size_t last = progress_;
  while (last + 1 < p.size() && path_.arc_m[last + 1] - path_.arc_m[progress_] <= lookahead_m) {
    ++last;
  }
  for (std::size_t j = last; j > progress_; --j) {
    if (grid.segment_free(position_m, p[j], ignore_near_m)) return p[j];
  }
  return p[std::min(progress_ + 1, p.size() - 1)];
}

double PathFollower::remaining_m(const Vec2& position_m) const {
  return (path_.points_m[progress_] - position_m).norm() + path_.length_m() -
         path_.arc_m[progress_];
}

bool PathFollower::blocked_ahead(const OccupancyGrid& grid, double lookahead_m) const {
  for (std::size_t j = std::max(progress_, path_.first_free);
       j < path_.points_m.size() && path_.arc_m[j] - path_.arc_m[progress_] <= lookahead_m; ++j) {
    if (grid.blocked_at(path_.points_m[j])) return true;
  }
  return false;
}

}  // namespace safeform::planning
