#pragma once
/// @file
/// The paper's controller (§IV, eq. 22, Algorithm 1): a composed CBF-CLF-QP per robot whose active
/// need levels, formation tolerances and nominal velocity are chosen each step by a behavior tree
/// loaded from BehaviorTree.CPP v4 XML (trees/formation.xml by default). docs/composed.md gives
/// the full derivation; in short, with x = (u, δ₂, δ₃, δ_clf):
///
///     min ‖u − u_nom‖² + κ₂δ₂² + κ₃δ₃² + κ_clf·δ_clf²
///     s.t. H1 (hard):  ∇hᵀu ≥ share·(−γh − ∂h/∂t)        for every obstacle and sensed robot
///          H2:         Φ₁·(∇hᵀu − b) + δ₂ ≥ 0              connectivity of graph edges
///          H3:         Φ₁Φ₂·(∇hᵀu − b) + δ₃ ≥ 0            formation tube (d_ij ± ε_ij(t))
///          CLF:        −∇Vᵀu + δ_clf ≥ α·V,  V = ‖p − p_goal,i‖²
///          octagon inside ‖u‖ ≤ v_max (turned to put a vertex along the answer);  δ ≥ 0
///
/// Φ_ℓ = smoothstep(H̃_ℓ) of the sigmoid-scaled log-sum-exp composition H_ℓ of the level's
/// primitives (eq. 21). Pair-type rows (robots, connectivity, formation) use the split
/// responsibility share = ½. With `compose_rows` each level is one composed row instead of one row
/// per primitive. An infeasible QP falls back to the least-violating safe command, reported as
/// SafeFallback: first with the teammate rows kept hard and the obstacle rows relaxed by one
/// margin slack per row within its safety margin, weighted by priority (static obstacle > moving
/// obstacle > its sweep > teammate), and a far heavier contact slack where even the barrier at
/// contact is violated by the zero command.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "safeform/barrier/barrier.hpp"
#include "safeform/behavior/factory.hpp"
#include "safeform/control/composed_nodes.hpp"
#include "safeform/control/controller.hpp"
#include "safeform/geometry/raycast.hpp"
#include "safeform/planning/grid_search.hpp"
#include "safeform/planning/occupancy_grid.hpp"
#include "safeform/qp/dense_qp.hpp"

