#include "safeform/sim/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <span>

#include "safeform/control/controller.hpp"
#include "safeform/core/error.hpp"
#include "safeform/core/parallel.hpp"
#include "safeform/geometry/neighbor_grid.hpp"
#include "safeform/geometry/signed_distance.hpp"
#include "safeform/planning/grid_search.hpp"

namespace safeform::sim {

std::string_view to_string(Perception perception) {
  return perception == Perception::Lidar ? "lidar" : "oracle";
}

std::optional<Perception> parse_perception(std::string_view name) {
  if (name == "oracle") return Perception::Oracle;
  if (name == "lidar") return Perception::Lidar;
  return std::nullopt;
}

std::string_view to_string(ContactModel contact) {
  return contact == ContactModel::Pass ? "pass" : "block";
}

std::optional<ContactModel> parse_contact_model(std::string_view name) {
  if (name == "block") return ContactModel::Block;
  if (name == "pass") return ContactModel::Pass;
  return std::nullopt;
}

void SimulationSpec::validate() const {
  const auto fail = [&](std::string_view what) {
    throw Error(fmt::format("simulation '{}': {}", name, what));
  };
  if (!(dt_s > 0.0)) fail("dt_s must be > 0");
  if (steps <= 0) fail("steps must be > 0");
  if (starts.empty()) fail("there must be at least one robot");
  if (static_cast<int>(starts.size()) != team.size()) {
    fail(fmt::format("{} start poses but {} formation offsets", starts.size(), team.size()));
  }
  if (!(team.robot_radius_m > 0.0)) fail("robot radius must be > 0");
  if (!(team.max_speed_mps > 0.0)) fail("max speed must be > 0");
  if (!(sensing_range_m > 0.0)) fail("sensing_range_m must be > 0");
  try {
    lidar.validate();  // every robot scans, in both modes
    if (perception == Perception::Lidar) tracker.validate();
  } catch (const Error& e) {
    fail(e.what());
  }
  if (trace_robot < -1 || trace_robot >= team.size()) {
    fail(fmt::format("trace_robot {} is not a robot of the team (0..{})", trace_robot,
                     team.size() - 1));
  }
  if (!(goal_tolerance_m > 0.0)) fail("goal_tolerance_m must be > 0");
  if (!(deadlock_duration_s > 0.0)) fail("deadlock_duration_s must be > 0");
  if (!(progress_m > 0.0) || !std::isfinite(progress_m)) fail("progress_m must be finite and > 0");
  if (!(no_progress_s > 0.0)) fail("no_progress_s must be > 0");
  if (!(settle_s >= 0.0) || !std::isfinite(settle_s)) fail("settle_s must be finite and >= 0");
  if (threads < 0) fail(fmt::format("threads must be >= 0 (got {})", threads));
  network.validate();
  std::vector<bool> faulty(static_cast<std::size_t>(std::max(0, team.size())), false);
  for (const RobotFault& fault : faults) {
    if (fault.robot < 0 || fault.robot >= team.size()) {
      fail(fmt::format("fault names robot {}, not a robot of the team (0..{})", fault.robot,
                       team.size() - 1));
    }
    if (!(fault.halt_at_s >= 0.0) || !std::isfinite(fault.halt_at_s)) {
      fail("a fault's halt_at_s must be a finite time >= 0");
    }
    if (faulty[static_cast<std::size_t>(fault.robot)]) {
      fail(fmt::format("robot {} has two faults", fault.robot));
    }
    faulty[static_cast<std::size_t>(fault.robot)] = true;
  }
}

std::string_view to_string(StopReason reason) {
  switch (reason) {
    case StopReason::StepLimit: return "step_limit";
    case StopReason::GoalReached: return "goal_reached";
    case StopReason::Deadlock: return "deadlock";
    case StopReason::NoProgress: return "no_progress";
  }
  return "unknown";
}

std::string_view to_string(GoalMode mode) {
  switch (mode) {
    case GoalMode::Centre: return "centre";
    case GoalMode::EverySlot: return "every_slot";
  }
  return "unknown";
}

std::optional<GoalMode> parse_goal_mode(std::string_view name) {
  if (name == "centre") return GoalMode::Centre;
  if (name == "every_slot") return GoalMode::EverySlot;
  return std::nullopt;
}

namespace {

/// Relative excess over v_max below which a command is applied as it is (round-off).
constexpr double kSpeedRoundOff = 1e-9;

/// A message's fixed part: sender (4 bytes), stamp, position and velocity (8 each per number),
/// the escaping and yielding flags (1 each) and the escape clearance (8).
constexpr std::size_t kMessageHeaderBytes = 4 + 8 + 16 + 16 + 2 + 8;

// An obstacle estimate's fields, the polygon by reference.
struct EstimateView {
  const geometry::Polygon& polygon;
  Vec2 velocity_mps;
  Vec2 acceleration_mps2;
  double margin_m;
  double confidence;
};

// Ground-truth errors of one lidar estimate against what the beams can hit (the obstacles and the
// other robots' discs): how far its outline reaches outside all of them, and, for a moving
// estimate, its velocity error against the nearest of them. Raises the two maxima in place.
void score_estimate(const perception::EstimatedObstacle& e,
                    const std::vector<geometry::Polygon>& shapes,
                    const std::vector<Vec2>& velocities, const std::vector<geometry::Disc>& robots,
                    const std::vector<Vec2>& robot_velocities, double& max_outline_error_m,
                    double& max_velocity_error_mps) {
  // The distance from p to the nearest of them and that one's velocity; the first of equals. It
  // stops early, with an upper bound of the distance, once that bound is at most `enough`.
  const auto nearest = [&](const Vec2& p, double enough) {
    double best = std::numeric_limits<double>::infinity();
    Vec2 velocity = Vec2::Zero();
    for (std::size_t o = 0; o < shapes.size() && best > enough; ++o) {
      // A shape is nowhere nearer than its bounding box (when p is outside the box).
      if (const double box = shapes[o].bounds().distance_m(p);
          box > 0.0 && box - geometry::Aabb::kRoundOffM >= best) {
        continue;
      }
      const double d = geometry::signed_distance(shapes[o], p).distance_m;
      if (d < best) {
        best = d;
        velocity = velocities[o];
      }
    }
    for (std::size_t r = 0; r < robots.size() && best > enough; ++r) {
      const double d = (p - robots[r].center_m).norm() - robots[r].radius_m;
      if (d < best) {
        best = d;
        velocity = robot_velocities[r];
      }
    }
    return std::pair{best, velocity};
  };
  Vec2 centre = Vec2::Zero();
  for (const Vec2& v : e.polygon.vertices()) {
    // A vertex within max_outline_error_m of something cannot raise it: no need for its nearest.
    max_outline_error_m = std::max(max_outline_error_m, nearest(v, max_outline_error_m).first);
    centre += v / static_cast<double>(e.polygon.size());
  }
  if (e.velocity_mps == Vec2::Zero()) return;
  const double unbounded = -std::numeric_limits<double>::infinity();
  max_velocity_error_mps =
      std::max(max_velocity_error_mps, (e.velocity_mps - nearest(centre, unbounded).second).norm());
}

// Sets estimate k of `out` to what `source` refers to, reusing the polygon buffers of the one
// there from the last step (k ≤ out.size()).
void put_estimate(std::vector<control::ObstacleEstimate>& out, std::size_t k,
                  const EstimateView& source) {
  if (k == out.size()) {
    out.push_back({source.polygon, source.velocity_mps, source.acceleration_mps2, source.margin_m,
                   source.confidence});
    return;
  }
  control::ObstacleEstimate& e = out[k];
  e.polygon = source.polygon;
  e.velocity_mps = source.velocity_mps;
  e.acceleration_mps2 = source.acceleration_mps2;
  e.margin_m = source.margin_m;
  e.confidence = source.confidence;
}

/// One worker thread's buffers for the sense-and-control stage, and the estimate errors it saw.
struct SenseScratch {
  std::vector<std::size_t> near;  // indices of robots near the one at hand
  perception::Scan scan;
  std::vector<geometry::Disc> other_robots;
  std::vector<Vec2> other_velocities;
  std::vector<geometry::Disc> teammates;
  double max_outline_error_m = 0.0;
  double max_velocity_error_mps = 0.0;
};

/// What ContactModel::Block did to one robot on one step.
struct Blocked {
  bool by_static = false;
  bool by_mover = false;
  bool by_robot = false;
  double depth_m = 0.0;  // how deep it would have gone, deepest of those [m]
};

// What block_contacts keeps between steps, so that it does not allocate.
struct ContactScratch {
  std::vector<Vec2> positions;
  geometry::NeighborGrid grid;
  std::vector<std::size_t> near;
};

// ContactModel::Block on the state just reached at t_next: movers push robots out of them, then
// static obstacles push robots back to their surface, then overlapping teammates are separated
// along the line between them (halves each; a halted robot does not give way). One pass each: a
// robot squeezed between two of them is left in contact (and the metrics count it).
void block_contacts(const SimulationSpec& spec, std::span<const geometry::Polygon> shapes_next,
                    std::span<const std::uint8_t> halted, std::vector<Pose2>& poses,
                    std::vector<Blocked>& blocked, ContactScratch& scratch) {
  const double radius = spec.team.robot_radius_m;
  blocked.assign(poses.size(), Blocked{});
  const auto push_out = [&](const geometry::Polygon& shape, bool moving) {
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (shape.bounds().distance_m(poses[i].position_m) > radius + geometry::Aabb::kRoundOffM) {
        continue;
      }
      const geometry::SignedDistance d = geometry::signed_distance(shape, poses[i].position_m);
      const double depth = radius - d.distance_m;
      if (!(depth > 0.0)) continue;
      poses[i].position_m += depth * d.gradient;
      (moving ? blocked[i].by_mover : blocked[i].by_static) = true;
      blocked[i].depth_m = std::max(blocked[i].depth_m, depth);
    }
  };
  for (std::size_t k = 0; k < spec.obstacles.size(); ++k) {
    if (!spec.obstacles[k].is_static()) push_out(shapes_next[k], true);
  }
  for (const MovingObstacle& o : spec.obstacles) {
    if (o.is_static()) push_out(o.shape_at_start(), false);
  }
  // The pass below reads each pair in index order and moves robots as it goes, so that a
  // separation may start an overlap later in the pass: it runs over all pairs, and only when some
  // pair overlaps to begin with (found on a grid; rarely).
  std::vector<Vec2>& positions = scratch.positions;
  positions.resize(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) positions[i] = poses[i].position_m;
  geometry::NeighborGrid& grid = scratch.grid;
  grid.build(positions, 2.0 * radius);
  std::vector<std::size_t>& near = scratch.near;
  bool any_overlap = false;
  for (std::size_t i = 0; i < poses.size() && !any_overlap; ++i) {
    grid.within(positions[i], 2.0 * radius, near);
    any_overlap = std::any_of(near.begin(), near.end(), [&](std::size_t j) {
      return j != i && (positions[i] - positions[j]).norm() < 2.0 * radius;
    });
  }
  if (!any_overlap) return;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    for (std::size_t j = i + 1; j < poses.size(); ++j) {
      const Vec2 between = poses[i].position_m - poses[j].position_m;
      const double distance = between.norm();
      const double depth = 2.0 * radius - distance;
      if (!(depth > 0.0)) continue;
      const bool i_moves = halted[i] == 0;
      const bool j_moves = halted[j] == 0;
      if (!i_moves && !j_moves) continue;
      const Vec2 away = distance > 0.0 ? Vec2(between / distance) : Vec2::UnitX();
      const double share_i = i_moves && j_moves ? 0.5 : i_moves ? 1.0 : 0.0;
      poses[i].position_m += share_i * depth * away;
      poses[j].position_m -= (1.0 - share_i) * depth * away;
      for (const std::size_t k : {i, j}) {
        blocked[k].by_robot = true;
        blocked[k].depth_m = std::max(blocked[k].depth_m, depth);
      }
    }
  }
}

