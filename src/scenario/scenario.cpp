#include "safeform/scenario/scenario.hpp"

#include <fmt/format.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <span>

#include "safeform/core/error.hpp"
#include "safeform/core/text_file.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::scenario {
namespace {

// An obstacle closer to a point than asked, and how close.
struct NearObstacle {
  std::size_t index = 0;
  double distance_m = 0.0;  // signed distance at t = 0 [m]
};

// The first obstacle (static ones only, if asked) whose signed distance at t = 0 from `point_m` is
// below `distance_m`. An obstacle whose bounding box lies farther than that is not measured, so
// that checking every robot against every obstacle stays fast at the size limits.
std::optional<NearObstacle> first_obstacle_closer_than(
    const std::vector<sim::MovingObstacle>& obstacles, const Vec2& point_m, double distance_m,
    bool static_only) {
  for (std::size_t o = 0; o < obstacles.size(); ++o) {
    if (static_only && !obstacles[o].is_static()) continue;
    const geometry::Polygon& shape = obstacles[o].shape_at_start();
    const geometry::Aabb& box = shape.bounds();
    const Vec2 outside = (box.min_m - point_m).cwiseMax(point_m - box.max_m).cwiseMax(0.0);
    if (outside.maxCoeff() > std::max(distance_m, 0.0)) continue;  // sd ≥ box distance
    const double d = geometry::signed_distance(shape, point_m).distance_m;
    if (d < distance_m) return NearObstacle{o, d};
  }
  return std::nullopt;
}

/// The tracker's split tolerance is at least this multiple of the lidar's noise bound.
constexpr double kSplitToleranceOverNoise = 1.25;

// A YAML node with its dotted path, for messages that name the file, the line and the field.
class Field {
 public:
  Field(const YAML::Node& node, std::string path, std::string_view source, int line)
      : node_(node), path_(std::move(path)), source_(source), line_(line) {}

  [[noreturn]] void fail(std::string_view message) const {
    throw Error(fmt::format("{}: {}", location(), message));
  }

  /// "FILE:LINE: FIELD", as messages begin.
  [[nodiscard]] std::string location() const {
    return fmt::format("{}:{}: {}", source_, line_, path_.empty() ? "(top level)" : path_);
  }

  // A mapping whose keys must all be in `allowed`.
  void expect_map(std::initializer_list<std::string_view> allowed) const {
    expect_map(std::span<const std::string_view>(allowed.begin(), allowed.size()));
  }
  void expect_map(std::span<const std::string_view> allowed) const {
    if (!node_.IsMap()) fail("expected a mapping");
    std::vector<std::string> seen;
    for (const auto& entry : node_) {
      if (!entry.first.IsScalar()) {
        Field(entry.first, path_, source_, entry.first.Mark().line + 1)
            .fail("a key must be a plain name, not a list or a mapping");
      }
      const std::string key = entry.first.as<std::string>();
      if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
        Field(entry.first, join(key), source_, entry.first.Mark().line + 1)
            .fail("duplicate key (each key may appear once)");
      }
      seen.push_back(key);
      bool known = false;
      for (std::string_view a : allowed) known = known || key == a;
      if (!known) {
        Field(entry.first, join(key), source_, entry.first.Mark().line + 1)
            .fail(fmt::format("unknown key (allowed: {})", fmt::join(allowed, ", ")));
      }
    }
  }

  [[nodiscard]] std::optional<Field> find(std::string_view key) const {
    if (!node_.IsMap()) fail("expected a mapping");
    const YAML::Node child = node_[std::string(key)];
    if (!child.IsDefined() || child.IsNull()) return std::nullopt;
    return Field(child, join(key), source_, child.Mark().line + 1);
  }

  [[nodiscard]] Field get(std::string_view key) const {
    std::optional<Field> child = find(key);
    if (!child) fail(fmt::format("missing required key '{}'", key));
    return *child;
  }

  [[nodiscard]] std::vector<Field> items() const {
    if (!node_.IsSequence()) fail("expected a list");
    std::vector<Field> out;
    for (std::size_t i = 0; i < node_.size(); ++i) {
      out.emplace_back(node_[i], fmt::format("{}[{}]", path_, i), source_,
                       node_[i].Mark().line + 1);
    }
    return out;
  }

