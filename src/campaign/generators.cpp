#include "safeform/campaign/generators.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"
#include "safeform/geometry/polygon.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::campaign {
namespace {

// The robots and margins of the shipped scenes (scenarios/table1_*.yaml).
constexpr double kRadiusM = 0.045;
constexpr double kMaxSpeedMps = 0.2;
constexpr double kMarginM = 0.08;        // composed's obstacle_margin_m
constexpr double kRobotDistanceM = 0.1;  // composed's robot_distance_m (d_min)
constexpr double kDtS = 0.1;
constexpr double kProjectionDistanceM = 0.05;  // the Robotarium unicycle's look-ahead ℓ
constexpr double kClearanceWidthM = 2.0 * (kRadiusM + kMarginM);  // one robot's clearance width
constexpr double kStartClearanceM = kRadiusM + kMarginM + 0.1;    // statics from the starts
constexpr double kMoverStartClearanceM = kRadiusM + kMarginM + 0.15;
constexpr double kGoalClearanceM = kRadiusM + kMarginM + 0.05;  // anything from the slot goals
constexpr int kPlacementTries = 400;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

constexpr std::array<SceneClass, 13> kClasses{{
    {"clutter", "static convex and concave polygons between start and goal", false},
    {"gaps", "a thin wall with one gap 1.1-1.6x a robot's clearance width", false},
    {"traps", "a concave U opening toward the team, the goal behind it", false},
    {"movers", "oscillating, crossing and looping movers at 0.25-1x v_max among static blocks",
     false},
    {"fast_movers", "the same movers at 1-2x v_max", true},
    {"crowds", "20-100 robots in a grid formation among a few blocks and slow movers", false},
    {"comm_faults", "blocks and slow movers, messages lost (<= 30 %) and delayed (<= 3 steps)",
     false},
    {"sensor_faults", "blocks and slow movers, lidar noise sigma <= 0.03 m, dropout <= 20 %",
     false},
    {"unicycle", "blocks and slow movers, Robotarium unicycles with random start headings", false},
    {"tight_starts", "robots starting exactly d_min apart, one exactly at the obstacle margin",
     false},
    {"dead_robot", "blocks and slow movers, one robot stops responding mid-run", false},
    {"corridors",
     "a thick wall with one corridor 1.1-1.6x a robot's clearance width, 0.4-1.2 m long", false},
    {"swaps", "8-40 robots on a circle swap to the antipodes (goal_mode every_slot), no obstacles",
     false},
}};

struct Obstacle {
  std::string name;
  std::vector<Vec2> vertices;   // at t = 0
  std::string motion;           // YAML flow mapping, empty for a fixed obstacle
  geometry::Polygon footprint;  // what it covers over the run (itself, or its swept hull)
};

struct Scene {
  std::string comment;
  std::vector<Vec2> offsets;
  std::vector<std::pair<int, int>> edges;
  Vec2 start_centre = Vec2::Zero();
  Vec2 goal = Vec2::Zero();
  std::vector<Vec2> starts;
  std::vector<double> headings;
  std::vector<Obstacle> obstacles;
  double communication_range_m = 1.2;
  double drop_probability = 0.0;
  int delay_steps = 0;
  bool unicycle = false;
  double range_noise_m = 0.01;
  double dropout_probability = 0.0;
  std::optional<std::pair<int, double>> fault;  // robot, halt time [s]
  double time_factor = 1.0;                     // allowed time as a multiple of the usual
  std::string goal_mode = "centre";
};

// How far polygon b is from polygon a: negative when their boundaries meet or one holds the other.
double clearance(const geometry::Polygon& a, const geometry::Polygon& b) {
  const auto& va = a.vertices();
  const auto& vb = b.vertices();
  for (std::size_t i = 0; i < va.size(); ++i) {
    for (std::size_t j = 0; j < vb.size(); ++j) {
      if (geometry::segments_touch(va[i], va[(i + 1) % va.size()], vb[j],
                                   vb[(j + 1) % vb.size()])) {
        return -1.0;
      }
    }
  }
  double d = kInfinity;
  for (const Vec2& v : va) d = std::min(d, geometry::signed_distance(b, v).distance_m);
  for (const Vec2& v : vb) d = std::min(d, geometry::signed_distance(a, v).distance_m);
  return d;
}

std::vector<Vec2> rotated(std::vector<Vec2> points, double angle_rad, const Vec2& centre) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  for (Vec2& p : points) p = centre + Vec2(c * p.x() - s * p.y(), s * p.x() + c * p.y());
  return points;
}