// What the goal test of goal mode `mode` compares with goal_tolerance_m, on the controlled points
// point(0) … point(n − 1) of the robots still running (halted(i) false): centre, the distance of
// their mean from the mean of their slot goals; every_slot, the largest distance of one from its
// slot goal. A robot a fault has halted cannot reach its slot, and the others' goal does not wait
// for it. +∞ when every robot has halted.
template <class Point, class Halted>
double distance_to_goal(const SimulationSpec& spec, GoalMode mode, const Point& point,
                        const Halted& halted) {
  const int n = spec.team.size();
  int running = 0;
  Vec2 offset = Vec2::Zero();
  double farthest_m = 0.0;
  for (int i = 0; i < n; ++i) {
    if (halted(i)) continue;
    const Vec2 from_slot = point(i) - spec.team.slot_goal(i);
    farthest_m = std::max(farthest_m, from_slot.norm());
    offset += from_slot;
    ++running;
  }
  if (running == 0) return std::numeric_limits<double>::infinity();
  if (mode == GoalMode::EverySlot) return farthest_m;
  // The formation's centre at its goal is the mean of the slot goals: goal_m itself where the
  // offsets are centred, and where the robots' mean goes in formation where they are not.
  return (offset / static_cast<double>(running)).norm();
}

// The goal test of goal mode `mode` (distance_to_goal within goal_tolerance_m).
template <class Point, class Halted>
bool reaches_goal(const SimulationSpec& spec, GoalMode mode, const Point& point,
                  const Halted& halted) {
  return distance_to_goal(spec, mode, point, halted) <= spec.goal_tolerance_m;
}