  [[nodiscard]] double number() const {
    double value = 0.0;
    if (!node_.IsScalar() || !YAML::convert<double>::decode(node_, value)) {
      fail("expected a number");
    }
    if (!std::isfinite(value)) fail("must be finite");
    return value;
  }

  [[nodiscard]] double positive() const {
    const double value = number();
    if (!(value > 0.0)) fail(fmt::format("must be > 0 (got {})", value));
    return value;
  }

  [[nodiscard]] double non_negative() const {
    const double value = number();
    if (!(value >= 0.0)) fail(fmt::format("must be >= 0 (got {})", value));
    return value;
  }

  [[nodiscard]] long long integer() const {
    long long value = 0;
    if (!node_.IsScalar() || !YAML::convert<long long>::decode(node_, value)) {
      fail(fmt::format("expected an integer in [{}, {}]", std::numeric_limits<long long>::min(),
                       std::numeric_limits<long long>::max()));
    }
    return value;
  }

  /// An integer in [lo, hi], checked before any conversion.
  [[nodiscard]] long long integer_in(long long lo, long long hi) const {
    const long long value = integer();
    if (value < lo || value > hi) fail(fmt::format("must be in [{}, {}] (got {})", lo, hi, value));
    return value;
  }

  [[nodiscard]] bool boolean() const {
    bool value = false;
    if (!node_.IsScalar() || !YAML::convert<bool>::decode(node_, value)) {
      fail("expected true or false");
    }
    return value;
  }

  [[nodiscard]] std::string text() const {
    if (!node_.IsScalar()) fail("expected a string");
    return node_.as<std::string>();
  }

  [[nodiscard]] Vec2 vec2() const {
    const std::vector<Field> xy = items();
    if (xy.size() != 2) fail("expected [x, y]");
    return {xy[0].coordinate(), xy[1].coordinate()};
  }

  /// A number within ±kMaxCoordinate (a position [m], a velocity [m/s] or a direction).
  [[nodiscard]] double coordinate() const {
    const double value = number();
    if (!(std::abs(value) <= kMaxCoordinate)) {
      fail(fmt::format("must be within ±{:g} (got {:g})", kMaxCoordinate, value));
    }
    return value;
  }

  [[nodiscard]] std::vector<Vec2> points() const {
    std::vector<Vec2> out;
    for (const Field& item : items()) out.push_back(item.vec2());
    return out;
  }

 private:
  [[nodiscard]] std::string join(std::string_view key) const {
    return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key);
  }

  YAML::Node node_;
  std::string path_;
  std::string_view source_;
  int line_;
};

void read_unicycle(const Field& f, sim::UnicycleParams& u) {
  f.expect_map(
      {"projection_distance_m", "wheel_radius_m", "axle_length_m", "max_wheel_speed_radps"});
  if (auto v = f.find("projection_distance_m")) u.projection_distance_m = v->positive();
  if (auto v = f.find("wheel_radius_m")) u.wheel_radius_m = v->positive();
  if (auto v = f.find("axle_length_m")) u.axle_length_m = v->positive();
  if (auto v = f.find("max_wheel_speed_radps")) u.max_wheel_speed_radps = v->positive();
}

// Polygon validation messages carry no location: add it. `total_vertices` counts the vertices of
// the scenario's polygons so far; both it and the polygon's own count are limited, which bounds
// the work of the edge-pair self-intersection test (YAML aliases can repeat one large polygon).
geometry::Polygon read_polygon(const Field& f, std::size_t& total_vertices) {
  const std::size_t count = f.items().size();
  if (count > kMaxPolygonVertices) {
    f.fail(fmt::format("{} vertices, more than the {} a polygon may have", count,
                       kMaxPolygonVertices));
  }
  total_vertices += count;
  if (total_vertices > kMaxScenarioVertices) {
    f.fail(fmt::format("the polygons so far have {} vertices, more than the {} a scenario may have",
                       total_vertices, kMaxScenarioVertices));
  }
  std::vector<Vec2> vertices = f.points();
  try {
    return geometry::Polygon(std::move(vertices));
  } catch (const Error& e) {
    f.fail(e.what());
  }
}