// A convex polygon: points at sorted random angles on an ellipse, rotated, about `centre`.
std::vector<Vec2> convex_shape(Rng& rng, const Vec2& centre) {
  const auto count = static_cast<int>(rng.uniform_int(3, 7));
  std::vector<double> angles;
  angles.reserve(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    // One angle per sector keeps every sector below π, so the centre stays inside.
    angles.push_back(2.0 * std::numbers::pi * (k + rng.uniform(0.15, 0.85)) / count);
  }
  const double a = rng.uniform(0.1, 0.3);
  const double b = a * rng.uniform(0.5, 1.0);
  std::vector<Vec2> points;
  points.reserve(angles.size());
  for (const double t : angles) points.emplace_back(a * std::cos(t), b * std::sin(t));
  return rotated(points, rng.uniform(0.0, std::numbers::pi), centre);
}

// A concave polygon: an L or a U, arms 0.1-0.2 m thick, 0.3-0.7 m long, rotated.
std::vector<Vec2> concave_shape(Rng& rng, const Vec2& centre) {
  const double w = rng.uniform(0.3, 0.7);
  const double h = rng.uniform(0.3, 0.7);
  const double t = std::min(rng.uniform(0.1, 0.2), std::min(w, h) / 3.0);  // arms never meet
  std::vector<Vec2> points;
  if (rng.bernoulli(0.5)) {
    points = {{0, 0}, {w, 0}, {w, t}, {t, t}, {t, h}, {0, h}};
  } else {
    points = {{0, 0}, {w, 0}, {w, h}, {w - t, h}, {w - t, t}, {t, t}, {t, h}, {0, h}};
  }
  for (Vec2& p : points) p -= Vec2(w / 2, h / 2);
  return rotated(points, rng.uniform(0.0, 2.0 * std::numbers::pi), centre);
}