namespace safeform::control {

/// Parameters of ComposedController (the `controllers: composed:` block of a scenario).
/// Thresholds of the mode logic are ports in the tree file, not here.
struct ComposedParams {
  double robot_distance_m = 0.15;      ///< d_min between robot centres (eq. 12) [m], > 0
  double robot_gain = 2.0;             ///< γ_col of eq. 13 [1/s], > 0
  double obstacle_margin_m = 0.08;     ///< d_safe kept between footprint and obstacle [m], ≥ 0
  double static_obstacle_gain = 2.0;   ///< γ_stat of eq. 8 [1/s], > 0
  double dynamic_obstacle_gain = 2.0;  ///< γ_dyn of eq. 11 [1/s], > 0
  /// Moving obstacles are kept clear of the region they sweep over this horizon
  /// (barrier::swept_obstacle_barrier); 0 gives the paper's eq. 9 exactly [s], ≥ 0.
  double dynamic_lookahead_s = 1.5;
  /// A fallback gives up the barrier of an obstacle estimated to approach the robot slower than
  /// this (or to recede) last, with the static obstacles': the robot can always keep clear of it,
  /// and a static wall that lidar sees drifting (occluded in part) is not fled into for a faster
  /// threat [m/s], ≥ 0.
  double fallback_slow_obstacle_mps = 0.06;
  double connectivity_margin_m = 0.1;      ///< links are kept within R_c − this [m], ≥ 0
  double connectivity_gain = 2.0;          ///< γ of the connectivity rows [1/s], > 0
  double connectivity_slack_weight = 1e5;  ///< κ₂, > formation_slack_weight
  double tolerance_nominal_m = 0.05;       ///< ε_nom of every edge [m], > 0
  double tolerance_max_m = 0.2;            ///< ε_max [m], ≥ ε_nom
  double formation_gain = 30.0;            ///< γ_f,base of eqs. 17–18 [1/s], > 0
  double formation_recovery_gain = 100.0;  ///< γ_f,rec, used in RecoveryMode [1/s], > 0
  double formation_slack_weight = 1e3;     ///< κ₃, > clf_slack_weight
  double clf_slack_weight = 15.0;          ///< ε_clf, penalty of δ_clf² (the paper's value), > 0
  double nominal_gain = 1.0;               ///< K of u_nom = K (p_goal,i − p) [1/s], > 0
  double nominal_speed_mps = 0.2;  ///< saturation of u_nom (≤ v_max is enforced) [m/s], > 0
  bool compose_rows = false;       ///< one log-sum-exp row per level instead of per primitive
  double sharpness_per_m = 20.0;   ///< k of the log-sum-exp AND [1/m], > 0
  double sigmoid_steepness_per_m = 20.0;  ///< w of eq. 21 [1/m], > 0
  double gate_lower = -0.05;              ///< a_φ of the smoothstep gate, < 0
  double gate_upper = 0.2;                ///< b_φ of the smoothstep gate, > 0
  double progress_m = 0.01;    ///< goal-distance decrease that counts as progress [m], > 0
  double detour_time_s = 4.0;  ///< how long a detour lasts once started [s], > 0
  /// A formation member held by teammates alone detours only after this long without progress,
  /// where others detour after the tree's `detour_after_s` [s], ≥ 0.
  double teammate_detour_after_s = 6.0;
  double neighbor_timeout_s = 1.0;  ///< links unheard for longer get no H2/H3 rows [s], > 0
  double map_cell_m = 0.04;         ///< cell width of the robot's guidance map [m], > 0
  /// The map covers the box round the robot's first position, its slot goal and the prior map,
  /// grown by this on every side [m], > 0.
  double map_padding_m = 2.0;
  /// Mapped cells this close to the robot that nothing it perceives covers any more are cleared
  /// (a prior map's extra obstacle, a stale memory) [m], ≥ 0.
  double map_clear_range_m = 1.0;
  double path_clearance_m = 0.02;  ///< paths keep robot radius + this from mapped outlines [m], ≥ 0
  /// Paths keep robot radius + this where there is room (planning::kNearCellCost) [m],
  /// ≥ path_clearance_m.
  double path_preferred_clearance_m = 0.15;
  double path_lookahead_m = 0.6;  ///< the waypoint is at most this far along the path [m], > 0
  double replan_period_s = 1.0;   ///< a changed map is replanned at most this often [s], > 0
  std::string tree_file;          ///< behavior-tree XML; empty = built-in trees/formation.xml
  int reserved_rows = 64;         ///< QP rows sized up front (grows on demand), 0..kMaxReservedRows
  /// Collision rows for at most this many sensed robots, the nearest (0: no cap), as ORCA's
  /// maxNeighbors; a robot that could reach d_min within two control periods at v_max each
  /// always gets its row, whatever the cap.
  int max_robot_rows = 0;