sim::Motion read_motion(const Field& f) {
  const std::string type = f.get("type").text();
  if (type == "fixed") {
    f.expect_map({"type"});
    return sim::Fixed{};
  }
  if (type == "constant_velocity") {
    f.expect_map({"type", "velocity_mps"});
    return sim::ConstantVelocity{f.get("velocity_mps").vec2()};
  }
  if (type == "waypoints") {
    f.expect_map({"type", "waypoints_m", "speed_mps"});
    const Field waypoints = f.get("waypoints_m");
    if (waypoints.items().size() > kMaxPolygonVertices) {
      waypoints.fail(
          fmt::format("more than the {} waypoints a loop may have", kMaxPolygonVertices));
    }
    return sim::WaypointLoop{waypoints.points(), f.get("speed_mps").positive()};
  }
  if (type == "oscillation") {
    f.expect_map({"type", "axis", "amplitude_m", "period_s", "phase_rad"});
    sim::Oscillation o;
    o.axis = f.get("axis").vec2();
    o.amplitude_m = f.get("amplitude_m").non_negative();
    o.period_s = f.get("period_s").positive();
    if (auto v = f.find("phase_rad")) o.phase_rad = v->number();
    return o;
  }
  f.get("type").fail(fmt::format(
      "unknown motion type '{}' (allowed: fixed, constant_velocity, waypoints, oscillation)",
      type));
}

bool is_file_name(std::string_view name) {
  if (name.empty() || name.size() > kMaxNameLength || name.front() == '.') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

// A controller's parameter block: the keys are the fields its visit() lists; validate() checks
// the values.
template <class Params>
void read_params(const Field& f, Params& params) {
  std::vector<std::string_view> names;
  params.visit([&](std::string_view name, auto& /*field*/) { names.push_back(name); });
  f.expect_map(names);
  params.visit([&](std::string_view name, auto& field) {
    if (auto v = f.find(name)) {
      if constexpr (std::is_same_v<std::decay_t<decltype(field)>, int>) {
        const long long value = v->integer();
        if (value < std::numeric_limits<int>::min() || value > std::numeric_limits<int>::max()) {
          v->fail("out of range");
        }
        field = static_cast<int>(value);
      } else if constexpr (std::is_same_v<std::decay_t<decltype(field)>, bool>) {
        field = v->boolean();
      } else if constexpr (std::is_same_v<std::decay_t<decltype(field)>, std::string>) {
        field = v->text();
      } else {
        field = v->number();
      }
    }
  });
  try {
    params.validate();
  } catch (const Error& e) {
    f.fail(e.what());
  }
}

}  // namespace