std::vector<Vec2> rectangle(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// Slot goals of the scene's robots.
std::vector<Vec2> slot_goals(const Scene& scene) {
  std::vector<Vec2> out;
  for (const Vec2& o : scene.offsets) out.push_back(scene.goal + o);
  return out;
}

double distance_to_points(const geometry::Polygon& shape, const std::vector<Vec2>& points) {
  double d = kInfinity;
  for (const Vec2& p : points) d = std::min(d, geometry::signed_distance(shape, p).distance_m);
  return d;
}

// Adds an obstacle if its footprint keeps the clearances of a feasible scene: from the starts and
// slot goals, and `gap_m` from every other obstacle's footprint (for a mover, a robot's clearance
// width and 5 cm from every static block and every other mover's path, so that no mover ever
// closes a gap narrower than a robot).
bool try_add(Scene& scene, Obstacle obstacle, double start_clearance_m, double gap_m) {
  if (distance_to_points(obstacle.footprint, scene.starts) < start_clearance_m) return false;
  if (distance_to_points(obstacle.footprint, slot_goals(scene)) < kGoalClearanceM) return false;
  for (const Obstacle& other : scene.obstacles) {
    if (clearance(obstacle.footprint, other.footprint) < gap_m) return false;
  }
  scene.obstacles.push_back(std::move(obstacle));
  return true;
}

// The region between start and goal where obstacles go.
struct Box {
  double x0, x1, y0, y1;
};
Box field(const Scene& scene, double formation_radius_m) {
  return {scene.start_centre.x() + formation_radius_m + 0.4,
          scene.goal.x() - formation_radius_m - 0.2, -1.4, 1.4};
}

Vec2 draw_point(Rng& rng, const Box& box) {
  return {rng.uniform(box.x0, box.x1), rng.uniform(box.y0, box.y1)};
}

void add_statics(Scene& scene, Rng& rng, const Box& box, int count, double concave_share) {
  int placed = 0;
  for (int attempt = 0; attempt < kPlacementTries && placed < count; ++attempt) {
    const Vec2 centre = draw_point(rng, box);
    std::vector<Vec2> vertices =
        rng.bernoulli(concave_share) ? concave_shape(rng, centre) : convex_shape(rng, centre);
    Obstacle o{fmt::format("block_{}", placed), vertices, "", geometry::Polygon(vertices)};
    if (try_add(scene, std::move(o), kStartClearanceM, 1.4 * kClearanceWidthM)) ++placed;
  }
}

// The hull of a convex shape translated along its whole path (`offsets` sampled over the run).
geometry::Polygon swept(const std::vector<Vec2>& vertices, const std::vector<Vec2>& offsets) {
  std::vector<Vec2> points;
  for (const Vec2& d : offsets) {
    for (const Vec2& v : vertices) points.push_back(v + d);
  }
  return *geometry::Polygon::hull_of(points);
}

double run_time_s(const Scene& scene) {
  return scene.time_factor * ((scene.goal - scene.start_centre).norm() / (0.5 * kMaxSpeedMps) + 40);
}

// A mover: oscillating across the path, looping through waypoints, or crossing once at constant
// velocity; a convex block of 0.1-0.25 m at speed `speed_mps`.
std::optional<Obstacle> draw_mover(Rng& rng, const Box& box, double speed_mps, int index,
                                   double duration_s) {
  const double half = rng.uniform(0.05, 0.125);
  const Vec2 centre = draw_point(rng, box);
  const std::vector<Vec2> vertices =
      rotated(rectangle(-half, -half, half, half), rng.uniform(0.0, std::numbers::pi / 2), centre);
  std::vector<Vec2> path;  // offsets over the run
  std::string motion;
  const auto type = rng.uniform_int(0, 2);
  constexpr int kSamples = 64;
  if (type == 0) {
    const double heading = std::numbers::pi / 2 + rng.uniform(-0.5, 0.5);
    const Vec2 axis(std::cos(heading), std::sin(heading));
    const double amplitude = rng.uniform(0.3, 0.8);
    const double period = 2.0 * std::numbers::pi * amplitude / speed_mps;  // peak speed
    const double phase = rng.uniform(0.0, 2.0 * std::numbers::pi);
    motion = fmt::format(
        "{{type: oscillation, axis: [{:.4f}, {:.4f}], amplitude_m: {:.4f}, period_s: {:.4f}, "
        "phase_rad: {:.4f}}}",
        axis.x(), axis.y(), amplitude, period, phase);
    for (int k = 0; k <= kSamples; ++k) {
      path.push_back(amplitude * std::sin(phase + 2.0 * std::numbers::pi * k / kSamples) * axis);
    }
  } else if (type == 1) {
    std::vector<Vec2> waypoints{centre};
    const auto legs = rng.uniform_int(2, 4);
    for (int k = 1; k < legs; ++k) {
      waypoints.push_back(centre + Vec2(rng.uniform(-0.6, 0.6), rng.uniform(-0.8, 0.8)));
    }
    std::string list;
    for (const Vec2& w : waypoints) {
      list += fmt::format("{}[{:.4f}, {:.4f}]", list.empty() ? "" : ", ", w.x(), w.y());
      path.push_back(w - centre);
    }
    motion =
        fmt::format("{{type: waypoints, waypoints_m: [{}], speed_mps: {:.4f}}}", list, speed_mps);
  } else {
    // Crosses the path once: starts outside the field and moves across it.
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const Vec2 velocity(0.0, -side * speed_mps);
    const double travel = speed_mps * duration_s;
    const Vec2 shift(0.0, side * rng.uniform(0.5, 1.5));
    std::vector<Vec2> moved;
    moved.reserve(vertices.size());
    for (const Vec2& v : vertices) moved.push_back(v + shift);
    motion = fmt::format("{{type: constant_velocity, velocity_mps: [{:.4f}, {:.4f}]}}",
                         velocity.x(), velocity.y());
    for (int k = 0; k <= kSamples; ++k) {
      path.push_back(velocity.normalized() * travel * k / kSamples);
    }
    return Obstacle{fmt::format("mover_{}", index), moved, motion, swept(moved, path)};
  }
  return Obstacle{fmt::format("mover_{}", index), vertices, motion, swept(vertices, path)};
}

void add_movers(Scene& scene, Rng& rng, const Box& box, int count, double min_speed_mps,
                double max_speed_mps) {
  int placed = 0;
  for (int attempt = 0; attempt < kPlacementTries && placed < count; ++attempt) {
    std::optional<Obstacle> mover =
        draw_mover(rng, box, rng.uniform(min_speed_mps, max_speed_mps), placed, run_time_s(scene));
    if (mover &&
        try_add(scene, std::move(*mover), kMoverStartClearanceM, kClearanceWidthM + 0.05)) {
      ++placed;
    }
  }
}

// A ring of n robots with neighbours `side_m` apart (a pair for n = 2), edges round the ring.
void ring_formation(Scene& scene, int n, double side_m) {
  scene.offsets.clear();
  scene.edges.clear();
  if (n == 2) {
    scene.offsets = {{0, -side_m / 2}, {0, side_m / 2}};
    scene.edges = {{0, 1}};
    return;
  }
  const double radius = side_m / (2.0 * std::sin(std::numbers::pi / n));
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * std::numbers::pi * i / n;
    scene.offsets.emplace_back(radius * std::cos(t), radius * std::sin(t));
    scene.edges.emplace_back(i, (i + 1) % n);
  }
}