  /// Calls v(name, field) for every field, in declaration order (scenario files, the CLI).
  template <class Visitor>
  void visit(Visitor&& v) {
    v("robot_distance_m", robot_distance_m);
    v("robot_gain", robot_gain);
    v("obstacle_margin_m", obstacle_margin_m);
    v("static_obstacle_gain", static_obstacle_gain);
    v("dynamic_obstacle_gain", dynamic_obstacle_gain);
    v("dynamic_lookahead_s", dynamic_lookahead_s);
    v("fallback_slow_obstacle_mps", fallback_slow_obstacle_mps);
    v("connectivity_margin_m", connectivity_margin_m);
    v("connectivity_gain", connectivity_gain);
    v("connectivity_slack_weight", connectivity_slack_weight);
    v("tolerance_nominal_m", tolerance_nominal_m);
    v("tolerance_max_m", tolerance_max_m);
    v("formation_gain", formation_gain);
    v("formation_recovery_gain", formation_recovery_gain);
    v("formation_slack_weight", formation_slack_weight);
    v("clf_slack_weight", clf_slack_weight);
    v("nominal_gain", nominal_gain);
    v("nominal_speed_mps", nominal_speed_mps);
    v("compose_rows", compose_rows);
    v("sharpness_per_m", sharpness_per_m);
    v("sigmoid_steepness_per_m", sigmoid_steepness_per_m);
    v("gate_lower", gate_lower);
    v("gate_upper", gate_upper);
    v("progress_m", progress_m);
    v("detour_time_s", detour_time_s);
    v("teammate_detour_after_s", teammate_detour_after_s);
    v("neighbor_timeout_s", neighbor_timeout_s);
    v("map_cell_m", map_cell_m);
    v("map_padding_m", map_padding_m);
    v("map_clear_range_m", map_clear_range_m);
    v("path_clearance_m", path_clearance_m);
    v("path_preferred_clearance_m", path_preferred_clearance_m);
    v("path_lookahead_m", path_lookahead_m);
    v("replan_period_s", replan_period_s);
    v("tree_file", tree_file);
    v("reserved_rows", reserved_rows);
    v("max_robot_rows", max_robot_rows);
  }

  /// @throws safeform::Error naming the first field out of range.
  void validate() const;
};

/// Which level a QP row belongs to (for traces and tests).
enum class RowLevel : std::uint8_t { Safety, Connectivity, Formation, Goal, Speed };

/// Stable name of a level: "safety", "connectivity", "formation", "goal", "speed".
[[nodiscard]] std::string_view to_string(RowLevel level);

/// One row of the last step's QP, for traces and tests.
struct RowInfo {
  RowLevel level = RowLevel::Safety;  ///< need level
  int index = -1;  ///< obstacle / sensed robot / neighbour index, −1 for composed or speed rows
  bool upper = false;   ///< formation rows: the upper (stretch) barrier
  bool robot = false;   ///< safety rows: a teammate (index into sensed robots), not an obstacle
  double h = 0.0;       ///< the primitive's (or composition's) value
  double gate = 1.0;    ///< Π Φ applied to the row
  bool swept = false;   ///< safety rows: the swept (anticipating) barrier of a moving obstacle
  bool moving = false;  ///< safety rows: of a moving obstacle (its barrier now or its sweep)
  /// Safety rows of an obstacle: how fast its estimated motion closes the barrier, −∂h/∂t per
  /// ‖∇h‖, 0 for one that recedes [m/s].
  double approach_mps = 0.0;
  double rate_gain_per_s = 0.0;  ///< share·γ of the row: a slack s [m/s] concedes s / this of h
  /// Safety rows: how far h is above the same barrier at contact (d_safe for an obstacle,
  /// d_min² − (2r)² for a teammate), in h's units. A fallback relaxes the row by at most this,
  /// so it gives up the safety margin but never approaches contact faster than the CBF allows.
  double contact_margin = 0.0;
  /// Teammate rows of a robot that yields: the escaper's closing rate it backs off at (the row's
  /// right-hand side).
  double yield_rate = 0.0;
  /// Teammate rows of a robot that yields (share 0 of the pair). A fallback may give up the yield,
  /// last of all, down to the robot's half share of the pair's barrier at contact: a robot that
  /// yields while it flees a mover of its own is not held in that mover's way.
  bool yields = false;
};

/// What an infeasible step's fallback relaxes, most protected first (docs/composed.md).
enum class FallbackPriority : std::uint8_t {
  Hard,      ///< the speed bound, or a row whose barrier is above its whole safety margin
  Static,    ///< a static, receding or slowly approaching obstacle's row within its margin
  Moving,    ///< a faster moving obstacle's barrier now, within its margin
  Sweep,     ///< a moving obstacle's swept barrier, within its margin
  Teammate,  ///< a teammate pair row within its margin
};

/// The weight of a relaxed row's margin slack [per (m/s)²] in the fallback QP for each
/// priority; each is 10× the next, so a lower priority yields first. Hard rows have none.
[[nodiscard]] double fallback_slack_weight(FallbackPriority priority);

/// The weight of a row's contact slack, used only where the zero command violates even the row's
/// barrier at contact: 10⁴ × its margin weight, so every margin is given up before any contact.
[[nodiscard]] double fallback_contact_weight(FallbackPriority priority);

/// The composed CBF-CLF-QP controller of one robot.
class ComposedController final : public Controller {
 public:
  /// @throws safeform::Error if the parameters or the team are invalid, or the tree file does not
  ///         load (its message names the file and line).
  ComposedController(int robot, TeamSpec team, ComposedParams params = {});
  ~ComposedController() override;