// The no-progress measure: over running robots, the path length from each robot to its slot
// goal round the static obstacles (a point robot's 8-connected grid path), or the straight-line
// distance where the grid has no path or there is no static obstacle. Its mean with goal mode
// centre; its sum with every_slot, where the goal waits for the last robot, so that one
// straggler's progress counts in full however large the team.
class ProgressMeasure {
 public:
  // The robots' distance fields are built on `pool`.
  ProgressMeasure(const SimulationSpec& spec, WorkerPool& pool)
      : team_(spec.team), summed_(spec.goal_mode == GoalMode::EverySlot) {
    std::vector<Vec2> points;
    for (const Pose2& start : spec.starts) points.push_back(start.position_m);
    for (int i = 0; i < team_.size(); ++i) points.push_back(team_.slot_goal(i));
    bool any_static = false;
    for (const MovingObstacle& o : spec.obstacles) {
      if (!o.is_static()) continue;
      any_static = true;
      for (const Vec2& v : o.shape_at_start().vertices()) points.push_back(v);
    }
    if (!any_static) return;
    geometry::Aabb box = geometry::Aabb::around(points);
    const Vec2 pad(kPaddingM, kPaddingM);
    // Coarser cells for a larger world or a larger team, so that a field stays within
    // kMaxCellsPerField and all of them within kMaxCellsAllFields.
    const Vec2 size = box.max_m - box.min_m + 2.0 * pad;
    const double cells_per_field =
        std::min(kMaxCellsPerField, kMaxCellsAllFields / static_cast<double>(team_.size()));
    const double cell = std::max(kCellM, std::sqrt(size.x() * size.y() / cells_per_field));
    grid_ = planning::OccupancyGrid(box.min_m - pad, box.max_m + pad, cell, 0.0, 0.0);
    for (const MovingObstacle& o : spec.obstacles) {
      if (o.is_static()) (void)grid_.mark_outline(o.shape_at_start(), 0);
    }
    fields_.resize(static_cast<std::size_t>(team_.size()));
    pool.run(fields_.size(), [&](std::size_t i, std::size_t) {
      fields_[i] = planning::distance_field(grid_, team_.slot_goal(static_cast<int>(i)));
    });
  }