// A grid of n robots, `spacing_m` apart, edges between grid neighbours.
void grid_formation(Scene& scene, int n, double spacing_m) {
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + columns - 1) / columns;
  scene.offsets.clear();
  scene.edges.clear();
  for (int i = 0; i < n; ++i) {
    const int r = i / columns;
    const int c = i % columns;
    scene.offsets.emplace_back((c - 0.5 * (columns - 1)) * spacing_m,
                               (r - 0.5 * (rows - 1)) * spacing_m);
    if (c > 0) scene.edges.emplace_back(i - 1, i);
    if (r > 0) scene.edges.emplace_back(i - columns, i);
  }
}

double formation_radius(const Scene& scene) {
  double r = 0.0;
  for (const Vec2& o : scene.offsets) r = std::max(r, o.norm());
  return r + kRadiusM;
}

// Start and goal of the formation centre, the robots at their slots round the start.
void place_team(Scene& scene, Rng& rng, double half_length_m) {
  scene.start_centre = Vec2(-half_length_m, rng.uniform(-0.3, 0.3));
  scene.goal = Vec2(half_length_m, rng.uniform(-0.5, 0.5));
  scene.starts.clear();
  scene.headings.clear();
  for (const Vec2& o : scene.offsets) {
    scene.starts.push_back(scene.start_centre + o);
    scene.headings.push_back(scene.unicycle ? rng.uniform(-std::numbers::pi, std::numbers::pi)
                                            : 0.0);
  }
}

void small_team(Scene& scene, Rng& rng, int min_robots, int max_robots) {
  const auto n = static_cast<int>(rng.uniform_int(min_robots, max_robots));
  ring_formation(scene, n, rng.uniform(0.25, 0.35));
  place_team(scene, rng, 1.6 + formation_radius(scene));
}

// Static blocks and slow movers: the base of the fault classes.
void blocks_and_slow_movers(Scene& scene, Rng& rng) {
  small_team(scene, rng, 3, 8);
  const Box box = field(scene, formation_radius(scene));
  add_statics(scene, rng, box, static_cast<int>(rng.uniform_int(2, 5)), 0.3);
  add_movers(scene, rng, box, static_cast<int>(rng.uniform_int(1, 2)), 0.25 * kMaxSpeedMps,
             kMaxSpeedMps);
}

void clutter(Scene& scene, Rng& rng) {
  small_team(scene, rng, 3, 8);
  add_statics(scene, rng, field(scene, formation_radius(scene)),
              static_cast<int>(rng.uniform_int(4, 10)), 0.4);
}