  [[nodiscard]] StepStatus step(const AgentInput& in, AgentOutput& out) override;
  void reset() override;
  [[nodiscard]] std::string_view name() const override { return "composed"; }
  void trace(StepTrace& out) const override;
  [[nodiscard]] double formation_tolerance_m(int neighbor) const override;
  /// True: given AgentInput::nominal_mps (saturated at v_max) it filters that instead of planning
  /// its own. The tree picks the mode, the levels and the tolerances as ever, but with no goal of
  /// its own: no goal CLF row, no termination or deadlock mode, no guidance, detour or keep-right
  /// rule; H1 safety, H2 connectivity and H3 formation rows hold the caller's velocity.
  [[nodiscard]] bool takes_nominal() const override { return true; }

  /// The mode chosen in the last step.
  [[nodiscard]] ComposedMode mode() const { return context_.decision.mode; }
  /// The decision of the last step.
  [[nodiscard]] const ModeDecision& decision() const { return context_.decision; }
  /// The priority a row of the last step (its info and right-hand side) has in a fallback.
  [[nodiscard]] FallbackPriority fallback_priority(const RowInfo& info, double rhs) const;
  /// How far a fallback may relax a row before it reaches the row's barrier at contact, in the
  /// row's right-hand-side units: gate·share·γ·contact_margin (for a yielding row, its yield rate
  /// plus gate·½γ·contact_margin).
  [[nodiscard]] double contact_cap(const RowInfo& info) const;
  /// The QP rows of the last step (A of A x ≥ b, x = (u, δ₂, δ₃, δ_clf)).
  [[nodiscard]] Eigen::Ref<const qp::RowMatrix> rows() const { return rows_.topRows(row_count_); }
  /// Right-hand sides of the last step's rows.
  [[nodiscard]] Eigen::Ref<const Eigen::VectorXd> rhs() const { return rhs_.head(row_count_); }
  /// What each row of the last step is.
  [[nodiscard]] const std::vector<RowInfo>& row_info() const { return row_info_; }
  /// The QP solution of the last step (u, δ₂, δ₃, δ_clf); zero after a fallback.
  [[nodiscard]] const Eigen::VectorXd& solution() const { return solution_; }
  /// The nominal velocity of the last step [m/s].
  [[nodiscard]] const Vec2& nominal_mps() const { return nominal_; }
  /// Composed level values H₁, H₂, H₃ of the last step (+∞ for an empty level) [m].
  [[nodiscard]] std::array<double, 3> level_values() const {
    return {levels_[0].h, levels_[1].h, levels_[2].h};
  }
  /// The behavior tree (for inspection).
  [[nodiscard]] const behavior::Tree& tree() const { return tree_; }
  /// The robot's guidance map (empty until it has seen a static obstacle or has a prior map).
  [[nodiscard]] const planning::OccupancyGrid& map() const { return map_; }
  /// The path the robot follows (inactive while the straight line to its slot goal is clear).
  [[nodiscard]] const planning::PathFollower& path() const { return follower_; }
  /// The point u_nom and the CLF aimed at in the last step [m].
  [[nodiscard]] const Vec2& clf_target_m() const { return clf_target_; }