  // The measure at one instant [m]; +∞ when every robot has halted.
  [[nodiscard]] double operator()(const std::vector<Vec2>& points,
                                  const std::vector<std::uint8_t>& halted) const {
    double sum = 0.0;
    int running = 0;
    for (int i = 0; i < team_.size(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (halted[k] != 0) continue;
      std::optional<double> d;
      if (!fields_.empty()) d = planning::field_distance(grid_, fields_[k], points[k]);
      sum += d ? *d : (points[k] - team_.slot_goal(i)).norm();
      ++running;
    }
    if (running == 0) return std::numeric_limits<double>::infinity();
    return summed_ ? sum : sum / running;
  }

 private:
  static constexpr double kCellM = 0.05;
  static constexpr double kPaddingM = 1.0;
  static constexpr double kMaxCellsPerField = 250000.0;
  static constexpr double kMaxCellsAllFields = 4e6;  // 32 MB of fields, whatever the team
  const control::TeamSpec& team_;
  bool summed_;
  planning::OccupancyGrid grid_;
  std::vector<std::vector<double>> fields_;  // one per robot, to its slot goal
};

const SimulationSpec& validated(const SimulationSpec& spec) {
  spec.validate();
  return spec;
}

void record_blocked(const Blocked& b, RobotSample& sample) {
  sample.blocked_by_static = b.by_static;
  sample.pushed_by_mover = b.by_mover;
  sample.blocked_by_robot = b.by_robot;
  sample.blocked_depth_m = b.depth_m;
}

}  // namespace

bool goal_reached(const SimulationSpec& spec, const std::vector<RobotSample>& robots) {
  return reaches_goal(
      spec, spec.goal_mode, [&](int i) { return robots[static_cast<std::size_t>(i)].point_m; },
      [&](int i) { return robots[static_cast<std::size_t>(i)].halted; });
}

bool settled_at_goal(const SimulationSpec& spec, const std::vector<RobotSample>& robots) {
  return reaches_goal(
      spec, GoalMode::EverySlot, [&](int i) { return robots[static_cast<std::size_t>(i)].point_m; },
      [&](int i) { return robots[static_cast<std::size_t>(i)].halted; });
}

control::TeamSpec steered_team(const SimulationSpec& spec) {
  control::TeamSpec team = spec.team;
  if (spec.dynamics == Dynamics::Unicycle) {
    team.robot_radius_m += spec.unicycle.projection_distance_m;
  }
  return team;
}

double goal_distance_m(const SimulationSpec& spec, const std::vector<RobotSample>& robots) {
  return distance_to_goal(
      spec, spec.goal_mode, [&](int i) { return robots[static_cast<std::size_t>(i)].point_m; },
      [&](int i) { return robots[static_cast<std::size_t>(i)].halted; });
}

struct Simulation::State {
  State(const SimulationSpec& spec_in, const ControllerFactory& make);

  void broadcast(double t);
  void observe(double t);
  void sense_and_control(double t);
  void sense_and_control_robot(std::size_t i, std::size_t worker, double t);
  void advance(int k);
  void record_step(double t);
  void judge(int k);

  SimulationSpec spec;
  std::size_t count;
  // The controllers steer a point; what they must keep clear is the disc around it that holds the
  // robot's body (for a unicycle, ℓ ahead of the body's centre: a disc of radius r + ℓ).
  control::TeamSpec steered;
  std::vector<std::unique_ptr<control::Controller>> controllers;
  comm::SimulatedNetwork net;

