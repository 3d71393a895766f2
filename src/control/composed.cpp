#include "safeform/control/composed.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "safeform/control/speed_limit.hpp"
#include "safeform/core/error.hpp"
#include "safeform/geometry/raycast.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::control {
namespace {

constexpr int kVariables = 5;  // u_x, u_y, δ₂ (connectivity), δ₃ (formation), δ_clf
constexpr int kConnectivitySlack = 2;
constexpr int kFormationSlack = 3;
constexpr int kClfSlack = 4;
constexpr int kSpeedRows = kSpeedFaces;     // octagon inscribed in ‖u‖ ≤ v_max
constexpr double kEdgeBandM = 0.3;          // a concave obstacle's edges this much farther get rows
constexpr double kBeaconMatchM = 0.05;      // a sensed teammate is the beacon this close to it
constexpr double kPairShare = 0.5;          // a robot's share of a pair row (the half-gain rule)
constexpr double kContactOverMargin = 1e4;  // a contact slack's weight over its margin slack's
constexpr double kFallbackHardTolerance = 1e-12;  // round-off of the fallback's row tests
constexpr double kToleranceTimeConstantS = 0.5;   // ε approaches its target no faster than this
constexpr double kToleranceSnapM = 1e-4;          // ε this close to ε_nom / ε_max is there
constexpr double kMinGate = 1e-6;                 // rows gated below this are dropped
constexpr double kDetourProbeM = 0.3;             // how far ahead a detour heading is probed
constexpr int kDetourHeadings = 16;               // candidate detour headings
constexpr double kDetourTangentBias = 1.5;   // tangential / goal-ward ratio round a moving obstacle
constexpr double kTeammateDetourPadM = 0.6;  // how far the plan round teammates may stray [m]
constexpr double kTeammateDetourCellM = 0.02;  // its cells: fine, as teammates stand close [m]
constexpr double kInfinity = std::numeric_limits<double>::infinity();

}  // namespace

std::string_view to_string(RowLevel level) {
  switch (level) {
    case RowLevel::Safety: return "safety";
    case RowLevel::Connectivity: return "connectivity";
    case RowLevel::Formation: return "formation";
    case RowLevel::Goal: return "goal";
    case RowLevel::Speed: return "speed";
  }
  return "unknown";
}

void ComposedParams::validate() const {
  require_parameter(robot_distance_m > 0.0, "composed", "robot_distance_m", "> 0");
  require_parameter(robot_gain > 0.0, "composed", "robot_gain", "> 0");
  require_parameter(obstacle_margin_m >= 0.0, "composed", "obstacle_margin_m", ">= 0");
  require_parameter(static_obstacle_gain > 0.0, "composed", "static_obstacle_gain", "> 0");
  require_parameter(dynamic_obstacle_gain > 0.0, "composed", "dynamic_obstacle_gain", "> 0");
  require_parameter(dynamic_lookahead_s >= 0.0, "composed", "dynamic_lookahead_s", ">= 0");
  require_parameter(fallback_slow_obstacle_mps >= 0.0, "composed", "fallback_slow_obstacle_mps",
                    ">= 0");
  require_parameter(connectivity_margin_m >= 0.0, "composed", "connectivity_margin_m", ">= 0");
  require_parameter(connectivity_gain > 0.0, "composed", "connectivity_gain", "> 0");
  require_parameter(tolerance_nominal_m > 0.0, "composed", "tolerance_nominal_m", "> 0");
  require_parameter(tolerance_max_m >= tolerance_nominal_m, "composed", "tolerance_max_m",
                    ">= tolerance_nominal_m");
  require_parameter(formation_gain > 0.0, "composed", "formation_gain", "> 0");
  require_parameter(formation_recovery_gain > 0.0, "composed", "formation_recovery_gain", "> 0");
  require_parameter(clf_slack_weight > 0.0, "composed", "clf_slack_weight", "> 0");
  require_parameter(formation_slack_weight > clf_slack_weight, "composed", "formation_slack_weight",
                    "> clf_slack_weight (κ₁ ≪ … ≪ κ_L: formation outranks the goal)");
  require_parameter(connectivity_slack_weight > formation_slack_weight, "composed",
                    "connectivity_slack_weight",
                    "> formation_slack_weight (connectivity outranks formation)");
  require_parameter(nominal_gain > 0.0, "composed", "nominal_gain", "> 0");
  require_parameter(nominal_speed_mps > 0.0, "composed", "nominal_speed_mps", "> 0");
  require_parameter(sharpness_per_m > 0.0, "composed", "sharpness_per_m", "> 0");
  require_parameter(sigmoid_steepness_per_m > 0.0, "composed", "sigmoid_steepness_per_m", "> 0");
  require_parameter(gate_lower < 0.0, "composed", "gate_lower", "< 0");
  require_parameter(gate_upper > 0.0 && gate_upper < 1.0, "composed", "gate_upper", "in (0, 1)");
  require_parameter(progress_m > 0.0, "composed", "progress_m", "> 0");
  require_parameter(detour_time_s > 0.0, "composed", "detour_time_s", "> 0");
  require_parameter(teammate_detour_after_s >= 0.0, "composed", "teammate_detour_after_s", ">= 0");
  require_parameter(neighbor_timeout_s > 0.0, "composed", "neighbor_timeout_s", "> 0");
  require_parameter(reserved_rows >= 0 && reserved_rows <= kMaxReservedRows, "composed",
                    "reserved_rows", fmt::format("in [0, {}]", kMaxReservedRows));
  require_parameter(max_robot_rows >= 0 && max_robot_rows <= kMaxReservedRows, "composed",
                    "max_robot_rows", fmt::format("in [0, {}]", kMaxReservedRows));
  require_parameter(map_cell_m > 0.0, "composed", "map_cell_m", "> 0");
  require_parameter(map_padding_m > 0.0, "composed", "map_padding_m", "> 0");
  require_parameter(map_clear_range_m >= 0.0, "composed", "map_clear_range_m", ">= 0");
  require_parameter(path_clearance_m >= 0.0, "composed", "path_clearance_m", ">= 0");
  require_parameter(path_preferred_clearance_m >= path_clearance_m, "composed",
                    "path_preferred_clearance_m", ">= path_clearance_m");
  require_parameter(path_lookahead_m > 0.0, "composed", "path_lookahead_m", "> 0");
  require_parameter(replan_period_s > 0.0, "composed", "replan_period_s", "> 0");
}

/// A formation edge as this robot keeps it.
struct ComposedController::Link {
  Vec2 position_m = Vec2::Zero();     // last heard position of the neighbour
  Vec2 velocity_mps = Vec2::Zero();   // and its velocity
  double desired_m = 0.0;             // d_ij
  double tolerance_m = 0.0;           // ε_ij
  double rate_mps = 0.0;              // ε̇_ij applied since the last step
  double stamp_s = 0.0;               // time of the last message
  double neighbor_tolerance_m = 0.0;  // the neighbour's ε for this edge, when known
  double neighbor_rate_mps = 0.0;
  double tolerance_stamp_s = 0.0;
  int neighbor = -1;
  bool heard = false;
  bool pressed = false;        // the neighbour reports an obstacle pressing on it
  bool has_tolerance = false;  // the neighbour's ε for this edge is known
};