 private:
  struct Link;
  struct Primitive {
    barrier::BarrierValue value;  // in its natural units (m or m²)
    double scale = 1.0;           // divides it to metres for composition and gating
    double gain = 1.0;
    double share = 1.0;
    RowInfo info;
  };

  void read_inbox(const AgentInput& in);
  void update_tolerances(double dt_s);
  void build_rows();
  void keep_right(const AgentInput& in);
  void add_level_rows(const std::vector<Primitive>& level, const barrier::BarrierValue& composed,
                      int slack_column, double gate, double composed_gain);
  /// The safety primitive with the smallest h in metres (null when there is none).
  [[nodiscard]] const Primitive* most_constraining() const;
  void add_row(const barrier::CbfRow& row, int slack_column, double gate, const RowInfo& info);
  void plan_nominal();
  /// Marks the static obstacles perceived this step on the map and clears what they no longer
  /// cover nearby; creates the map on the first step that needs one.
  void update_map(const AgentInput& in);
  /// Decides whether the goal is occluded, replans when needed and picks this step's waypoint.
  void update_guidance(double time_s);
  /// Fills sight_polygons_ and sight_discs_ with what blocks the robot's view: the perceived
  /// obstacles and the sensed teammates.
  void collect_sight(const AgentInput& in);
  [[nodiscard]] Vec2 detour_heading(const AgentInput& in);
  /// Whether an obstacle (a safety row's) lies within a detour's reach: within what the robot
  /// covers in detour_time_s at its nominal speed plus what the obstacle covers at its estimated
  /// speed. A still obstacle behind the robot (away from where it is bound) does not count.
  [[nodiscard]] bool obstacle_within_detour_reach(const AgentInput& in) const;
  /// Whether safety primitive `p` is a still obstacle's behind the robot: its gradient (away
  /// from the obstacle) points toward where the robot is bound.
  [[nodiscard]] bool still_obstacle_behind(const AgentInput& in, const Primitive& p) const;
  /// A formation member held by teammates alone for teammate_detour_after_s: plans a detour
  /// round the sensed teammates and the still obstacles it perceives (each blocking within
  /// detour_grid_inflation_m of its centre or outline) to where it is bound, on a grid of its
  /// own. False, and nothing held, where there is no such path or where the straight line is
  /// already clear on that grid.
  bool plan_round_teammates(const AgentInput& in);
  /// How far from a teammate's centre (or an obstacle's outline) the plan round teammates keeps
  /// the robot: the larger of robot_distance_m and the robot radius [m].
  [[nodiscard]] double detour_grid_inflation_m() const;
  /// Where the robot is bound this step: the path's waypoint while it follows one, else its slot
  /// goal.
  [[nodiscard]] Vec2 bound_for() const;
  /// u_nom's saturation, and a detour's speed: nominal_speed_mps, at most v_max [m/s].
  [[nodiscard]] double nominal_speed_cap_mps() const;
  [[nodiscard]] bool solve_fallback(AgentOutput& out);
  /// After a solved QP held by the speed octagon: turns the octagon to put a vertex along the
  /// answer and solves again (the speed rows are the last kSpeedFaces rows).
  [[nodiscard]] qp::QpStatus solve_at_full_speed();
  void write_outbox(AgentOutput& out) const;
  /// The beacon heard from the teammate sensed at `sensed_m` (nearest within kBeaconMatchM of its
  /// extrapolated position), or null.
  [[nodiscard]] static const control::Beacon* beacon_of(const AgentInput& in, const Vec2& sensed_m);
  // Sets robot_rows_ to the sensed robots that get a collision row (ComposedParams::
  // max_robot_rows), in increasing index order; dt is the control period just past [s], 0 at first.
  void select_robot_rows(const AgentInput& in, double dt);
  /// The level's log-sum-exp AND of its primitives brought to metres.
  [[nodiscard]] barrier::BarrierValue compose(const std::vector<Primitive>& level);