  std::vector<Pose2> poses;
  std::vector<control::NeighborMessage> messages;
  std::vector<control::AgentOutput> outputs;
  std::vector<Vec2> points;  // controlled points of the current state
  std::vector<Vec2> velocities;
  // When each robot halts (+∞: never), and which have.
  std::vector<double> halt_at_s;
  std::vector<std::uint8_t> halted;
  // What ContactModel::Block did on the step that reached the current state, and where the
  // robots had moved to before it.
  std::vector<Blocked> blocked;
  std::vector<Pose2> moved_to;
  std::vector<std::vector<control::ObstacleEstimate>> perceived;
  std::vector<std::vector<Vec2>> sensed_robots;
  // The obstacles at this step's instant, and at the next one's where the contact pass placed
  // them (next_shapes_at_s: that instant, NaN before) for the next step to take.
  std::vector<geometry::Polygon> shapes;
  std::vector<geometry::Polygon> next_shapes;
  double next_shapes_at_s = std::numeric_limits<double>::quiet_NaN();
  std::vector<Vec2> obstacle_velocities;
  std::vector<Vec2> obstacle_accelerations;
  // Lidar perception: one sensor model, and per robot its own noise stream and tracker.
  perception::Lidar lidar;
  std::vector<perception::ObstacleTracker> trackers;
  std::vector<Rng> sensor_rngs;
  std::vector<std::vector<Vec2>> scan_points;
  WorkerPool pool;
  std::vector<SenseScratch> scratch;  // one per worker
  // The robots near each robot, from grids rebuilt each step: within the lidar's reach of its
  // body (the beams hit nothing farther) and within the sensing range of its controlled point.
  ContactScratch contact_scratch;
  double lidar_reach_m;
  std::vector<Vec2> body_positions;
  // A robot scans where its perception needs it (lidar) or its controller reads the points.
  std::vector<std::uint8_t> scans;
  geometry::NeighborGrid body_grid;
  geometry::NeighborGrid point_grid;
  std::vector<RobotSample> samples;  // this step's
  StepObserver observer;

  RunRecord record;
  double slow_since_s = -1.0;  // start of the current all-robots-slow stretch
  ProgressMeasure progress_measure;
  double best_progress_m;          // the measure at the last progress
  double progress_since_s = 0.0;   // and when it was made
  bool goal_reached_once = false;  // a run that reached its goal no longer stops for no progress
  double goal_reached_at_s = 0.0;  // when it first did
  int steps_done = 0;
  bool lidar_mode;        // perception is Perception::Lidar
  bool any_scans;         // some robot scans
  bool all_slow = true;   // on the state just reached
  bool finished = false;  // the final state is recorded
};

Simulation::State::State(const SimulationSpec& spec_in, const ControllerFactory& make)
    : spec(validated(spec_in)),
      count(static_cast<std::size_t>(spec.team.size())),
      steered(steered_team(spec)),
      net(
          spec.team.size(), spec.team.formation_edges,
          [&] {
            comm::NetworkParams network = spec.network;
            if (std::isinf(network.range_m)) network.range_m = spec.team.communication_range_m;
            return network;
          }(),
          spec.seed),
      poses(spec.starts),
      messages(count),
      outputs(count),
      points(count),
      velocities(count, Vec2::Zero()),
      halt_at_s(count, std::numeric_limits<double>::infinity()),
      halted(count, 0),
      blocked(count),
      perceived(count),
      sensed_robots(count),
      lidar(spec.lidar),
      scan_points(count),
      pool(count, spec.threads),
      scratch(pool.workers()),
      lidar_reach_m(spec.lidar.max_range_m + spec.lidar.mount_offset_m.norm() +
                    spec.team.robot_radius_m),
      body_positions(count),
      scans(count, 0),
      progress_measure(spec, pool),
      lidar_mode(spec.perception == Perception::Lidar),
      any_scans(false) {
  // A factory's exception is rethrown here, the lowest robot index's (WorkerPool::run).
  controllers.resize(count);
  pool.run(count, [&](std::size_t i, std::size_t) {
    controllers[i] = make(static_cast<int>(i), steered);
  });
  for (std::size_t i = 0; i < count; ++i) {
    points[i] = controlled_point(spec.dynamics, spec.unicycle, poses[i]);
  }
  for (const RobotFault& fault : spec.faults) {
    halt_at_s[static_cast<std::size_t>(fault.robot)] = fault.halt_at_s;
  }
  for (std::size_t i = 0; i < count; ++i) {
    if (lidar_mode) trackers.emplace_back(spec.tracker, spec.lidar.range_noise_m);
    sensor_rngs.push_back(Rng::derive(spec.seed, 7000 + i));
    scans[i] = lidar_mode || controllers[i]->reads_scan_points() ? 1 : 0;
  }
  any_scans = std::find(scans.begin(), scans.end(), 1) != scans.end();
  const auto expected_samples = static_cast<std::size_t>(spec.steps) + 1;
  record.time_s.reserve(expected_samples);
  record.samples.reserve(expected_samples);
  record.edge_tolerances.reserve(expected_samples * spec.team.formation_edges.size());
  best_progress_m = progress_measure(points, halted);
}