ComposedController::ComposedController(int robot, TeamSpec team, ComposedParams params)
    : robot_(robot),
      team_(std::move(team)),
      params_(std::move(params)),
      solver_(kVariables, params_.reserved_rows + kSpeedRows + 1),
      fallback_solver_(2, 0),
      rows_(params_.reserved_rows + kSpeedRows + 1, kVariables),
      rhs_(params_.reserved_rows + kSpeedRows + 1),
      hessian_(Eigen::MatrixXd::Zero(kVariables, kVariables)),
      linear_(Eigen::VectorXd::Zero(kVariables)),
      lower_(kVariables),
      upper_(kVariables),
      solution_(Eigen::VectorXd::Zero(kVariables)) {
  params_.validate();
  if (robot < 0 || robot >= team_.size()) {
    throw Error(fmt::format("composed: robot {} is not in a team of {}", robot, team_.size()));
  }
  if (!(team_.max_speed_mps > 0.0)) throw Error("composed: team max_speed_mps must be > 0");
  if (!(team_.communication_range_m > params_.connectivity_margin_m)) {
    throw Error("composed: communication range must exceed connectivity_margin_m");
  }
  for (const auto& [a, b] : team_.formation_edges) {
    if (a != robot && b != robot) continue;
    const int j = a == robot ? b : a;
    const double d = (team_.formation_offsets_m.at(static_cast<std::size_t>(robot)) -
                      team_.formation_offsets_m.at(static_cast<std::size_t>(j)))
                         .norm();
    Link link;
    link.neighbor = j;
    link.desired_m = d;
    link.tolerance_m = params_.tolerance_nominal_m;
    links_.push_back(link);
  }
  link_states_.resize(links_.size());
  // Diagonal cost: ‖u − u_nom‖² + κ₂δ₂² + κ₃δ₃² + κ_clf δ_clf² (factor 2 of ½xᵀHx).
  hessian_.diagonal() << 2.0, 2.0, 2.0 * params_.connectivity_slack_weight,
      2.0 * params_.formation_slack_weight, 2.0 * params_.clf_slack_weight;
  const double v = team_.max_speed_mps;
  lower_ << -v, -v, 0.0, 0.0, 0.0;
  upper_ << v, v, kInfinity, kInfinity, kInfinity;

  register_composed_nodes(factory_, &context_);
  if (params_.tree_file.empty()) {
    factory_.register_trees_from_text(default_formation_tree_xml(),
                                      "trees/formation.xml (built in)");
  } else {
    factory_.register_trees_from_file(params_.tree_file);
  }
  // One tick on a neutral context surfaces tick-time port errors now, not mid-run.
  tree_ = factory_.create_tree();
  tree_.root_blackboard()->set("comm_range", team_.communication_range_m);
  (void)tree_.tick_once();
  reset();
}

ComposedController::~ComposedController() = default;

void ComposedController::reset() {
  tree_ = factory_.create_tree();
  tree_.root_blackboard()->set("comm_range", team_.communication_range_m);
  context_ = ComposedStepContext{};
  for (Link& link : links_) {
    const int neighbor = link.neighbor;
    const double desired = link.desired_m;
    link = Link{};
    link.neighbor = neighbor;
    link.desired_m = desired;
    link.tolerance_m = params_.tolerance_nominal_m;
  }
  last_time_s_ = -1.0;
  map_ = planning::OccupancyGrid{};
  follower_.clear();
  detour_grid_ = planning::OccupancyGrid{};
  detour_follower_.clear();
  map_stamp_ = 0;
  sight_stamp_ = 0;
  planned_version_ = -1;
  planned_at_s_ = 0.0;
  detour_until_s_ = -1.0;
  detour_active_ = false;
  best_goal_distance_m_ = 0.0;
  progress_time_s_ = 0.0;
  fallback_ = false;
  escape_clearance_m_ = 0.0;
  yielding_ = false;
  solution_.setZero();
}