  int robot_;
  TeamSpec team_;
  planning::OccupancyGrid map_;
  planning::PathFollower follower_;
  planning::OccupancyGrid detour_grid_;     // the grid of the plan round teammates
  planning::PathFollower detour_follower_;  // that plan, while a detour follows one
  double detour_ignore_near_m_ = 0.0;       // from the robot to where that plan starts, + a cell
  std::uint32_t map_stamp_ = 0;             // steps since reset: when map cells were last seen
  long planned_version_ = -1;               // map version of the last plan (−1: none)
  double planned_at_s_ = 0.0;               // and its time
  Vec2 waypoint_ = Vec2::Zero();
  ComposedParams params_;
  ComposedStepContext context_;
  behavior::Factory factory_;
  behavior::Tree tree_;
  std::vector<Link> links_;
  std::vector<LinkState> link_states_;
  std::vector<Primitive> safety_, connectivity_, formation_;
  std::vector<barrier::BarrierValue> scratch_;
  std::vector<geometry::Polygon> sight_polygons_;  // collect_sight's, for the map and the detour
  barrier::SweepScratch sweep_scratch_;            // the movers' swept regions' buffers
  std::vector<geometry::Disc> sight_discs_;
  std::uint32_t sight_stamp_ = 0;  // the map stamp the map's sight lists were collected at
  qp::DenseQpSolver solver_;
  qp::DenseQpSolver fallback_solver_;
  qp::RowMatrix fallback_rows_;  // solve_fallback's workspace, grown on demand
  Eigen::VectorXd fallback_rhs_;
  Eigen::MatrixXd fallback_hessian_;
  Eigen::VectorXd fallback_linear_, fallback_lower_, fallback_upper_;
  std::vector<int> fallback_hard_;  // rows of rows_ the fallback keeps hard
  std::vector<int> fallback_soft_;  // rows of rows_ that get a slack, in slack order
  qp::RowMatrix rows_;
  Eigen::VectorXd rhs_;
  Eigen::MatrixXd hessian_;
  Eigen::VectorXd linear_;
  Eigen::VectorXd lower_, upper_;
  Eigen::VectorXd solution_;
  std::vector<RowInfo> row_info_;
  int row_count_ = 0;
  std::vector<std::size_t> robot_rows_;  // sensed robots with a collision row this step
  Vec2 position_ = Vec2::Zero();
  Vec2 nominal_ = Vec2::Zero();
  Vec2 clf_target_ = Vec2::Zero();
  std::array<barrier::BarrierValue, 3> levels_{};  // H₁, H₂, H₃ of the last step
  std::array<double, 2> gates_{};
  double last_time_s_ = -1.0;
  double best_goal_distance_m_ = 0.0;
  double progress_time_s_ = 0.0;
  double detour_until_s_ = -1.0;
  Vec2 detour_waypoint_ = Vec2::Zero();
  double detour_sign_ = 1.0;
  bool detour_tangent_ = false;
  bool detour_active_ = false;
  bool fallback_ = false;
  // The smallest moving-obstacle barrier of the last step [m], 0 when none is below 0; below 0
  // the robot escapes (inside a mover's margin or sweep) and asks teammates for room.
  double escape_clearance_m_ = 0.0;
  [[nodiscard]] bool escaping() const { return escape_clearance_m_ < 0.0; }
  bool yielding_ = false;  // made room for an escaping teammate this step
};

}  // namespace safeform::control