// A wall across the way with one opening `depth` long (a gap or a corridor).
void wall_with_opening(Scene& scene, Rng& rng, double min_depth_m, double max_depth_m) {
  small_team(scene, rng, 2, 8);
  const double width = rng.uniform(1.1, 1.6) * kClearanceWidthM;
  const double depth = rng.uniform(min_depth_m, max_depth_m);
  const double x = rng.uniform(-0.2, 0.2);
  const double y = rng.uniform(-0.3, 0.3);
  constexpr double kWallM = 2.5;
  for (const double side : {-1.0, 1.0}) {
    const double inner = y + side * width / 2;
    const double outer = inner + side * kWallM;
    std::vector<Vec2> v =
        rectangle(x - depth / 2, std::min(inner, outer), x + depth / 2, std::max(inner, outer));
    (void)try_add(scene, {side < 0 ? "wall_south" : "wall_north", v, "", geometry::Polygon(v)},
                  kStartClearanceM, width - 1e-9);
  }
  scene.comment =
      fmt::format("opening {:.3f} m wide ({:.2f}x the clearance width {:.3f} m), {:.2f} m deep",
                  width, width / kClearanceWidthM, kClearanceWidthM, depth);
  scene.time_factor = 2.0;
}

void gaps(Scene& scene, Rng& rng) {
  wall_with_opening(scene, rng, 0.1, 0.2);
}

void corridors(Scene& scene, Rng& rng) {
  wall_with_opening(scene, rng, 0.4, 1.2);
}

// Robots on a circle, neighbours at least 0.25 m apart, each bound for the antipodal point; the
// formation centre is at the goal throughout, so the goal counts only with every robot at its slot.
void swaps(Scene& scene, Rng& rng) {
  const auto n = static_cast<int>(std::round(8.0 * std::pow(5.0, rng.uniform(0.0, 1.0))));
  const double radius = std::max(0.8, n * 0.25 / (2.0 * std::numbers::pi));
  const double phase = rng.uniform(0.0, 2.0 * std::numbers::pi);
  scene.goal = Vec2::Zero();
  scene.start_centre = Vec2::Zero();
  for (int i = 0; i < n; ++i) {
    const double t = phase + 2.0 * std::numbers::pi * i / n;
    const Vec2 start = radius * Vec2(std::cos(t), std::sin(t));
    scene.starts.push_back(start);
    scene.headings.push_back(0.0);
    scene.offsets.push_back(-start);
  }
  scene.goal_mode = "every_slot";
  const double travel_s = 2.0 * radius / (0.5 * kMaxSpeedMps);
  scene.time_factor = (travel_s + 40.0) / 40.0;
  scene.comment = fmt::format("{} robots swap across a circle of radius {:.2f} m", n, radius);
}

void traps(Scene& scene, Rng& rng) {
  small_team(scene, rng, 3, 6);
  const double half_width = rng.uniform(0.5, 0.9);
  const double depth = rng.uniform(0.5, 1.0);
  const double t = rng.uniform(0.1, 0.15);
  const double x0 = rng.uniform(-0.5, 0.0);
  const double y0 = scene.start_centre.y() + rng.uniform(-0.1, 0.1);
  const double x1 = x0 + depth;
  // Opening toward the team (−x), counter-clockwise.
  const std::vector<Vec2> u{{x0, y0 - half_width},         {x1, y0 - half_width},
                            {x1, y0 + half_width},         {x0, y0 + half_width},
                            {x0, y0 + half_width - t},     {x1 - t, y0 + half_width - t},
                            {x1 - t, y0 - half_width + t}, {x0, y0 - half_width + t}};
  (void)try_add(scene, {"trap", u, "", geometry::Polygon(u)}, kStartClearanceM, 0.0);
  scene.goal = Vec2(std::max(scene.goal.x(), x1 + 0.8 + formation_radius(scene)), y0);
  scene.comment = fmt::format("U trap {:.2f} m wide, {:.2f} m deep, opening toward the team",
                              2 * half_width, depth);
  scene.time_factor = 2.0;
}

void movers(Scene& scene, Rng& rng, double min_factor, double max_factor) {
  small_team(scene, rng, 3, 8);
  const Box box = field(scene, formation_radius(scene));
  add_statics(scene, rng, box, static_cast<int>(rng.uniform_int(1, 4)), 0.0);
  add_movers(scene, rng, box, static_cast<int>(rng.uniform_int(1, 4)), min_factor * kMaxSpeedMps,
             max_factor * kMaxSpeedMps);
}