Scenario parse_scenario(std::string_view yaml_text, std::string_view source) {
  require_no_nul(yaml_text, source);
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
  } catch (const YAML::DeepRecursion& e) {
    throw Error(fmt::format("{}:{}: YAML nested {} levels deep, deeper than the YAML reader goes",
                            source, e.mark.line + 1, e.depth()));
  } catch (const YAML::Exception& e) {
    throw Error(fmt::format("{}:{}: YAML syntax error: {}", source, e.mark.line + 1, e.msg));
  }
  const Field top(root, "", source, 1);
  top.expect_map({"name",
                  "dt_s",
                  "steps",
                  "seed",
                  "stop_at_goal",
                  "settle_s",
                  "goal_tolerance_m",
                  "goal_m",
                  "robots",
                  "formation",
                  "obstacles",
                  "sensing_range_m",
                  "perception",
                  "lidar",
                  "communication",
                  "faults",
                  "contact",
                  "controller",
                  "controllers",
                  "goal_mode",
                  "progress_m",
                  "no_progress_s",
                  "map"});
  Scenario s;
  sim::SimulationSpec& sim = s.simulation;
  const Field name = top.get("name");
  sim.name = name.text();
  if (!is_file_name(sim.name)) {
    name.fail(fmt::format(
        "must be a plain file name (it names the output folder): 1 to {} of the characters "
        "A-Z a-z 0-9 . _ -, not starting with '.'",
        kMaxNameLength));
  }
  sim.dt_s = top.get("dt_s").positive();
  const Field steps = top.get("steps");
  sim.steps = static_cast<int>(steps.integer_in(1, kMaxSteps));
  if (auto v = top.find("seed")) {
    sim.seed = static_cast<std::uint64_t>(v->integer_in(0, std::numeric_limits<long long>::max()));
  }
  if (auto v = top.find("stop_at_goal")) sim.stop_at_goal = v->boolean();
  if (auto v = top.find("settle_s")) sim.settle_s = v->non_negative();
  if (auto v = top.find("goal_tolerance_m")) sim.goal_tolerance_m = v->positive();
  if (auto v = top.find("goal_mode")) {
    const std::string mode = v->text();
    const std::optional<sim::GoalMode> goal_mode = sim::parse_goal_mode(mode);
    if (!goal_mode) {
      v->fail(fmt::format("unknown goal mode '{}' (allowed: centre, every_slot)", mode));
    }
    sim.goal_mode = *goal_mode;
  }
  if (auto v = top.find("progress_m")) sim.progress_m = v->positive();
  if (auto v = top.find("no_progress_s")) sim.no_progress_s = v->positive();
  sim.team.goal_m = top.get("goal_m").vec2();
  if (auto v = top.find("sensing_range_m")) sim.sensing_range_m = v->positive();
  if (auto v = top.find("perception")) {
    const std::string mode = v->text();
    const std::optional<sim::Perception> perception = sim::parse_perception(mode);
    if (!perception) v->fail(fmt::format("unknown perception '{}' (allowed: oracle, lidar)", mode));
    sim.perception = *perception;
  }
  if (auto v = top.find("contact")) {
    const std::string model = v->text();
    const std::optional<sim::ContactModel> contact = sim::parse_contact_model(model);
    if (!contact) v->fail(fmt::format("unknown contact model '{}' (allowed: block, pass)", model));
    sim.contact = *contact;
  }
  if (auto v = top.find("lidar")) read_params(*v, sim.lidar);
  // The estimator's split tolerance must clear the sensor's noise bound: a noisier lidar than the
  // default raises it to 1.25× the bound (docs/scenario-format.md).
  perception::ClusterParams& clusters = sim.tracker.clusters;
  clusters.split_tolerance_m =
      std::max(clusters.split_tolerance_m,
               kSplitToleranceOverNoise * clusters.noise_sigmas * sim.lidar.range_noise_m);

  const Field robots = top.get("robots");
  robots.expect_map({"radius_m", "max_speed_mps", "dynamics", "unicycle", "starts"});
  sim.team.robot_radius_m = robots.get("radius_m").positive();
  sim.team.max_speed_mps = robots.get("max_speed_mps").positive();
  if (auto v = robots.find("dynamics")) {
    const std::string d = v->text();
    if (d == "single_integrator") {
      sim.dynamics = sim::Dynamics::SingleIntegrator;
    } else if (d == "unicycle") {
      sim.dynamics = sim::Dynamics::Unicycle;
    } else {
      v->fail(fmt::format("unknown dynamics '{}' (allowed: single_integrator, unicycle)", d));
    }
  }
  if (auto v = robots.find("unicycle")) read_unicycle(*v, sim.unicycle);
  const std::vector<Field> starts = robots.get("starts").items();
  if (starts.size() > kMaxRobots) {
    robots.get("starts").fail(
        fmt::format("{} robots, more than the {} a scenario may have", starts.size(), kMaxRobots));
  }
  for (const Field& start : starts) {
    const std::vector<Field> pose = start.items();
    if (pose.size() != 2 && pose.size() != 3) start.fail("expected [x, y] or [x, y, heading_rad]");
    sim.starts.push_back(Pose2{.position_m = Vec2(pose[0].coordinate(), pose[1].coordinate()),
                               .heading_rad = pose.size() == 3 ? pose[2].coordinate() : 0.0});
  }
  if (sim.starts.empty()) robots.get("starts").fail("at least one robot is needed");
  if (const std::optional<std::string> problem = recording_problem(sim.starts.size(), sim.steps)) {
    steps.fail(*problem);
  }

  const Field formation = top.get("formation");
  formation.expect_map({"offsets_m", "edges"});
  const Field offsets = formation.get("offsets_m");
  sim.team.formation_offsets_m = offsets.points();
  if (sim.team.formation_offsets_m.size() != sim.starts.size()) {
    offsets.fail(fmt::format("{} offsets for {} robots", sim.team.formation_offsets_m.size(),
                             sim.starts.size()));
  }
  // Two slots closer than a robot's diameter cannot both be held.
  const std::vector<Vec2>& slots = sim.team.formation_offsets_m;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if ((slots[i] - slots[j]).norm() < 2.0 * sim.team.robot_radius_m) {
        offsets.items()[i].fail(fmt::format(
            "robot {}'s slot is {:.3f} m from robot {}'s: closer than a robot's diameter {} m, "
            "so the formation cannot be held",
            i, (slots[i] - slots[j]).norm(), j, 2.0 * sim.team.robot_radius_m));
      }
    }
  }
  if (auto edges = formation.find("edges")) {
    const std::vector<Field> edge_fields = edges->items();
    if (edge_fields.size() > kMaxFormationEdges) {
      edges->fail(fmt::format("{} edges, more than the {} a formation may have", edge_fields.size(),
                              kMaxFormationEdges));
    }
    for (const Field& edge : edge_fields) {
      const std::vector<Field> ends = edge.items();
      if (ends.size() != 2) edge.fail("expected [i, j]");
      const long long a = ends[0].integer();
      const long long b = ends[1].integer();
      const auto n = static_cast<long long>(sim.starts.size());
      if (a < 0 || a >= n || b < 0 || b >= n) {
        edge.fail(fmt::format("edge [{}, {}] names a robot outside 0..{}", a, b, n - 1));
      }
      if (a == b) edge.fail("an edge must join two different robots");
      sim.team.formation_edges.emplace_back(static_cast<int>(a), static_cast<int>(b));
    }
  }

  if (auto comm = top.find("communication")) {
    comm->expect_map({"range_m", "delay_steps", "drop_probability", "beacons"});
    if (auto v = comm->find("beacons")) sim.network.beacons = v->boolean();
    if (auto v = comm->find("range_m")) {
      sim.team.communication_range_m = v->positive();
    }
    if (auto v = comm->find("delay_steps")) {
      sim.network.delay_steps = static_cast<int>(v->integer_in(0, kMaxSteps));
    }
    if (auto v = comm->find("drop_probability")) {
      const double p = v->number();
      if (p < 0.0 || p > 1.0) v->fail("must be in [0, 1]");
      sim.network.drop_probability = p;
    }
  }

  std::size_t total_vertices = 0;
  if (auto obstacles = top.find("obstacles")) {
    for (const Field& o : obstacles->items()) {
      o.expect_map({"name", "vertices_m", "motion"});
      geometry::Polygon shape = read_polygon(o.get("vertices_m"), total_vertices);
      sim::Motion motion = sim::Fixed{};
      if (auto m = o.find("motion")) motion = read_motion(*m);
      try {
        sim.obstacles.emplace_back(std::move(shape), std::move(motion));
      } catch (const Error& e) {
        o.get("motion").fail(e.what());
      }
    }
  }

  if (auto map = top.find("map")) {
    for (const Field& o : map->items()) {
      o.expect_map({"name", "vertices_m"});
      sim.team.prior_map.push_back(read_polygon(o.get("vertices_m"), total_vertices));
    }
  }

  if (auto faults = top.find("faults")) {
    std::vector<bool> faulty(sim.starts.size(), false);
    for (const Field& f : faults->items()) {
      f.expect_map({"robot", "halt_at_s"});
      const Field robot = f.get("robot");
      const long long index = robot.integer();
      if (index < 0 || index >= static_cast<long long>(sim.starts.size())) {
        robot.fail(fmt::format("robot {} is not in 0..{}", index, sim.starts.size() - 1));
      }
      if (faulty[static_cast<std::size_t>(index)]) robot.fail("this robot already has a fault");
      faulty[static_cast<std::size_t>(index)] = true;
      sim.faults.push_back({static_cast<int>(index), f.get("halt_at_s").non_negative()});
    }
  }

  if (auto v = top.find("controller")) {
    s.controller = v->text();
    const std::vector<std::string> names = control::controller_names();
    if (std::find(names.begin(), names.end(), s.controller) == names.end()) {
      v->fail(
          fmt::format("unknown controller '{}' (valid: {})", s.controller, fmt::join(names, ", ")));
    }
  }
  s.controllers.distributed_mpc.step_s = sim.dt_s;  // its prediction step is dt unless set
  if (auto blocks = top.find("controllers")) {
    blocks->expect_map({"composed", "distributed_cbf", "distributed_mpc", "rigid_elastic"});
    if (auto b = blocks->find("composed")) {
      read_params(*b, s.controllers.composed);
      // A relative tree file is relative to the scenario file.
      std::string& tree = s.controllers.composed.tree_file;
      s.controller_locations["composed"] =
          tree.empty() ? b->location() : b->get("tree_file").location();
      if (!tree.empty() && std::filesystem::path(tree).is_relative()) {
        tree = (std::filesystem::path(source).parent_path() / tree).lexically_normal().string();
      }
    }
    if (auto b = blocks->find("distributed_cbf")) {
      read_params(*b, s.controllers.distributed_cbf);
      s.controller_locations["distributed_cbf"] = b->location();
    }
    if (auto b = blocks->find("rigid_elastic")) {
      read_params(*b, s.controllers.rigid_elastic);
      s.controller_locations["rigid_elastic"] = b->location();
    }
    if (auto b = blocks->find("distributed_mpc")) {
      read_params(*b, s.controllers.distributed_mpc);
      s.controller_locations["distributed_mpc"] = b->location();
    }
  }

  // A unicycle's controlled point is ℓ ahead of its axle: two points d apart keep bodies only
  // d − 2ℓ apart, so composed's d_min must cover both footprints and both look-aheads.
  if (sim.dynamics == sim::Dynamics::Unicycle) {
    const double needed = 2.0 * (sim.team.robot_radius_m + sim.unicycle.projection_distance_m);
    if (s.controllers.composed.robot_distance_m < needed) {
      const std::optional<Field> block = top.find("controllers");
      const std::optional<Field> composed = block ? block->find("composed") : std::nullopt;
      const std::optional<Field> key = composed ? composed->find("robot_distance_m") : std::nullopt;
      (key ? *key : robots.get("dynamics"))
          .fail(fmt::format("composed's robot_distance_m ({} m) must be at least 2(radius + "
                            "projection_distance_m) = {} m with unicycles: the controlled points "
                            "are {} m ahead of the axles, and closer points let the bodies touch",
                            s.controllers.composed.robot_distance_m, needed,
                            sim.unicycle.projection_distance_m));
    }
  }
  if (const std::optional<StartProblem> problem = find_start_problem(sim)) {
    robots.get("starts").items()[static_cast<std::size_t>(problem->robot)].fail(problem->message);
  }
  // Where each robot must be when the formation is at the goal; none may lie inside a static
  // obstacle, where no run could reach it.
  for (std::size_t i = 0; i < slots.size(); ++i) {
    const Vec2 place = sim.team.goal_m + slots[i];
    if (const auto inside = first_obstacle_closer_than(sim.obstacles, place, 0.0, true)) {
      top.get("goal_m").fail(fmt::format(
          "robot {}'s place at the goal, ({:.3f}, {:.3f}), lies inside static obstacle {}", i,
          place.x(), place.y(), inside->index));
    }
  }
  try {
    sim.validate();
  } catch (const Error& e) {
    top.fail(e.what());
  }
  return s;
}