double ComposedController::formation_tolerance_m(int neighbor) const {
  for (const Link& link : links_) {
    if (link.neighbor == neighbor) return link.tolerance_m;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

void ComposedController::read_inbox(const AgentInput& in) {
  for (const NeighborMessage& message : in.inbox) {
    auto link = std::find_if(links_.begin(), links_.end(),
                             [&](const Link& l) { return l.neighbor == message.sender; });
    if (link == links_.end() || !message.position_m.allFinite() ||
        !message.velocity_mps.allFinite() || (link->heard && message.stamp_s < link->stamp_s)) {
      continue;  // not a graph neighbour, unusable, or older than what we have
    }
    link->heard = true;
    link->position_m = message.position_m;
    link->velocity_mps = message.velocity_mps;
    link->stamp_s = message.stamp_s;
    // Payload: [pressed, count, (robot, ε, ε̇) × count]; a malformed payload is ignored.
    const std::vector<double>& p = message.payload;
    if (p.size() < 2) continue;
    const auto count = static_cast<std::size_t>(std::max(0.0, p[1]));
    if (p.size() != 2 + 3 * count) continue;
    link->pressed = p[0] > 0.5;
    for (std::size_t k = 0; k < count; ++k) {
      if (static_cast<int>(p[2 + 3 * k]) != robot_) continue;
      const double eps = p[3 + 3 * k];
      const double rate = p[4 + 3 * k];
      if (!std::isfinite(eps) || !std::isfinite(rate)) break;
      link->has_tolerance = true;
      link->neighbor_tolerance_m = eps;
      link->neighbor_rate_mps = rate;
      link->tolerance_stamp_s = message.stamp_s;
    }
  }
}

void ComposedController::update_tolerances(double dt_s) {
  const double eps_nom = params_.tolerance_nominal_m;
  const double eps_max = params_.tolerance_max_m;
  double excess = 0.0;
  for (Link& link : links_) {
    // Integrate the rate chosen last step, then agree with the neighbour: both ends keep the
    // larger of their own value and the neighbour's, extrapolated by its rate (so that equal
    // schedules agree exactly and a lost message only delays agreement).
    link.tolerance_m = std::clamp(link.tolerance_m + link.rate_mps * dt_s, eps_nom, eps_max);
    // The approach to either end is exponential; within kToleranceSnapM it has arrived.
    if (link.tolerance_m - eps_nom < kToleranceSnapM) link.tolerance_m = eps_nom;
    if (eps_max - link.tolerance_m < kToleranceSnapM) link.tolerance_m = eps_max;
    if (link.has_tolerance) {
      const double theirs = link.neighbor_tolerance_m +
                            link.neighbor_rate_mps * (context_.time_s - link.tolerance_stamp_s);
      link.tolerance_m = std::max(link.tolerance_m, std::clamp(theirs, eps_nom, eps_max));
    }
    excess = std::max(excess, link.tolerance_m - eps_nom);
  }
  context_.tolerance_excess_m = excess;
}

const ComposedController::Primitive* ComposedController::most_constraining() const {
  const auto nearest =
      std::min_element(safety_.begin(), safety_.end(), [](const Primitive& a, const Primitive& b) {
        return a.value.h / a.scale < b.value.h / b.scale;
      });
  return nearest == safety_.end() ? nullptr : &*nearest;
}

barrier::BarrierValue ComposedController::compose(const std::vector<Primitive>& level) {
  scratch_.clear();
  for (const Primitive& primitive : level) {
    scratch_.push_back(barrier::scaled(primitive.value, primitive.scale));
  }
  return barrier::smooth_and(scratch_, params_.sharpness_per_m);
}

void ComposedController::update_map(const AgentInput& in) {
  ++map_stamp_;
  if (map_.empty()) {
    const bool needed =
        !team_.prior_map.empty() ||
        std::any_of(in.obstacles.begin(), in.obstacles.end(),
                    [](const ObstacleEstimate& o) { return o.velocity_mps.isZero(); });
    if (!needed) return;
    std::vector<Vec2> corners{position_, team_.slot_goal(robot_)};
    for (const geometry::Polygon& p : team_.prior_map) {
      corners.insert(corners.end(), p.vertices().begin(), p.vertices().end());
    }
    const geometry::Aabb box = geometry::Aabb::around(corners);
    const Vec2 pad(params_.map_padding_m, params_.map_padding_m);
    try {
      map_ = planning::OccupancyGrid(box.min_m - pad, box.max_m + pad, params_.map_cell_m,
                                     team_.robot_radius_m + params_.path_clearance_m,
                                     team_.robot_radius_m + params_.path_preferred_clearance_m);
    } catch (const Error&) {
      return;  // a map too large for the cell width: the robot goes on without guidance
    }
    for (const geometry::Polygon& p : team_.prior_map) (void)map_.mark_outline(p, map_stamp_);
  }
  for (const ObstacleEstimate& o : in.obstacles) {
    if (o.velocity_mps.isZero()) (void)map_.mark_outline(o.polygon, map_stamp_);
  }
  // A cell is cleared only where the robot saw it free: the line of sight to it is clear of every
  // obstacle it perceives and every teammate it senses (a teammate in the way, or an obstacle
  // estimated moving over it, leaves the map as it was). The sight lists are built only if a cell
  // asks. (Two captures: the callable stays inside std::function's own storage, no allocation.)
  const auto in_view = [this, &in](const Vec2& cell_m) {
    if (sight_stamp_ != map_stamp_) {
      collect_sight(in);
      sight_stamp_ = map_stamp_;
    }
    const Vec2 ray = cell_m - position_;
    const double reach_m = ray.norm() - map_.cell_m();  // up to the cell's near side
    return reach_m <= 0.0 ||
           !geometry::ray_blocked(position_, ray, reach_m, sight_polygons_, sight_discs_);
  };
  (void)map_.clear_unseen(position_, params_.map_clear_range_m, map_stamp_, in_view);
}

void ComposedController::collect_sight(const AgentInput& in) {
  // Assigned over the last step's polygons, whose vertex storage they reuse.
  const std::size_t kept = std::min(sight_polygons_.size(), in.obstacles.size());
  sight_polygons_.erase(sight_polygons_.begin() + static_cast<std::ptrdiff_t>(kept),
                        sight_polygons_.end());
  for (std::size_t k = 0; k < in.obstacles.size(); ++k) {
    if (k < kept) {
      sight_polygons_[k] = in.obstacles[k].polygon;
    } else {
      sight_polygons_.push_back(in.obstacles[k].polygon);
    }
  }
  sight_discs_.clear();
  for (const Vec2& other : in.sensed_robots_m) {
    sight_discs_.push_back({other, team_.robot_radius_m});
  }
}

void ComposedController::update_guidance(double time_s) {
  context_.goal_occluded = false;
  context_.path_available = false;
  if (map_.empty()) return;
  const Vec2 goal = team_.slot_goal(robot_);
  // Near a wall the robot stands in inflated cells: they do not occlude its own view.
  const double own_band = team_.robot_radius_m + params_.path_clearance_m + map_.cell_m();
  context_.goal_occluded = !map_.segment_free(position_, goal, own_band);
  if (!context_.goal_occluded) {
    follower_.clear();
    return;
  }
  const bool stale =
      map_.version() != planned_version_ &&
      (time_s - planned_at_s_ >= params_.replan_period_s ||
       (follower_.active() && follower_.blocked_ahead(map_, params_.path_lookahead_m)));
  const double search_ahead_m = 2.0 * params_.path_lookahead_m;
  const bool lost =
      follower_.active() && follower_.update(position_, search_ahead_m) > params_.path_lookahead_m;
  if (planned_version_ < 0 || (!follower_.active() && map_.version() != planned_version_) ||
      stale || lost) {
    std::optional<planning::GridPath> plan = planning::shortest_path(map_, position_, goal);
    if (plan) {
      follower_.follow(std::move(*plan));
      (void)follower_.update(position_, search_ahead_m);
    } else {
      follower_.clear();
    }
    planned_version_ = map_.version();
    planned_at_s_ = time_s;
  }
  if (!follower_.active()) return;
  waypoint_ = follower_.waypoint(map_, position_, params_.path_lookahead_m, own_band);
  context_.path_available = true;
}

void ComposedController::plan_nominal() {
  clf_target_ = context_.decision.follow_path ? waypoint_ : team_.slot_goal(robot_);
  if (context_.decision.stop) {
    nominal_.setZero();
    return;
  }
  const double cap = nominal_speed_cap_mps();
  nominal_ = params_.nominal_gain * (clf_target_ - position_);
  if (context_.decision.follow_path && clf_target_ != team_.slot_goal(robot_) &&
      nominal_.norm() > 1e-9) {
    nominal_ = nominal_.normalized() * cap;  // a waypoint ahead is not a place to slow down for
  }
  if (const double speed = nominal_.norm(); speed > cap) nominal_ *= cap / speed;
  if (!context_.decision.detour_allowed || !detour_active_) return;
  if (detour_tangent_) {
    // Along the tangent of the most constraining safety barrier, on the side fixed at the start.
    const Primitive* nearest = most_constraining();
    if (nearest == nullptr) return;
    const Vec2 normal = nearest->value.gradient.normalized();
    const Vec2 goal_direction =
        nominal_.norm() > 1e-9 ? Vec2(nominal_.normalized()) : Vec2(perp(normal));
    const Vec2 direction =
        (goal_direction + kDetourTangentBias * detour_sign_ * perp(normal)).normalized();
    nominal_ = cap * direction;
    clf_target_ = position_ + params_.detour_time_s * cap * direction;
    return;
  }
  // Head for the waypoint chosen when the detour started, or along the path planned round the
  // teammates then. The CLF targets it too, since the goal CLF is what holds a robot in a CBF
  // deadlock.
  if (detour_follower_.active()) {
    (void)detour_follower_.update(position_, 2.0 * params_.path_lookahead_m);
    detour_waypoint_ = detour_follower_.waypoint(detour_grid_, position_, params_.path_lookahead_m,
                                                 detour_ignore_near_m_);
  }
  clf_target_ = detour_waypoint_;
  const Vec2 to_waypoint = detour_waypoint_ - position_;
  nominal_ = to_waypoint.norm() > 1e-9 ? Vec2(cap * to_waypoint.normalized()) : Vec2::Zero();
}

void ComposedController::keep_right(const AgentInput& in) {
  // A teammate on a collision course turns the heading right, every robot the same way, so that a
  // pair meeting head-on passes instead of mirroring each other, and robots converging on one
  // point (a swap) turn into a roundabout before they meet. The CLF would pull the robot back
  // onto the straight line, so it aims along the turn too.
  const KeepRight& rule = context_.decision.keep_right;
  if (!rule.active || context_.decision.stop || context_.decision.follow_path ||
      nominal_.norm() < 1e-9 || (clf_target_ - position_).norm() < rule.range_m) {
    return;
  }
  const Vec2 heading = nominal_.normalized();
  double approach = 0.0;
  for (const control::Beacon& beacon : in.beacons) {
    const Vec2 offset = beacon.position_at(in.time_s) - position_;
    const double distance = offset.norm();
    if (distance >= rule.range_m || offset.dot(heading) < 0.0) {
      continue;  // beyond range, or behind: a teammate closing from behind resolves it
    }
    // A formation member counts only teammates moving within 60° of straight against its heading:
    // the formation keeps its spacing to the others, which may well close in as it re-forms.
    if (!links_.empty() && -beacon.velocity_mps.dot(heading) < 0.5 * beacon.velocity_mps.norm()) {
      continue;
    }
    // Both held: the teammate at its beacon velocity, the robot at its speed along its aim.
    const Vec2 closing = beacon.velocity_mps - in.self.velocity_mps.norm() * heading;
    const double closing_sq = closing.squaredNorm();
    if (closing_sq < 1e-12 || offset.dot(closing) >= 0.0) continue;  // not closing in
    const double closest_s = -offset.dot(closing) / closing_sq;
    const double miss_m = (offset + closest_s * closing).norm();
    if (closest_s >= rule.lookahead_s || miss_m >= rule.miss_distance_m) continue;
    approach += (1.0 - closest_s / rule.lookahead_s) * (1.0 - miss_m / rule.miss_distance_m);
  }
  if (approach <= 0.0) return;
  const double turn = std::min(rule.max_turn_rad, rule.gain_rad * approach);
  const Vec2 direction = std::cos(turn) * heading - std::sin(turn) * perp(heading);
  nominal_ = nominal_.norm() * direction;
  clf_target_ = position_ + rule.horizon_s * team_.max_speed_mps * direction;
}

void ComposedController::add_row(const barrier::CbfRow& row, int slack_column, double gate,
                                 const RowInfo& info) {
  if (gate < kMinGate) return;
  if (row_count_ == rows_.rows()) {
    const int rows = 2 * static_cast<int>(rows_.rows()) + 1;
    rows_.conservativeResize(rows, kVariables);
    rhs_.conservativeResize(rows);
    solver_ = qp::DenseQpSolver(kVariables, rows);
  }
  rows_.row(row_count_).setZero();
  rows_(row_count_, 0) = gate * row.a.x();
  rows_(row_count_, 1) = gate * row.a.y();
  if (slack_column >= 0) rows_(row_count_, slack_column) = 1.0;
  rhs_[row_count_] = gate * row.b;
  row_info_.push_back(info);
  row_info_.back().gate = gate;
  ++row_count_;
}

void ComposedController::add_level_rows(const std::vector<Primitive>& level,
                                        const barrier::BarrierValue& composed, int slack_column,
                                        double gate, double composed_gain) {
  if (level.empty()) return;
  if (!params_.compose_rows) {
    for (const Primitive& p : level) {
      RowInfo info = p.info;
      info.rate_gain_per_s = p.gain * p.share;
      add_row(barrier::cbf_row(p.value, p.gain, p.share), slack_column, gate, info);
    }
    return;
  }
  // One composed row: H = LSE-AND of the primitives in metres. Pair-type primitives are owned by
  // both robots, so the row keeps their split share.
  RowInfo info = level.front().info;
  info.index = -1;
  info.h = composed.h;
  info.rate_gain_per_s = composed_gain * level.front().share;
  add_row(barrier::cbf_row(composed, composed_gain, level.front().share), slack_column, gate, info);
}

void ComposedController::build_rows() {
  row_count_ = 0;
  row_info_.clear();
  add_level_rows(safety_, levels_[0], -1, 1.0, params_.static_obstacle_gain);
  const double gate_1 = gates_[0];
  if (context_.decision.connectivity_level) {
    add_level_rows(connectivity_, levels_[1], kConnectivitySlack, gate_1,
                   params_.connectivity_gain);
  }
  if (context_.decision.formation_level) {
    const double gain =
        context_.decision.recovery_gain ? params_.formation_recovery_gain : params_.formation_gain;
    add_level_rows(formation_, levels_[2], kFormationSlack, gate_1 * gates_[1], gain);
  }
  if (context_.decision.clf) {
    const barrier::LyapunovValue clf = barrier::goal_clf(position_, clf_target_);
    // −∇Vᵀu + δ_clf ≥ α V  (eq. 20)
    add_row({-clf.gradient, context_.decision.clf_rate_per_s * clf.v}, kClfSlack, 1.0,
            {RowLevel::Goal, -1, false, false, clf.v, 1.0});
  }
  for (int k = 0; k < kSpeedRows; ++k) {
    const SpeedFace face = speed_face(k, team_.max_speed_mps);
    add_row({face.normal, face.bound}, -1, 1.0, {RowLevel::Speed, k, false, false, 0.0, 1.0});
  }
}

namespace {

// The octagon allows only v_max cos(π/8) along its faces' normals. Where the answer `u` is held by
// a face of the octagon in rows [first, first + kSpeedRows), the octagon is turned there to put a
// vertex along the answer, and true returned: solved again, the first answer is still feasible, so
// the second solves, and v_max is reachable that way (a robot fleeing a mover at 0.95 v_max is not
// caught for want of 8 %).
bool turn_speed_octagon_toward(const Vec2& u, double max_speed_mps, Eigen::Ref<qp::RowMatrix> rows,
                               Eigen::Ref<Eigen::VectorXd> rhs, int first) {
  bool on_face = false;
  for (int k = 0; k < kSpeedRows; ++k) {
    on_face = on_face || rows.row(first + k).head<2>().dot(u) - rhs[first + k] < 1e-9;
  }
  if (!on_face || u.norm() < 1e-9) return false;
  const double rotation = speed_rotation_toward(std::atan2(u.y(), u.x()));
  for (int k = 0; k < kSpeedRows; ++k) {
    const SpeedFace face = speed_face(k, max_speed_mps, rotation);
    rows(first + k, 0) = face.normal.x();
    rows(first + k, 1) = face.normal.y();
    rhs[first + k] = face.bound;
  }
  return true;
}

}  // namespace

qp::QpStatus ComposedController::solve_at_full_speed() {
  const std::vector<double>& x = solver_.result().x;
  if (!turn_speed_octagon_toward(Vec2(x[0], x[1]), team_.max_speed_mps, rows_, rhs_,
                                 row_count_ - kSpeedRows)) {
    return qp::QpStatus::Solved;
  }
  return solver_.solve(
      {hessian_, linear_, rows_.topRows(row_count_), rhs_.head(row_count_), lower_, upper_});
}

double fallback_slack_weight(FallbackPriority priority) {
  switch (priority) {
    case FallbackPriority::Hard: return kInfinity;
    case FallbackPriority::Static: return 1e6;
    case FallbackPriority::Moving: return 1e5;
    case FallbackPriority::Sweep: return 1e4;
    case FallbackPriority::Teammate: return 1e3;
  }
  return kInfinity;
}

double fallback_contact_weight(FallbackPriority priority) {
  return kContactOverMargin * fallback_slack_weight(priority);
}

double ComposedController::contact_cap(const RowInfo& info) const {
  // A yielding row's right-hand side is the back-off rate, not −share·γ·h: given up, it goes down
  // to the robot's half share of the pair's barrier at contact, h + Δ, as it stands now.
  if (info.yields) {
    return info.gate * (info.yield_rate + kPairShare * params_.robot_gain *
                                              std::max(0.0, info.h + info.contact_margin));
  }
  return info.gate * (info.rate_gain_per_s * info.contact_margin + info.yield_rate);
}

FallbackPriority ComposedController::fallback_priority(const RowInfo& info, double rhs) const {
  // A row whose barrier is above its whole safety margin (h ≥ the contact margin) stays hard:
  // braking keeps it with the margin to spare, and relaxing it could not help this step.
  if (info.level == RowLevel::Speed || rhs + contact_cap(info) <= kFallbackHardTolerance) {
    return FallbackPriority::Hard;
  }
  if (info.robot) return FallbackPriority::Teammate;
  if (info.swept) return FallbackPriority::Sweep;
  return info.moving && info.approach_mps > params_.fallback_slow_obstacle_mps
             ? FallbackPriority::Moving
             : FallbackPriority::Static;
}

bool ComposedController::solve_fallback(AgentOutput& out) {
  // Least-violating safe command over x = (u, slacks): the speed octagon, and every safety row
  // whose barrier is above its safety margin, stay hard. Each other safety row, normalised to m/s
  // by its gradient's norm, gets a margin slack of its own, 0 ≤ s ≤ the contact margin's share
  // (contact_cap), at its priority's weight; where the zero command violates even the barrier at
  // contact it also gets a contact slack, 10⁴ times heavier. So the fallback gives up safety
  // margins, by priority, before it lets anything come closer to contact than the CBF allows, and
  // u = 0 with the slacks at the violations is always feasible.
  fallback_hard_.clear();
  fallback_soft_.clear();
  int contact_slacks = 0;
  for (int r = 0; r < row_count_; ++r) {
    const RowInfo& info = row_info_[static_cast<std::size_t>(r)];
    if (info.level != RowLevel::Safety && info.level != RowLevel::Speed) continue;
    if (fallback_priority(info, rhs_[r]) == FallbackPriority::Hard) {
      fallback_hard_.push_back(r);
    } else {
      fallback_soft_.push_back(r);
      contact_slacks += rhs_[r] - contact_cap(info) > kFallbackHardTolerance ? 1 : 0;
    }
  }
  const int soft = static_cast<int>(fallback_soft_.size());
  const int n = 2 + soft + contact_slacks;
  const int m = static_cast<int>(fallback_hard_.size()) + soft;
  if (fallback_rows_.rows() < m || fallback_rows_.cols() < n) {
    const int rows = std::max(m, static_cast<int>(fallback_rows_.rows()));
    const int columns = std::max(n, static_cast<int>(fallback_rows_.cols()));
    fallback_rows_.resize(rows, columns);
    fallback_rhs_.resize(rows);
    fallback_hessian_.resize(columns, columns);
    fallback_linear_.resize(columns);
    fallback_lower_.resize(columns);
    fallback_upper_.resize(columns);
    fallback_solver_ = qp::DenseQpSolver(columns, rows);
  }
  auto a = fallback_rows_.topLeftCorner(m, n);
  a.setZero();
  auto hessian = fallback_hessian_.topLeftCorner(n, n);
  hessian.setZero();
  hessian(0, 0) = hessian(1, 1) = 2.0;
  auto linear = fallback_linear_.head(n);
  linear.setZero();
  linear.head<2>() = -2.0 * Eigen::Vector2d(nominal_);
  const double v = team_.max_speed_mps;
  auto lower = fallback_lower_.head(n);
  auto upper = fallback_upper_.head(n);
  lower.setZero();
  upper.setConstant(kInfinity);
  lower.head<2>().setConstant(-v);
  upper.head<2>().setConstant(v);
  int row = 0;
  for (const int r : fallback_hard_) {
    a(row, 0) = rows_(r, 0);
    a(row, 1) = rows_(r, 1);
    fallback_rhs_[row++] = rhs_[r];
  }
  int contact_column = 2 + soft;
  for (int k = 0; k < soft; ++k) {
    const int r = fallback_soft_[static_cast<std::size_t>(k)];
    const RowInfo& info = row_info_[static_cast<std::size_t>(r)];
    const FallbackPriority priority = fallback_priority(info, rhs_[r]);
    const double norm = std::max(rows_.row(r).head<2>().norm(), 1e-12);
    a(row, 0) = rows_(r, 0) / norm;
    a(row, 1) = rows_(r, 1) / norm;
    a(row, 2 + k) = 1.0;
    upper[2 + k] = contact_cap(info) / norm;
    hessian(2 + k, 2 + k) = 2.0 * fallback_slack_weight(priority);
    if (rhs_[r] - contact_cap(info) > kFallbackHardTolerance) {
      a(row, contact_column) = 1.0;
      hessian(contact_column, contact_column) = 2.0 * fallback_contact_weight(priority);
      ++contact_column;
    }
    fallback_rhs_[row++] = rhs_[r] / norm;
  }
  qp::QpStatus status =
      fallback_solver_.solve({hessian, linear, a, fallback_rhs_.head(m), lower, upper});
  // The speed rows are the last hard ones (build_rows adds them last); turned as in the main QP.
  const int speed_first = static_cast<int>(fallback_hard_.size()) - kSpeedRows;
  if (status == qp::QpStatus::Solved &&
      turn_speed_octagon_toward(
          Vec2(fallback_solver_.result().x[0], fallback_solver_.result().x[1]), v, fallback_rows_,
          fallback_rhs_, speed_first)) {
    status = fallback_solver_.solve({hessian, linear, a, fallback_rhs_.head(m), lower, upper});
  }
  if (status != qp::QpStatus::Solved) {
    out.command_mps.setZero();
    return false;
  }
  const std::vector<double>& x = fallback_solver_.result().x;
  out.command_mps = Vec2(x[0], x[1]);
  // The largest relaxation, as the barrier value it concedes: the row's shortfall at the command
  // (step() has set safety_slack_m to 0).
  for (int k = 0; k < soft; ++k) {
    const int r = fallback_soft_[static_cast<std::size_t>(k)];
    const RowInfo& info = row_info_[static_cast<std::size_t>(r)];
    const double shortfall = rhs_[r] - (rows_(r, 0) * x[0] + rows_(r, 1) * x[1]);
    const double gain = info.rate_gain_per_s > 0.0 ? info.rate_gain_per_s : 1.0;
    out.safety_slack_m = std::max(out.safety_slack_m, shortfall / (gain * info.gate));
  }
  return true;
}

void ComposedController::select_robot_rows(const AgentInput& in, double dt) {
  robot_rows_.clear();
  for (std::size_t k = 0; k < in.sensed_robots_m.size(); ++k) {
    const Vec2& other = in.sensed_robots_m[k];
    if (other.allFinite() && (position_ - other).norm() <= team_.communication_range_m) {
      robot_rows_.push_back(k);
    }
  }
  const auto cap = static_cast<std::size_t>(params_.max_robot_rows);
  // Without a control period yet (the first step) every robot keeps its row.
  if (cap == 0 || robot_rows_.size() <= cap || !(dt > 0.0)) return;
  const auto distance = [&](std::size_t k) { return (position_ - in.sensed_robots_m[k]).norm(); };
  // Closer than this, two robots at v_max could reach d_min within two control periods.
  const double guard_m = params_.robot_distance_m + 2.0 * 2.0 * team_.max_speed_mps * dt;
  std::stable_sort(robot_rows_.begin(), robot_rows_.end(),
                   [&](std::size_t a, std::size_t b) { return distance(a) < distance(b); });
  std::size_t keep = cap;
  while (keep < robot_rows_.size() && distance(robot_rows_[keep]) <= guard_m) ++keep;
  robot_rows_.resize(keep);
  std::sort(robot_rows_.begin(), robot_rows_.end());  // rows in the sensed order, as uncapped
}

double ComposedController::nominal_speed_cap_mps() const {
  return std::min(params_.nominal_speed_mps, team_.max_speed_mps);
}

bool ComposedController::still_obstacle_behind(const AgentInput& in, const Primitive& p) const {
  // h's gradient points away from the obstacle.
  return !p.info.robot &&
         in.obstacles[static_cast<std::size_t>(p.info.index)].velocity_mps.isZero() &&
         p.value.gradient.dot(bound_for() - position_) > 0.0;
}

bool ComposedController::obstacle_within_detour_reach(const AgentInput& in) const {
  const double cap = nominal_speed_cap_mps();
  return std::any_of(safety_.begin(), safety_.end(), [&](const Primitive& p) {
    if (p.info.robot || still_obstacle_behind(in, p)) return false;
    const double speed_mps =
        in.obstacles[static_cast<std::size_t>(p.info.index)].velocity_mps.norm();
    return p.info.h <= params_.detour_time_s * (cap + speed_mps);
  });
}

double ComposedController::detour_grid_inflation_m() const {
  return std::max(params_.robot_distance_m, team_.robot_radius_m);
}

bool ComposedController::plan_round_teammates(const AgentInput& in) {
  const Vec2 goal = bound_for();
  const double inflation_m = detour_grid_inflation_m();
  const geometry::Aabb box = geometry::Aabb::around({position_, goal});
  const Vec2 pad = Vec2::Constant(inflation_m + kTeammateDetourPadM);
  try {
    detour_grid_ = planning::OccupancyGrid(box.min_m - pad, box.max_m + pad, kTeammateDetourCellM,
                                           inflation_m, inflation_m);
  } catch (const Error&) {
    return false;  // too far to plan at this cell width: the freer side instead
  }
  // A teammate blocks within its centre distance: a square a cell across marks its centre's cell.
  const double half_cell_m = 0.5 * kTeammateDetourCellM;
  for (const Vec2& other : in.sensed_robots_m) {
    (void)detour_grid_.mark_outline(
        geometry::Polygon(
            {other + Vec2(-half_cell_m, -half_cell_m), other + Vec2(half_cell_m, -half_cell_m),
             other + Vec2(half_cell_m, half_cell_m), other + Vec2(-half_cell_m, half_cell_m)}),
        0);
  }
  for (const ObstacleEstimate& o : in.obstacles) {
    if (o.velocity_mps.isZero()) (void)detour_grid_.mark_outline(o.polygon, 0);
  }
  // A robot already within a teammate's centre distance leaves by the nearest free cell (a path
  // may otherwise run on through the blocked cells round its start, between the teammates).
  Vec2 start = position_;
  if (detour_grid_.blocked_at(start)) {
    double nearest_m2 = kInfinity;
    for (int i = 0; i < detour_grid_.columns() * detour_grid_.rows(); ++i) {
      const Vec2 centre = detour_grid_.centre_of(detour_grid_.cell_at(i));
      if (!detour_grid_.blocked(i) && (centre - position_).squaredNorm() < nearest_m2) {
        nearest_m2 = (centre - position_).squaredNorm();
        start = centre;
      }
    }
  }
  detour_ignore_near_m_ = (start - position_).norm() + kTeammateDetourCellM;
  if (detour_grid_.segment_free(position_, goal, detour_ignore_near_m_)) return false;  // no help
  std::optional<planning::GridPath> plan = planning::shortest_path(detour_grid_, start, goal);
  if (!plan) return false;
  detour_follower_.follow(std::move(*plan));
  return true;
}

Vec2 ComposedController::bound_for() const {
  return context_.decision.follow_path ? waypoint_ : team_.slot_goal(robot_);
}

Vec2 ComposedController::detour_heading(const AgentInput& in) {
  // A waypoint round the blockage on the freer side: of kDetourHeadings directions, prefer one the
  // safety rows allow at the nominal speed, then the one whose probe point (kDetourProbeM ahead)
  // sees most of the straight line to where the robot is bound free of obstacles and teammates,
  // then the one most toward it. Ties go to the lower index (deterministic). It is bound for the
  // path's waypoint where the tree has it follow a path (the straight line to the slot goal may
  // cross the very obstacle the path goes round, as the back wall of a trap), else for its slot
  // goal.
  collect_sight(in);
  const double cap = nominal_speed_cap_mps();
  const Vec2 goal = bound_for();
  const Vec2 goal_direction =
      (goal - position_).norm() > 1e-9 ? Vec2((goal - position_).normalized()) : Vec2::UnitX();
  Vec2 best = goal_direction;
  double best_score = -kInfinity;
  for (int k = 0; k < kDetourHeadings; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / kDetourHeadings;
    const Vec2 heading(std::cos(angle), std::sin(angle));
    bool allowed = true;
    for (const Primitive& p : safety_) {
      const barrier::CbfRow row = barrier::cbf_row(p.value, p.gain, p.share);
      allowed = allowed && row.a.dot(cap * heading) >= row.b - 1e-9;
    }
    const Vec2 probe = position_ + kDetourProbeM * heading;
    double sight = 1.0;
    for (const geometry::Polygon& polygon : sight_polygons_) {
      if (geometry::signed_distance(polygon, probe).distance_m < team_.robot_radius_m) sight = 0.0;
    }
    const Vec2 to_goal = goal - probe;
    if (sight > 0.0 && to_goal.norm() > 1e-9) {
      const auto hit =
          geometry::cast_ray(probe, to_goal, to_goal.norm(), sight_polygons_, sight_discs_);
      if (hit) sight = hit->distance_m / to_goal.norm();
    }
    const double score = (allowed ? 2.0 : 0.0) + sight + 0.5 * heading.dot(goal_direction);
    if (score > best_score + 1e-12) {
      best_score = score;
      best = heading;
    }
  }
  return best;
}

StepStatus ComposedController::step(const AgentInput& in, AgentOutput& out) {
  out.outbox.payload.clear();
  position_ = in.self.position_m;
  // With a caller's nominal velocity the controller filters it: see takes_nominal().
  const bool filtering = in.nominal_mps.has_value();
  if (!position_.allFinite() || !std::isfinite(in.time_s) ||
      (filtering && !in.nominal_mps->allFinite())) {
    out.command_mps.setZero();
    out.mode = to_string(context_.decision.mode);
    out.qp_status = qp::QpStatus::InvalidInput;
    return StepStatus::InvalidInput;
  }
  const double dt = last_time_s_ < 0.0 ? 0.0 : std::max(0.0, in.time_s - last_time_s_);
  last_time_s_ = in.time_s;
  read_inbox(in);

  // H1: obstacles (eqs. 7–11) and every sensed robot within R_c (eqs. 12–13, split share).
  const double radius = team_.robot_radius_m;
  safety_.clear();
  context_.time_s = in.time_s;
  context_.obstacle_clearance_m = kInfinity;
  context_.robot_clearance_m = kInfinity;
  context_.communication_range_m = team_.communication_range_m;
  context_.neighbor_pressed = false;
  context_.self_pressed = false;
  context_.decision = ModeDecision{};
  // A moving obstacle gives two rows: its barrier now (eq. 9), and the swept barrier that
  // anticipates it over dynamic_lookahead_s. The first still holds when the robot is already
  // inside the sweep, where the second only limits how fast it sinks.
  // An obstacle receding from the robot earns no credit: only ∂h/∂t ≤ 0 is kept, so a wrong
  // velocity estimate (a static wall whose pieces re-segment as the viewpoint moves) never lets
  // the robot close in faster than it could on a static obstacle.
  const auto add_obstacle = [&](std::size_t o, barrier::BarrierValue value, double gain,
                                bool moving, bool swept) {
    value.dh_dt = std::min(value.dh_dt, 0.0);
    const double approach_mps = -value.dh_dt / std::max(value.gradient.norm(), 1e-12);
    Primitive p{value,
                1.0,
                gain,
                1.0,
                {RowLevel::Safety, static_cast<int>(o), false, false, value.h, 1.0, swept, moving}};
    p.info.contact_margin = params_.obstacle_margin_m;
    p.info.approach_mps = approach_mps;
    context_.obstacle_clearance_m = std::min(context_.obstacle_clearance_m, value.h);
    safety_.push_back(p);
  };
  for (std::size_t o = 0; o < in.obstacles.size(); ++o) {
    const ObstacleEstimate& obstacle = in.obstacles[o];
    const bool moving = obstacle.velocity_mps.squaredNorm() > 0.0;
    // A mover faster than the robot may turn toward it at any time, and then the robot, backing
    // off at v_max, loses (v − v_max) per second: over the look-ahead that is kept as margin.
    const double outrun_m = std::max(0.0, obstacle.velocity_mps.norm() - team_.max_speed_mps) *
                            params_.dynamic_lookahead_s;
    const double clearance = radius + params_.obstacle_margin_m + obstacle.margin_m + outrun_m;
    const double gain = moving ? params_.dynamic_obstacle_gain : params_.static_obstacle_gain;
    const barrier::BarrierValue whole =
        barrier::obstacle_barrier(obstacle.polygon, obstacle.velocity_mps, position_, clearance);
    if (obstacle.polygon.is_convex() || whole.h + clearance <= 0.0) {
      add_obstacle(o, whole, gain, moving, false);
    } else {
      // Outside a non-convex polygon: one row per edge near enough to matter, so that both walls
      // of a notch hold (the polygon's own gradient sees only the nearest).
      const std::vector<Vec2>& v = obstacle.polygon.vertices();
      for (std::size_t e = 0; e < v.size(); ++e) {
        const barrier::BarrierValue edge = barrier::edge_barrier(
            v[e], v[(e + 1) % v.size()], obstacle.velocity_mps, position_, clearance);
        if (edge.h <= whole.h + kEdgeBandM) add_obstacle(o, edge, gain, moving, false);
      }
    }
    if (moving) {
      add_obstacle(o,
                   barrier::swept_obstacle_barrier(obstacle.polygon, obstacle.velocity_mps,
                                                   obstacle.acceleration_mps2, position_, clearance,
                                                   params_.dynamic_lookahead_s, sweep_scratch_),
                   gain, true, true);
    }
  }
  const double d_min = params_.robot_distance_m;
  const double range = team_.communication_range_m;
  // Split responsibility: half each, unless a teammate escaping a mover asks for room. Then a
  // robot that is not escaping itself, or escapes a lesser threat (a larger escape clearance),
  // yields: share 0, so it may not close in at all, and it backs off as fast as the escaper last
  // came toward it (from the escaper's beacon velocity), so that the escaper is not pinned against
  // it. The escaper takes the whole share with a teammate whose beacon says it yields and that
  // escapes nothing itself or a lesser threat (by that rule it yields to this robot); otherwise
  // it keeps half. Two robots escaping equal threats keep half each.
  bool yielding = false;
  // A beacon changes a share only if it escapes, or yields to this robot's escape: without one,
  // matching sensed robots to beacons is skipped.
  const bool beacons_matter = std::any_of(
      in.beacons.begin(), in.beacons.end(),
      [&](const control::Beacon& b) { return b.escaping || (escaping() && b.yielding); });
  select_robot_rows(in, dt);
  for (const std::size_t k : robot_rows_) {
    const Vec2& other = in.sensed_robots_m[k];
    double share = kPairShare;
    double gain = params_.robot_gain;
    double yield_rate = 0.0;
    bool yielding_to_it = false;
    barrier::BarrierValue value = barrier::pair_barrier(position_, other, d_min);
    if (const control::Beacon* beacon = beacons_matter ? beacon_of(in, other) : nullptr) {
      if (beacon->escaping && (!escaping() || beacon->escape_clearance_m < escape_clearance_m_)) {
        // ∇h·u ≥ max(0, the escaper's closing rate): gain 0 at full share keeps only the sweep.
        value = barrier::pair_barrier(position_, other, d_min, beacon->velocity_mps);
        value.dh_dt = std::min(value.dh_dt, 0.0);
        share = 1.0;
        gain = 0.0;
        yield_rate = -value.dh_dt;
        yielding = true;
        yielding_to_it = true;
      } else if (escaping() && beacon->yielding &&
                 (!beacon->escaping || beacon->escape_clearance_m > escape_clearance_m_)) {
        share = 1.0;
      }
    }
    Primitive p{value,
                2.0 * d_min,
                gain,
                share,
                {RowLevel::Safety, static_cast<int>(k), false, true, 0.0, 1.0}};
    p.info.h = p.value.h;
    p.info.contact_margin = std::max(0.0, d_min * d_min - 4.0 * radius * radius);
    p.info.yield_rate = yield_rate;
    p.info.yields = yielding_to_it;
    context_.robot_clearance_m =
        std::min(context_.robot_clearance_m, (position_ - other).norm() - d_min);
    safety_.push_back(p);
  }

  // H2: connectivity of graph edges heard recently, with the neighbour extrapolated to now.
  connectivity_.clear();
  const double link_range = range - params_.connectivity_margin_m;
  for (std::size_t k = 0; k < links_.size(); ++k) {
    const Link& link = links_[k];
    LinkState& state = link_states_[k];
    state = LinkState{};
    if (!link.heard) continue;
    state.age_s = in.time_s - link.stamp_s;
    const Vec2 neighbor = link.position_m + link.velocity_mps * state.age_s;
    state.offset_m = neighbor - position_;
    state.relative_velocity_mps = link.velocity_mps - in.self.velocity_mps;
    context_.neighbor_pressed = context_.neighbor_pressed || link.pressed;
    if (state.age_s > params_.neighbor_timeout_s) continue;
    Primitive p{barrier::connectivity_barrier(position_, neighbor, link_range),
                2.0 * link_range,
                params_.connectivity_gain,
                0.5,
                {RowLevel::Connectivity, link.neighbor, false, false, 0.0, 1.0}};
    p.info.h = p.value.h;
    connectivity_.push_back(p);
  }
  context_.links = link_states_;
  levels_[0] = compose(safety_);
  levels_[1] = compose(connectivity_);
  auto gate_of = [&](double h) {
    return barrier::smoothstep_gate(barrier::sigmoid_scale(h, params_.sigmoid_steepness_per_m),
                                    params_.gate_lower, params_.gate_upper);
  };
  gates_[0] = gate_of(levels_[0].h);
  gates_[1] = gate_of(levels_[1].h);

  // Guidance: the map, and the path where the straight line to the goal is occluded (a filter has
  // no goal of its own to guide to).
  const bool had_path = context_.path_available;
  if (!filtering) {
    update_map(in);
    update_guidance(in.time_s);
  }

  // Progress toward the slot goal (along the path where there is one), for the deadlock
  // predicate. During a detour the clock is frozen so that the detour mode persists; when it ends
  // the clock restarts, as it does when the robot starts or stops following a path. A robot within
  // ε_nom of its slot (or 2·progress_m, if more) is where the formation lets it be, not stalled:
  // a detour could only take it away.
  context_.goal_distance_m = (team_.slot_goal(robot_) - position_).norm();
  const double goal_distance =
      context_.path_available ? follower_.remaining_m(position_) : context_.goal_distance_m;
  const double arrived_m = std::max(2.0 * params_.progress_m, params_.tolerance_nominal_m);
  // A detour along a plan round teammates ends, too, once the goal is in view on that plan's grid.
  const bool detour_ended =
      detour_active_ &&
      (in.time_s >= detour_until_s_ ||
       (detour_follower_.active() &&
        detour_grid_.segment_free(position_, bound_for(), detour_ignore_near_m_)));
  if (detour_ended) {
    detour_active_ = false;
    detour_follower_.clear();
  }
  if (!detour_active_ &&
      (dt == 0.0 || detour_ended || had_path != context_.path_available ||
       goal_distance <= arrived_m || goal_distance < best_goal_distance_m_ - params_.progress_m)) {
    best_goal_distance_m_ = goal_distance;
    progress_time_s_ = in.time_s;
  }
  context_.time_without_progress_s = in.time_s - progress_time_s_;
  if (filtering) {  // the caller's velocity is the mission: never at its end, never stalled
    context_.goal_distance_m = kInfinity;
    context_.time_without_progress_s = 0.0;
  }

  // The tree picks the mode, the levels, the tolerance schedule and adds the CLF.
  (void)tree_.tick_once();
  if (filtering) {  // the levels and tolerances as the tree chose them, around the caller's u_nom
    ModeDecision& d = context_.decision;
    d.stop = false;
    d.clf = false;
    d.detour_allowed = false;
    d.follow_path = false;
    d.keep_right.active = false;
  }
  const ModeDecision& decision = context_.decision;
  // A formation member held by teammates alone, with no obstacle a detour could meet, does not
  // detour until it has stalled for teammate_detour_after_s: its formation rows and the CLF sort
  // the team out, and a detour would only take it from its slot and drag its neighbours after it;
  // a teammate parked at its own slot, though, holds it for good, and then it detours along a
  // path planned round the teammates (docs/composed.md, "Deadlock").
  const bool may_detour = decision.detour_allowed && !detour_active_;
  const Primitive* nearest = may_detour ? most_constraining() : nullptr;
  const bool held_by_teammates_only = nearest != nullptr && nearest->info.robot &&
                                      !links_.empty() && !obstacle_within_detour_reach(in);
  const bool held_for_long =
      held_by_teammates_only && context_.time_without_progress_s >= params_.teammate_detour_after_s;
  if (may_detour && (!held_by_teammates_only || held_for_long)) {
    // Blocked by a moving obstacle: follow its tangent on the side the goal leans to (it clears
    // itself, and its sweep changes side as it turns). Blocked by anything still: a waypoint on
    // the freer side.
    // Blocked by a teammate with no formation links to hold: round it on the right, as every
    // such robot does (a swap's roundabout); a formation member held by teammates alone for long
    // follows a plan round the teammates it senses, or takes the freer side where none helps.
    const bool teammate = nearest != nullptr && nearest->info.robot && links_.empty();
    detour_tangent_ =
        nearest != nullptr &&
        (teammate ||
         (!nearest->info.robot &&
          in.obstacles[static_cast<std::size_t>(nearest->info.index)].velocity_mps.squaredNorm() >
              0.0));
    if (teammate) {
      detour_sign_ = 1.0;
    } else if (detour_tangent_) {
      const Vec2 normal = nearest->value.gradient;
      const Vec2 to_goal = team_.slot_goal(robot_) - position_;
      const double lean = perp(normal).dot(to_goal);
      // Head-on, every robot turns the same way (counter-clockwise round the obstacle).
      detour_sign_ =
          std::abs(lean) > 0.1 * normal.norm() * to_goal.norm() && lean < 0.0 ? -1.0 : 1.0;
    }
    const double cap = nominal_speed_cap_mps();
    detour_until_s_ = in.time_s + params_.detour_time_s;
    if (!detour_tangent_) {
      if (held_for_long && plan_round_teammates(in)) {
        // Time to follow the plan at the nominal speed, with half as much again for its turns,
        // but no more than twice detour_time_s: the teammates it went round move on.
        detour_until_s_ =
            in.time_s + std::clamp(1.5 * detour_follower_.path().length_m() / cap,
                                   params_.detour_time_s, 2.0 * params_.detour_time_s);
      } else {
        detour_waypoint_ = position_ + params_.detour_time_s * cap * detour_heading(in);
      }
    }
    detour_active_ = true;
  }

  // Tolerances: integrate, agree with neighbours, then choose this step's rate.
  update_tolerances(dt);
  bool any_pressed = false;
  for (const Link& link : links_) any_pressed = any_pressed || link.pressed;
  any_pressed = any_pressed || context_.self_pressed;
  formation_.clear();
  const double formation_gain =
      decision.recovery_gain ? params_.formation_recovery_gain : params_.formation_gain;
  for (Link& link : links_) {
    const double rate = decision.tolerance_rate_mps;
    switch (decision.tolerance) {
      case TolerancePolicy::Hold: link.rate_mps = 0.0; break;
      case TolerancePolicy::Raise: {
        const bool pressed = !any_pressed || context_.self_pressed || link.pressed;
        link.rate_mps = pressed ? std::min(rate, (params_.tolerance_max_m - link.tolerance_m) /
                                                     kToleranceTimeConstantS)
                                : 0.0;
        break;
      }
      case TolerancePolicy::Lower:
        link.rate_mps = -std::min(
            rate, (link.tolerance_m - params_.tolerance_nominal_m) / kToleranceTimeConstantS);
        break;
    }
    if (!link.heard || in.time_s - link.stamp_s > params_.neighbor_timeout_s) continue;
    const Vec2 neighbor = link.position_m + link.velocity_mps * (in.time_s - link.stamp_s);
    // The tube's lower bound d_ij − ε_ij is dropped where it falls below d_min: there the H1
    // pair barrier is the tighter constraint.
    const bool lower_bound = link.desired_m - link.tolerance_m > params_.robot_distance_m;
    for (const bool upper : {true, false}) {
      if (!upper && !lower_bound) continue;
      const barrier::BarrierValue value =
          upper ? barrier::formation_upper_barrier(position_, neighbor, link.desired_m,
                                                   link.tolerance_m, link.rate_mps)
                : barrier::formation_lower_barrier(position_, neighbor, link.desired_m,
                                                   link.tolerance_m, link.rate_mps);
      formation_.push_back({value,
                            2.0 * link.desired_m,
                            formation_gain,
                            0.5,
                            {RowLevel::Formation, link.neighbor, upper, false, value.h, 1.0}});
    }
  }
  levels_[2] = compose(formation_);

  if (filtering) {
    nominal_ = *in.nominal_mps;
    if (const double speed = nominal_.norm(); speed > team_.max_speed_mps) {
      nominal_ *= team_.max_speed_mps / speed;
    }
  } else {
    plan_nominal();
    keep_right(in);
  }
  build_rows();
  linear_.setZero();
  linear_.head<2>() = -2.0 * Eigen::Vector2d(nominal_);
  qp::QpStatus status = solver_.solve(
      {hessian_, linear_, rows_.topRows(row_count_), rhs_.head(row_count_), lower_, upper_});
  if (status == qp::QpStatus::Solved) status = solve_at_full_speed();
  out.qp_status = status;
  out.qp_iterations = solver_.result().iterations;
  out.qp_rows = row_count_;
  out.mode = to_string(decision.mode);
  StepStatus result = StepStatus::Ok;
  out.safety_slack_m = 0.0;
  fallback_ = status != qp::QpStatus::Solved;
  if (!fallback_) {
    const std::vector<double>& x = solver_.result().x;
    for (int k = 0; k < kVariables; ++k) solution_[k] = x[static_cast<std::size_t>(k)];
    out.command_mps = Vec2(solution_[0], solution_[1]);
    context_.last_formation_slack = solution_[kFormationSlack];
  } else {
    solution_.setZero();
    (void)solve_fallback(out);
    result = StepStatus::SafeFallback;
  }
  // Escaping: inside a moving obstacle's margin or its sweep this step (a barrier below 0).
  escape_clearance_m_ = 0.0;
  for (const Primitive& p : safety_) {
    if (p.info.moving) escape_clearance_m_ = std::min(escape_clearance_m_, p.value.h);
  }
  yielding_ = yielding;
  write_outbox(out);
  return result;
}

const control::Beacon* ComposedController::beacon_of(const AgentInput& in, const Vec2& sensed_m) {
  const control::Beacon* best = nullptr;
  double best_m = kBeaconMatchM;
  for (const control::Beacon& beacon : in.beacons) {
    const double d = (beacon.position_at(in.time_s) - sensed_m).norm();
    if (d < best_m) {
      best_m = d;
      best = &beacon;
    }
  }
  return best;
}

void ComposedController::write_outbox(AgentOutput& out) const {
  out.outbox.escaping = escaping();
  out.outbox.yielding = yielding_;
  out.outbox.escape_clearance_m = escape_clearance_m_;
  std::vector<double>& p = out.outbox.payload;
  p.push_back(context_.self_pressed ? 1.0 : 0.0);
  p.push_back(static_cast<double>(links_.size()));
  for (const Link& link : links_) {
    p.push_back(link.neighbor);
    p.push_back(link.tolerance_m);
    p.push_back(link.rate_mps);
  }
}

void ComposedController::trace(StepTrace& out) const {
  auto value = [&](std::string name, double v) { out.values.emplace_back(std::move(name), v); };
  value("H1", levels_[0].h);
  value("H2", levels_[1].h);
  value("H3", levels_[2].h);
  value("gate_H2", gates_[0]);
  value("gate_H3", gates_[0] * gates_[1]);
  value("slack_connectivity", solution_[kConnectivitySlack]);
  value("slack_formation", solution_[kFormationSlack]);
  value("slack_clf", solution_[kClfSlack]);
  value("u_nom_x_mps", nominal_.x());
  value("u_nom_y_mps", nominal_.y());
  value("fallback", fallback_ ? 1.0 : 0.0);
  value("obstacle_clearance_m", context_.obstacle_clearance_m);
  value("time_without_progress_s", context_.time_without_progress_s);
  value("path_active", context_.decision.follow_path ? 1.0 : 0.0);
  value("clf_target_x_m", clf_target_.x());
  value("clf_target_y_m", clf_target_.y());
  for (const Link& link : links_) {
    value(fmt::format("tolerance_{}_m", link.neighbor), link.tolerance_m);
  }
  // The plan round teammates is held only while its detour lasts (cleared when the detour ends).
  value("teammate_plan_active", detour_follower_.active() ? 1.0 : 0.0);
  if (detour_follower_.active()) {
    out.path_m = detour_follower_.path().points_m;
  } else if (context_.decision.follow_path) {
    out.path_m = follower_.path().points_m;
  }
  const auto& multipliers = solver_.result().row_multipliers;
  for (int r = 0; r < row_count_; ++r) {
    const RowInfo& info = row_info_[static_cast<std::size_t>(r)];
    std::string label(to_string(info.level));
    if (info.level == RowLevel::Safety) {
      label += info.robot ? " robot" : info.swept ? " obstacle sweep" : " obstacle";
    }
    if (info.level == RowLevel::Formation) label += info.upper ? " upper" : " lower";
    if (info.index >= 0) label += fmt::format(" {}", info.index);
    const double multiplier =
        !fallback_ && static_cast<std::size_t>(r) < multipliers.size() ? multipliers[r] : 0.0;
    out.rows.push_back({std::move(label), info.h, info.gate, multiplier});
  }
}

}  // namespace safeform::control