void crowds(Scene& scene, Rng& rng) {
  // Log-uniform in [20, 100]: small crowds are common, the largest rare (they cost the most).
  const auto n = static_cast<int>(std::round(20.0 * std::pow(5.0, rng.uniform(0.0, 1.0))));
  grid_formation(scene, n, 0.3);
  place_team(scene, rng, formation_radius(scene) + 1.0);
  const Box box{-0.6, 0.6, -1.0, 1.0};
  add_statics(scene, rng, box, static_cast<int>(rng.uniform_int(1, 3)), 0.0);
  add_movers(scene, rng, box, static_cast<int>(rng.uniform_int(0, 2)), 0.25 * kMaxSpeedMps,
             kMaxSpeedMps);
  scene.communication_range_m = 1.0;
  scene.comment = fmt::format("{} robots", n);
}

void comm_faults(Scene& scene, Rng& rng) {
  blocks_and_slow_movers(scene, rng);
  scene.drop_probability = rng.uniform(0.0, 0.3);
  scene.delay_steps = static_cast<int>(rng.uniform_int(0, 3));
}

void sensor_faults(Scene& scene, Rng& rng) {
  blocks_and_slow_movers(scene, rng);
  scene.range_noise_m = rng.uniform(0.005, 0.03);
  scene.dropout_probability = rng.uniform(0.0, 0.2);
}

void unicycle(Scene& scene, Rng& rng) {
  scene.unicycle = true;
  blocks_and_slow_movers(scene, rng);
}

void tight_starts(Scene& scene, Rng& rng) {
  // Ring neighbours exactly d_min apart (a millimetre either way, never overlapping), and a block
  // with robot 0 exactly at the obstacle margin r + d_safe from its face.
  const auto n = static_cast<int>(rng.uniform_int(3, 6));
  ring_formation(scene, n, rng.uniform(0.25, 0.35));
  place_team(scene, rng, 1.6 + formation_radius(scene));
  const double start_radius = kRobotDistanceM / (2.0 * std::sin(std::numbers::pi / n));
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * std::numbers::pi * i / n;
    scene.starts[static_cast<std::size_t>(i)] =
        scene.start_centre + start_radius * Vec2(std::cos(t), std::sin(t)) +
        Vec2(rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3));
  }
  const Vec2 out = (scene.starts[0] - scene.start_centre).normalized();
  const Vec2 face = scene.starts[0] + (kRadiusM + kMarginM) * out;
  const Vec2 along(-out.y(), out.x());
  const double half = rng.uniform(0.1, 0.3);
  const double thick = rng.uniform(0.1, 0.3);
  const std::vector<Vec2> block{face - half * along, face - half * along + thick * out,
                                face + half * along + thick * out, face + half * along};
  const geometry::Polygon block_polygon(block);  // orients it
  scene.obstacles.push_back({"margin_block", block, "", block_polygon});
  add_statics(scene, rng, field(scene, formation_radius(scene)),
              static_cast<int>(rng.uniform_int(2, 5)), 0.3);
  scene.comment = "robots start d_min apart, robot 0 at the obstacle margin";
}

void dead_robot(Scene& scene, Rng& rng) {
  blocks_and_slow_movers(scene, rng);
  const auto robot =
      static_cast<int>(rng.uniform_int(0, static_cast<long>(scene.starts.size()) - 1));
  const double travel_s = (scene.goal - scene.start_centre).norm() / (0.5 * kMaxSpeedMps);
  scene.fault = std::pair{robot, std::round(rng.uniform(0.2, 0.6) * travel_s * 10.0) / 10.0};
}

std::string point_list(const std::vector<Vec2>& points) {
  std::string out;
  for (const Vec2& p : points) {
    out += fmt::format("{}[{:.4f}, {:.4f}]", out.empty() ? "" : ", ", p.x(), p.y());
  }
  return "[" + out + "]";
}