std::optional<std::string> recording_problem(std::size_t robots, long long steps) {
  const long long robot_steps = static_cast<long long>(robots) * (steps + 1);
  if (robot_steps <= kMaxRobotSteps) return std::nullopt;
  return fmt::format(
      "{} robots × {} steps record {} robot-steps, more than the {} a run may record "
      "(docs/scenario-format.md#limits)",
      robots, steps + 1, robot_steps, kMaxRobotSteps);
}

std::optional<StartProblem> find_start_problem(const sim::SimulationSpec& spec) {
  const double r = spec.team.robot_radius_m;
  for (std::size_t i = 0; i < spec.starts.size(); ++i) {
    const Vec2& p = spec.starts[i].position_m;
    if (!p.allFinite()) {
      return StartProblem{static_cast<int>(i), fmt::format("robot {} starts at a non-finite "
                                                           "position",
                                                           i)};
    }
    if (const auto near = first_obstacle_closer_than(spec.obstacles, p, r, false)) {
      return StartProblem{static_cast<int>(i),
                          fmt::format("robot {} starts {:.3f} m from obstacle {}, closer than "
                                      "its radius {} m (inside or touching it)",
                                      i, near->distance_m, near->index, r)};
    }
    for (std::size_t j = 0; j < i; ++j) {
      const double d = (p - spec.starts[j].position_m).norm();
      if (d < 2 * r) {
        return StartProblem{static_cast<int>(i),
                            fmt::format("robot {} starts {:.3f} m from robot {}: the footprints "
                                        "(radius {} m) overlap",
                                        i, d, j, r)};
      }
    }
  }
  return std::nullopt;
}