void Simulation::State::broadcast(double t) {
  for (std::size_t i = 0; i < count; ++i) {
    halted[i] = t >= halt_at_s[i] - 1e-9 ? 1 : 0;
    if (halted[i] != 0) continue;
    messages[i].sender = static_cast<int>(i);
    messages[i].stamp_s = t;
    messages[i].position_m = points[i];
    messages[i].velocity_mps = velocities[i];
    messages[i].payload = outputs[i].outbox.payload;
    messages[i].escaping = outputs[i].outbox.escaping;
    messages[i].yielding = outputs[i].outbox.yielding;
    messages[i].escape_clearance_m = outputs[i].outbox.escape_clearance_m;
    const auto bytes = static_cast<long>(kMessageHeaderBytes + 8 * messages[i].payload.size());
    record.message_bytes_sent += bytes;
    record.max_message_bytes = std::max(record.max_message_bytes, bytes);
    ++record.messages_sent;
  }
}

void Simulation::State::observe(double t) {
  if (next_shapes_at_s == t) {
    std::swap(shapes, next_shapes);  // the contact pass already placed them
  } else {
    shapes_at(spec.obstacles, t, shapes);
  }
  obstacle_velocities.clear();
  obstacle_accelerations.clear();
  for (const MovingObstacle& o : spec.obstacles) {
    obstacle_velocities.push_back(o.velocity_mps(t));
    obstacle_accelerations.push_back(o.acceleration_mps2(t));
  }
}

void Simulation::State::sense_and_control_robot(std::size_t i, std::size_t worker, double t) {
  SenseScratch& work = scratch[worker];
  if (halted[i] != 0) {
    outputs[i].command_mps.setZero();
    samples[i].pose = poses[i];
    samples[i].point_m = points[i];
    samples[i].mode = kHaltedMode;
    samples[i].halted = true;
    return;
  }
  sensed_robots[i].clear();
  point_grid.within(points[i], spec.sensing_range_m, work.near);
  for (const std::size_t j : work.near) {
    if (j != i) sensed_robots[i].push_back(points[j]);
  }
  std::size_t perceived_count = 0;
  const auto perception_start = std::chrono::steady_clock::now();
  scan_points[i].clear();
  if (scans[i] != 0) {
    // The other robots the beams can reach.
    work.other_robots.clear();
    work.other_velocities.clear();
    body_grid.within(poses[i].position_m, lidar_reach_m, work.near);
    for (const std::size_t j : work.near) {
      if (j == i) continue;
      work.other_robots.push_back({poses[j].position_m, spec.team.robot_radius_m});
      work.other_velocities.push_back(velocities[j]);
    }
    lidar.scan(poses[i], shapes, work.other_robots, sensor_rngs[i], work.scan);
    for (std::size_t b = 0; b < work.scan.ranges_m.size(); ++b) {
      if (work.scan.hit(b)) scan_points[i].push_back(work.scan.point_m(b));
    }
  }
  if (lidar_mode) {
    work.teammates.clear();
    for (const control::NeighborMessage& m : net.inbox(static_cast<int>(i))) {
      work.teammates.push_back({m.position_m, steered.robot_radius_m});
    }
    for (const control::Beacon& b : net.beacons(static_cast<int>(i))) {
      work.teammates.push_back({b.position_at(t), steered.robot_radius_m});
    }
    // Teammates known as teammates (beacons on) include those sensed beyond earshot: between
    // R_c and the sensing range, or whose beacon was lost.
    if (spec.network.beacons) {
      for (const Vec2& other : sensed_robots[i]) {
        work.teammates.push_back({other, steered.robot_radius_m});
      }
    }
    trackers[i].update(work.scan, work.teammates, t);
    for (const perception::EstimatedObstacle& e : trackers[i].estimates()) {
      put_estimate(perceived[i], perceived_count++,
                   {e.polygon, e.velocity_mps, e.acceleration_mps2, e.margin_m, e.confidence});
    }
  } else {
    for (std::size_t o = 0; o < shapes.size(); ++o) {
      if (shapes[o].bounds().distance_m(points[i]) >
          spec.sensing_range_m + geometry::Aabb::kRoundOffM) {
        continue;
      }
      if (geometry::signed_distance(shapes[o], points[i]).distance_m <= spec.sensing_range_m) {
        put_estimate(perceived[i], perceived_count++,
                     {shapes[o], obstacle_velocities[o], obstacle_accelerations[o], 0.0, 1.0});
      }
    }
  }
  perceived[i].erase(perceived[i].begin() + static_cast<std::ptrdiff_t>(perceived_count),
                     perceived[i].end());
  const double perception_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - perception_start).count();
  if (lidar_mode) {  // scored against the truth outside the timed part
    for (const perception::EstimatedObstacle& e : trackers[i].estimates()) {
      score_estimate(e, shapes, obstacle_velocities, work.other_robots, work.other_velocities,
                     work.max_outline_error_m, work.max_velocity_error_mps);
    }
  }
  control::AgentInput in;
  in.robot = static_cast<int>(i);
  in.time_s = t;
  in.self = {points[i], poses[i].heading_rad, velocities[i]};
  in.obstacles = perceived[i];
  in.inbox = net.inbox(static_cast<int>(i));
  in.beacons = net.beacons(static_cast<int>(i));
  in.sensed_robots_m = sensed_robots[i];
  in.scan_points_m = scan_points[i];
  const auto start = std::chrono::steady_clock::now();
  const control::StepStatus status = controllers[i]->step(in, outputs[i]);
  const auto stop = std::chrono::steady_clock::now();
  samples[i] = {poses[i],
                points[i],
                outputs[i].command_mps,
                Vec2::Zero(),
                status,
                outputs[i].mode,
                std::chrono::duration<double>(stop - start).count(),
                perception_time_s,
                outputs[i].safety_slack_m,
                false};
  if (observer) {
    observer({.robot = static_cast<int>(i),
              .time_s = t,
              .scan = scans[i] != 0 ? &work.scan : nullptr,
              .teammates = lidar_mode ? std::span<const geometry::Disc>(work.teammates)
                                      : std::span<const geometry::Disc>(),
              .input = &in});
  }
  if (static_cast<int>(i) == spec.trace_robot) {  // only this robot's job writes the trace
    control::StepTrace& traced = record.trace.emplace_back();
    controllers[i]->trace(traced);
    traced.obstacles.assign(in.obstacles.begin(), in.obstacles.end());
  }
}