std::string to_yaml(const Scene& s, std::string_view class_name, std::uint64_t seed) {
  std::string y = fmt::format("# safeform campaign scene: class {}, seed {} (docs/campaign.md).\n",
                              class_name, seed);
  if (!s.comment.empty()) y += fmt::format("# {}\n", s.comment);
  const auto steps = static_cast<int>(std::ceil(run_time_s(s) / kDtS));
  y += fmt::format("name: {}_{}\ndt_s: {}\nsteps: {}\nseed: {}\nstop_at_goal: true\n", class_name,
                   seed, kDtS, steps, seed);
  y += fmt::format("goal_m: [{:.4f}, {:.4f}]\nsensing_range_m: 1.5\nperception: lidar\n",
                   s.goal.x(), s.goal.y());
  if (s.goal_mode != "centre") y += fmt::format("goal_mode: {}\n", s.goal_mode);
  y += fmt::format("lidar: {{range_noise_m: {:.4f}, dropout_probability: {:.4f}}}\n",
                   s.range_noise_m, s.dropout_probability);
  y += fmt::format("robots:\n  radius_m: {}\n  max_speed_mps: {}\n  dynamics: {}\n  starts: [",
                   kRadiusM, kMaxSpeedMps, s.unicycle ? "unicycle" : "single_integrator");
  for (std::size_t i = 0; i < s.starts.size(); ++i) {
    y += fmt::format("{}[{:.4f}, {:.4f}, {:.4f}]", i == 0 ? "" : ", ", s.starts[i].x(),
                     s.starts[i].y(), s.headings[i]);
  }
  y += "]\nformation:\n  offsets_m: " + point_list(s.offsets) + "\n  edges: [";
  for (std::size_t e = 0; e < s.edges.size(); ++e) {
    y += fmt::format("{}[{}, {}]", e == 0 ? "" : ", ", s.edges[e].first, s.edges[e].second);
  }
  y += fmt::format(
      "]\ncommunication:\n  range_m: {}\n  drop_probability: {:.4f}\n  delay_steps: {}\n",
      s.communication_range_m, s.drop_probability, s.delay_steps);
  if (s.fault) {
    y += fmt::format("faults:\n  - {{robot: {}, halt_at_s: {:.1f}}}\n", s.fault->first,
                     s.fault->second);
  }
  if (!s.obstacles.empty()) y += "obstacles:\n";
  for (const Obstacle& o : s.obstacles) {
    y += fmt::format("  - name: {}\n    vertices_m: {}\n", o.name, point_list(o.vertices));
    if (!o.motion.empty()) y += fmt::format("    motion: {}\n", o.motion);
  }
  // Unicycles steer a point ℓ ahead of the axle: d_min covers both bodies and both look-aheads.
  const double d_min =
      s.unicycle ? 2.0 * (kRadiusM + kProjectionDistanceM) + 0.01 : kRobotDistanceM;
  y += fmt::format(
      "controller: composed\ncontrollers:\n  composed:\n    robot_distance_m: {}\n"
      "    obstacle_margin_m: {}\n  distributed_cbf:\n    pair_distance_m: {}\n"
      "    obstacle_margin_m: {}\n",
      d_min, kMarginM, d_min, kMarginM);
  return y;
}

// Stream of a class's scene draws: the class's index keeps classes of one seed apart.
constexpr std::uint64_t kSceneStream = 0x7363656E65;

}  // namespace

std::span<const SceneClass> scene_classes() {
  return kClasses;
}

const SceneClass& scene_class(std::string_view name) {
  for (const SceneClass& c : kClasses) {
    if (c.name == name) return c;
  }
  std::vector<std::string_view> names;
  names.reserve(kClasses.size());
  for (const SceneClass& c : kClasses) names.push_back(c.name);
  throw Error(fmt::format("unknown scene class '{}' (known: {})", name, fmt::join(names, ", ")));
}

std::string scene_file_name(std::string_view class_name, std::uint64_t seed) {
  return fmt::format("{}_{}.yaml", class_name, seed);
}

std::string generate_scene(std::string_view class_name, std::uint64_t seed) {
  const SceneClass& chosen = scene_class(class_name);
  const auto index = static_cast<std::uint64_t>(&chosen - kClasses.data());
  Rng rng = Rng::derive(seed, kSceneStream + index);
  Scene scene;
  using Generator = std::function<void(Scene&, Rng&)>;
  const std::array<Generator, kClasses.size()> generators{
      clutter,
      gaps,
      traps,
      [](Scene& s, Rng& r) { movers(s, r, 0.25, 1.0); },
      [](Scene& s, Rng& r) { movers(s, r, 1.0, 2.0); },
      crowds,
      comm_faults,
      sensor_faults,
      unicycle,
      tight_starts,
      dead_robot,
      corridors,
      swaps,
  };
  generators[index](scene, rng);
  return to_yaml(scene, class_name, seed);
}

}  // namespace safeform::campaign