namespace {

// Builds robot `robot`'s controller `name`; a build error (a bad tree) is prefixed with the
// scenario line that configured the controller.
std::unique_ptr<control::Controller> build_controller_at_its_line(const Scenario& scenario,
                                                                  const std::string& name,
                                                                  int robot) {
  try {
    return control::make_controller(name, robot, scenario.simulation.team, scenario.controllers);
  } catch (const Error& e) {
    const auto location = scenario.controller_locations.find(name);
    if (location == scenario.controller_locations.end()) throw;
    throw Error(fmt::format("{}: {}", location->second, e.what()));
  }
}

std::string controller_name(const Scenario& scenario, std::string_view override_name) {
  return std::string(override_name.empty() ? scenario.controller : override_name);
}

}  // namespace

sim::Perception perception_named(std::string_view name, std::string_view option) {
  const std::optional<sim::Perception> perception = sim::parse_perception(name);
  if (!perception) {
    throw Error(fmt::format("{}: unknown mode '{}' (allowed: oracle, lidar)", option, name));
  }
  return *perception;
}

void apply_overrides(Scenario& scenario, const RunOverrides& overrides,
                     std::string_view option_prefix) {
  sim::SimulationSpec& sim = scenario.simulation;
  if (overrides.controller) scenario.controller = *overrides.controller;
  if (overrides.steps) {
    const long long steps = *overrides.steps;
    if (steps <= 0 || steps > kMaxSteps) {
      throw Error(
          fmt::format("{}steps must be in [1, {}] (got {})", option_prefix, kMaxSteps, steps));
    }
    if (const std::optional<std::string> problem = recording_problem(sim.starts.size(), steps)) {
      throw Error(fmt::format("{}steps {}: {}", option_prefix, steps, *problem));
    }
    sim.steps = static_cast<int>(steps);
  }
  if (overrides.seed) {
    if (*overrides.seed < 0) {
      throw Error(fmt::format("{}seed must be >= 0 (got {})", option_prefix, *overrides.seed));
    }
    sim.seed = static_cast<std::uint64_t>(*overrides.seed);
  }
  if (overrides.perception) {
    sim.perception =
        perception_named(*overrides.perception, fmt::format("{}perception", option_prefix));
  }
  if (overrides.threads) {
    if (*overrides.threads < 0 || *overrides.threads > kMaxThreads) {
      throw Error(fmt::format("{}threads must be in [0, {}] (got {})", option_prefix, kMaxThreads,
                              *overrides.threads));
    }
    sim.threads = static_cast<int>(*overrides.threads);
  }
}

sim::ControllerFactory controller_factory(const Scenario& scenario,
                                          std::string_view override_name) {
  const std::string name = controller_name(scenario, override_name);
  // Build one controller now so that an unknown name or a bad tree fails before the run starts,
  // at the scenario's line.
  (void)build_controller_at_its_line(scenario, name, 0);
  return [name, config = scenario.controllers](int robot, const control::TeamSpec& team) {
    return control::make_controller(name, robot, team, config);
  };
}

void check_runnable(const Scenario& scenario, std::string_view override_name) {
  scenario.simulation.validate();
  const std::string name = controller_name(scenario, override_name);
  for (int robot = 0; robot < scenario.simulation.team.size(); ++robot) {
    (void)build_controller_at_its_line(scenario, name, robot);
  }
}

Scenario load_scenario(const std::filesystem::path& file) {
  return parse_scenario(read_text_file(file), file.string());
}

}  // namespace safeform::scenario