void Simulation::State::sense_and_control(double t) {
  if (any_scans) {
    for (std::size_t i = 0; i < count; ++i) body_positions[i] = poses[i].position_m;
    body_grid.build(body_positions, lidar_reach_m);
  }
  point_grid.build(points, spec.sensing_range_m);
  samples.assign(count, RobotSample{});
  // A controller's exception is rethrown here, the lowest robot index's (WorkerPool::run).
  pool.run(count,
           [&](std::size_t i, std::size_t worker) { sense_and_control_robot(i, worker, t); });
  for (std::size_t i = 0; i < count; ++i) record_blocked(blocked[i], samples[i]);
}

void Simulation::State::advance(int k) {
  for (std::size_t i = 0; i < count; ++i) {
    // The robot saturates its speed at v_max, whatever the controller asks (a box-limited
    // command can exceed it diagonally); round-off above it is not worth a rescale.
    Vec2 applied = outputs[i].command_mps;
    if (const double speed = applied.norm();
        speed > spec.team.max_speed_mps * (1.0 + kSpeedRoundOff)) {
      applied *= spec.team.max_speed_mps / speed;
    }
    velocities[i] = sim::advance(spec.dynamics, spec.unicycle, spec.dt_s, applied, poses[i]);
  }
  if (spec.contact == ContactModel::Block) {
    moved_to = poses;
    next_shapes_at_s = (k + 1) * spec.dt_s;
    shapes_at(spec.obstacles, next_shapes_at_s, next_shapes);
    block_contacts(spec, next_shapes, halted, poses, blocked, contact_scratch);
    for (std::size_t i = 0; i < count; ++i) {
      velocities[i] += (poses[i].position_m - moved_to[i].position_m) / spec.dt_s;
    }
  }
}

void Simulation::State::record_step(double t) {
  all_slow = true;
  for (std::size_t i = 0; i < count; ++i) {
    samples[i].velocity_mps = velocities[i];
    all_slow = all_slow && velocities[i].norm() < spec.deadlock_speed_mps;
  }
  record.time_s.push_back(t);
  record.samples.push_back(std::move(samples));
  samples.clear();
  const auto tolerance = [&](int robot, int toward) {
    const auto r = static_cast<std::size_t>(robot);
    return halted[r] != 0 ? std::numeric_limits<double>::quiet_NaN()
                          : controllers[r]->formation_tolerance_m(toward);
  };
  for (const auto& [i, j] : spec.team.formation_edges) {
    record.edge_tolerances.push_back({tolerance(i, j), tolerance(j, i)});
  }
}

