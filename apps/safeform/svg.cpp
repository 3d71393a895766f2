#include "svg.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <iterator>
#include <string_view>
#include <utility>

namespace safeform::app {
namespace {

constexpr double kPixelsPerMetre = 220.0;
constexpr double kMarginPx = 40.0;
constexpr int kSnapshots = 5;
constexpr std::array<const char*, 8> kColours{"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                              "#ff7f0e", "#17becf", "#8c564b", "#e377c2"};

// Path colours of the composed controller's modes; other controllers' paths keep robot colours.
constexpr std::array<std::pair<std::string_view, const char*>, 7> kModeColours{{
    {"nominal", "#2ca02c"},
    {"slack", "#ff7f0e"},
    {"recovery", "#1f77b4"},
    {"safety", "#d62728"},
    {"connectivity_separation", "#9467bd"},
    {"separate_and_reach", "#8c564b"},
    {"stop", "#7f7f7f"},
}};

const char* mode_colour(std::string_view mode) {
  for (const auto& [name, colour] : kModeColours) {
    if (name == mode) return colour;
  }
  return nullptr;
}

struct Frame {
  Vec2 min = Vec2::Constant(1e9);
  Vec2 max = Vec2::Constant(-1e9);
  void include(const Vec2& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  [[nodiscard]] double x(double world_x) const {
    return kMarginPx + (world_x - min.x()) * kPixelsPerMetre;
  }
  [[nodiscard]] double y(double world_y) const {
    return kMarginPx + (max.y() - world_y) * kPixelsPerMetre;
  }
  [[nodiscard]] double width() const {
    return 2 * kMarginPx + (max.x() - min.x()) * kPixelsPerMetre;
  }
  [[nodiscard]] double height() const {
    return 2 * kMarginPx + (max.y() - min.y()) * kPixelsPerMetre + 56;
  }
};

std::string polygon_points(const Frame& f, const geometry::Polygon& p) {
  std::string points;
  for (const Vec2& v : p.vertices()) {
    fmt::format_to(std::back_inserter(points), "{:.1f},{:.1f} ", f.x(v.x()), f.y(v.y()));
  }
  return points;
}

}  // namespace

std::string trajectory_svg(const sim::SimulationSpec& spec, const sim::RunRecord& record,
                           const std::string& title) {
  const std::size_t instants = record.samples.size();
  std::vector<std::size_t> snapshots;
  snapshots.reserve(kSnapshots);
  for (int s = 0; s < kSnapshots; ++s) {
    snapshots.push_back(
        instants <= 1 ? 0 : (instants - 1) * static_cast<std::size_t>(s) / (kSnapshots - 1));
  }
  Frame f;
  f.include(spec.team.goal_m);
  for (const auto& robots : record.samples) {
    for (const sim::RobotSample& r : robots) f.include(r.pose.position_m);
  }
  for (const sim::MovingObstacle& o : spec.obstacles) {
    for (std::size_t k : snapshots) {
      const geometry::Polygon shape = o.shape_at(record.time_s[k]);
      for (const Vec2& v : shape.vertices()) f.include(v);
    }
  }
  f.min -= Vec2::Constant(0.1);
  f.max += Vec2::Constant(0.1);

  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0f}\" height=\"{:.0f}\" "
      "font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
      "fill=\"white\"/>\n<text x=\"{:.0f}\" y=\"20\" font-size=\"14\">{}</text>\n",
      f.width(), f.height(), kMarginPx, title);
  // Obstacles: static ones once, moving ones at each snapshot, fading from early to late.
  for (const sim::MovingObstacle& o : spec.obstacles) {
    if (o.is_static()) {
      fmt::format_to(std::back_inserter(svg),
                     "<polygon points=\"{}\" fill=\"#555\" fill-opacity=\"0.7\"/>\n",
                     polygon_points(f, o.shape_at_start()));
      continue;
    }
    for (std::size_t s = 0; s < snapshots.size(); ++s) {
      const double opacity =
          0.15 + 0.5 * static_cast<double>(s) / static_cast<double>(snapshots.size() - 1);
      fmt::format_to(
          std::back_inserter(svg),
          "<polygon points=\"{}\" fill=\"#e6a000\" fill-opacity=\"{:.2f}\" stroke=\"#b07800\"/>\n",
          polygon_points(f, o.shape_at(record.time_s[snapshots[s]])), opacity);
    }
  }
  // Formation snapshots: the formation edges at each snapshot.
  for (std::size_t k : snapshots) {
    for (const auto& [a, b] : spec.team.formation_edges) {
      const Vec2& p = record.samples[k][static_cast<std::size_t>(a)].pose.position_m;
      const Vec2& q = record.samples[k][static_cast<std::size_t>(b)].pose.position_m;
      fmt::format_to(
          std::back_inserter(svg),
          "<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#888\" "
          "stroke-dasharray=\"3,2\"/>\n",
          f.x(p.x()), f.y(p.y()), f.x(q.x()), f.y(q.y()));
    }
  }
  // Paths, starts (circles) and ends (filled discs of the robot radius).
  const double radius_px = spec.team.robot_radius_m * kPixelsPerMetre;
  bool any_mode_colour = false;
  for (std::size_t i = 0; i < static_cast<std::size_t>(spec.team.size()); ++i) {
    const char* colour = kColours[i % kColours.size()];
    // One polyline per run of equal modes; sample k's mode holds from instant k to k + 1.
    std::size_t k = 0;
    while (k + 1 < record.samples.size()) {
      const std::string_view mode = record.samples[k][i].mode;
      const char* stroke = mode_colour(mode);
      any_mode_colour = any_mode_colour || stroke != nullptr;
      std::string path;
      std::size_t end = k;
      while (end + 1 < record.samples.size() && (end == k || record.samples[end][i].mode == mode)) {
        fmt::format_to(std::back_inserter(path), "{:.1f},{:.1f} ",
                       f.x(record.samples[end][i].pose.position_m.x()),
                       f.y(record.samples[end][i].pose.position_m.y()));
        ++end;
      }
      fmt::format_to(std::back_inserter(path), "{:.1f},{:.1f} ",
                     f.x(record.samples[end][i].pose.position_m.x()),
                     f.y(record.samples[end][i].pose.position_m.y()));
      fmt::format_to(std::back_inserter(svg),
                     "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>\n",
                     path, stroke != nullptr ? stroke : colour);
      k = end;
    }
    const Vec2& start = record.samples.front()[i].pose.position_m;
    const Vec2& end = record.samples.back()[i].pose.position_m;
    fmt::format_to(
        std::back_inserter(svg),
        "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{:.1f}\" fill=\"none\" stroke=\"{}\"/>\n"
        "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{:.1f}\" fill=\"{}\"/>\n",
        f.x(start.x()), f.y(start.y()), radius_px, colour, f.x(end.x()), f.y(end.y()), radius_px,
        colour);
  }
  const Vec2& goal = spec.team.goal_m;
  fmt::format_to(std::back_inserter(svg),
                 "<path d=\"M{0:.1f},{1:.1f} m-6,-6 l12,12 m0,-12 l-12,12\" stroke=\"black\" "
                 "stroke-width=\"2\"/>\n",
                 f.x(goal.x()), f.y(goal.y()));
  // Scale bar and a two-line legend along the bottom.
  const double base = f.height() - 60;
  fmt::format_to(
      std::back_inserter(svg),
      "<line x1=\"{0:.0f}\" y1=\"{1:.0f}\" x2=\"{2:.0f}\" y2=\"{1:.0f}\" stroke=\"black\" "
      "stroke-width=\"3\"/>\n<text x=\"{0:.0f}\" y=\"{3:.0f}\">0.5 m</text>\n",
      kMarginPx, base, kMarginPx + 0.5 * kPixelsPerMetre, base - 6);
  fmt::format_to(
      std::back_inserter(svg),
      "<text x=\"{0:.0f}\" y=\"{1:.0f}\">grey: static obstacle · orange: moving obstacle at {2} "
      "instants (fainter = earlier)</text>\n<text x=\"{0:.0f}\" y=\"{3:.0f}\">dashed: formation "
      "at the same instants · open / filled circle: start / end · ×: goal</text>\n",
      kMarginPx, base + 20, kSnapshots, base + 36);
  if (any_mode_colour) {
    double x = kMarginPx;
    svg +=
        fmt::format("<text x=\"{:.0f}\" y=\"{:.0f}\">path colour = mode:</text>\n", x, base + 52);
    x += 130;
    for (const auto& [name, stroke] : kModeColours) {
      fmt::format_to(std::back_inserter(svg),
                     "<text x=\"{:.0f}\" y=\"{:.0f}\" fill=\"{}\">{}</text>\n", x, base + 52,
                     stroke, name);
      x += 7.0 * static_cast<double>(name.size()) + 12.0;
    }
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace safeform::app