void Simulation::State::judge(int k) {
  const double t = k * spec.dt_s;
  for (std::size_t i = 0; i < count; ++i) {
    points[i] = controlled_point(spec.dynamics, spec.unicycle, poses[i]);
  }
  const auto point = [&](int i) { return points[static_cast<std::size_t>(i)]; };
  const auto is_halted = [&](int i) { return halted[static_cast<std::size_t>(i)] != 0; };
  const bool at_goal = reaches_goal(spec, spec.goal_mode, point, is_halted);
  const double t_next = (k + 1) * spec.dt_s;
  if (at_goal && !goal_reached_once) goal_reached_at_s = t_next;
  if (const double measure = progress_measure(points, halted);
      at_goal || measure < best_progress_m - spec.progress_m) {
    best_progress_m = measure;
    progress_since_s = t_next;
    goal_reached_once = goal_reached_once || at_goal;
  } else if (!goal_reached_once && t_next - progress_since_s >= spec.no_progress_s - 1e-9) {
    record.stop = StopReason::NoProgress;
  }
  if (all_slow && !at_goal) {
    if (slow_since_s < 0.0) slow_since_s = t;
    if (t_next - slow_since_s >= spec.deadlock_duration_s - 1e-9) {
      record.stop = StopReason::Deadlock;
    }
  } else {
    slow_since_s = -1.0;
  }
  // A team that has reached its goal stops once it has settled there, or settle_s later.
  if (spec.stop_at_goal && goal_reached_once &&
      (reaches_goal(spec, GoalMode::EverySlot, point, is_halted) ||
       t_next - goal_reached_at_s >= spec.settle_s - 1e-9)) {
    record.stop = StopReason::GoalReached;
  }
  if (record.stop == StopReason::StepLimit && k + 1 < spec.steps) return;
  finished = true;
  std::vector<RobotSample> final_state(count);
  for (std::size_t i = 0; i < count; ++i) {
    final_state[i].pose = poses[i];
    final_state[i].point_m = points[i];
    final_state[i].halted = halted[i] != 0;
    record_blocked(blocked[i], final_state[i]);
  }
  record.time_s.push_back(t_next);
  record.samples.push_back(std::move(final_state));
  record.edge_tolerances.resize(record.edge_tolerances.size() + spec.team.formation_edges.size());
  for (const SenseScratch& work : scratch) {
    record.max_outline_error_m = std::max(record.max_outline_error_m, work.max_outline_error_m);
    record.max_velocity_error_mps =
        std::max(record.max_velocity_error_mps, work.max_velocity_error_mps);
  }
  record.messages_delivered = net.delivered();
  record.messages_lost = net.lost();
  record.beacons_sent = net.beacons_sent();
}

Simulation::Simulation(const SimulationSpec& spec, const ControllerFactory& make)
    : state_(std::make_unique<State>(spec, make)) {}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

bool Simulation::step() {
  State& s = *state_;
  if (s.finished) return false;
  const int k = s.steps_done;
  const double t = k * s.spec.dt_s;
  s.broadcast(t);
  s.net.exchange(k, s.messages, s.points, s.halted, &s.pool);
  s.observe(t);
  s.sense_and_control(t);
  s.advance(k);
  s.record_step(t);
  s.judge(k);
  ++s.steps_done;
  return !s.finished;
}

void Simulation::halt(int robot) {
  State& s = *state_;
  auto& at = s.halt_at_s.at(static_cast<std::size_t>(robot));
  at = std::min(at, s.steps_done * s.spec.dt_s);
}

bool Simulation::resume(int robot) {
  State& s = *state_;
  const auto i = static_cast<std::size_t>(robot);
  double fault_at_s = std::numeric_limits<double>::infinity();
  for (const RobotFault& fault : s.spec.faults) {
    if (fault.robot == robot) fault_at_s = fault.halt_at_s;
  }
  if (s.steps_done * s.spec.dt_s >= fault_at_s - 1e-9) return false;
  s.halt_at_s.at(i) = fault_at_s;
  if (s.lidar_mode) {
    s.trackers[i] = perception::ObstacleTracker(s.spec.tracker, s.spec.lidar.range_noise_m);
  }
  return true;
}

void Simulation::set_observer(StepObserver observer) {
  state_->observer = std::move(observer);
}

int Simulation::steps_done() const {
  return state_->steps_done;
}

const RunRecord& Simulation::record() const {
  return state_->record;
}

RunRecord Simulation::take_record() {
  RunRecord record = std::move(state_->record);
  state_->record = RunRecord{};
  state_->finished = true;
  return record;
}

RunRecord run_simulation(const SimulationSpec& spec, const ControllerFactory& make,
                         const ProgressCallback& progress, const StepObserver& observer) {
  Simulation simulation(spec, make);
  if (observer) simulation.set_observer(observer);
  for (bool more = true; more;) {
    more = simulation.step();
    if (progress) progress(simulation.steps_done(), spec.steps);
  }
  return simulation.take_record();
}

}  // namespace safeform::sim
