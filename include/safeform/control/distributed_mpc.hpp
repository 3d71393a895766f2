#pragma once
/// @file
/// Baseline (iii) of the paper: a distributed formation MPC after [18], reconstructed as
/// ../shared/design/baselines.md §3 specifies (the cited code is not public). Each robot plans
/// its own inputs u_0..u_{N−1} over a horizon of N steps of Ts with the single-integrator model
/// p_{k+1} = p_k + Ts u_k, condensed to one dense QP over U = (u_0..u_{N−1}) and two slacks ≥ 0,
/// s_r shared by the robot rows and s_o by the obstacle rows (s below):
///
///     min Σ_k q_k ‖p_k − r‖² + w_f Σ_j Σ_k ‖p_k − p̂_{j,k} − δ_ij‖²
///         + Σ_k (R ‖u_k‖² + S ‖u_k − u_{k−1}‖²) + Σ_s (ρ s² + ρ₁ s)
///     s.t. |u_k|∞ ≤ v_max and u_k inside the octagon inscribed in ‖u‖ ≤ v_max
///          ‖p_k − p̂_{i,k}‖∞ ≤ μ                                   (compatibility, optional)
///          n_kᵀ (p_k − m_k) ≥ D_s/2 − s                          (each robot j, split share)
///          sd(p̄_k) + n_kᵀ (p_k − p̄_k) ≥ r_s − s                   (each obstacle, distance form)
///       or h_{k+1} ≥ (1 − g) h_k − s, h the same linearisation       (discrete-time CBF form)
///
/// with r the robot's slot goal, q_k = 1 and P = 10 added at k = N (terminal cost), δ_ij the slot
/// offset to neighbour j, p̂_{j,k} neighbour j's previous plan shifted one step (received in its
/// message), n_k and m_k the unit normal and midpoint between the two robots' assumed positions,
/// p̄_k this robot's shifted previous plan (the linearisation point), and obstacles predicted along
/// their estimated velocity. The previous active set, shifted, warm-starts the solve. Fallbacks:
/// the shifted previous plan, then u = 0. The plan (p_1..p_N) travels in the robot's message.
#include <string_view>
#include <vector>

#include "safeform/control/controller.hpp"
#include "safeform/qp/dense_qp.hpp"

namespace safeform::control {

/// The longest MPC horizon accepted (`horizon_steps`): its dense QP has 2N variables and about 12N
/// rows.
inline constexpr int kMaxHorizonSteps = 200;

/// Parameters of DistributedMpc (defaults: baselines.md §3).
struct DistributedMpcParams {
  int horizon_steps = 15;            ///< N, 1..kMaxHorizonSteps
  double step_s = 0.1;               ///< Ts; the scenario loader sets it to dt_s [s], > 0
  double tracking_weight = 1.0;      ///< Q (times the identity), > 0
  double formation_weight = 2.0;     ///< w_f, ≥ 0
  double input_weight = 0.1;         ///< R (times the identity), ≥ 0
  double rate_weight = 0.5;          ///< S (times the identity), ≥ 0
  double terminal_weight = 10.0;     ///< P added at the last step, ≥ 0
  double robot_distance_m = 0.1;     ///< D_s, centre-to-centre distance kept [m], > 0
  double obstacle_margin_m = 0.08;   ///< gap kept between footprint and obstacle [m], ≥ 0
  bool discrete_cbf = false;         ///< obstacle rows in the discrete-time CBF form
  double cbf_decay = 0.3;            ///< g of h_{k+1} ≥ (1 − g) h_k, in (0, 1]
  double compatibility_m = 0.0;      ///< μ of the compatibility rows; 0 disables them [m], ≥ 0
  double slack_weight = 1e4;         ///< ρ, > 0
  double slack_linear_weight = 1e4;  ///< ρ₁, ≥ 0

  /// Calls v(name, field) for every field, in declaration order (scenario files, the CLI).
  template <class Visitor>
  void visit(Visitor&& v) {
    v("horizon_steps", horizon_steps);
    v("step_s", step_s);
    v("tracking_weight", tracking_weight);
    v("formation_weight", formation_weight);
    v("input_weight", input_weight);
    v("rate_weight", rate_weight);
    v("terminal_weight", terminal_weight);
    v("robot_distance_m", robot_distance_m);
    v("obstacle_margin_m", obstacle_margin_m);
    v("discrete_cbf", discrete_cbf);
    v("cbf_decay", cbf_decay);
    v("compatibility_m", compatibility_m);
    v("slack_weight", slack_weight);
    v("slack_linear_weight", slack_linear_weight);
  }

  /// @throws safeform::Error naming the first field out of range.
  void validate() const;
};

/// The distributed formation MPC baseline for one robot.
class DistributedMpc final : public Controller {
 public:
  /// @throws safeform::Error if the parameters are invalid or robot is not in the team.
  DistributedMpc(int robot, TeamSpec team, DistributedMpcParams params = {});

  [[nodiscard]] StepStatus step(const AgentInput& in, AgentOutput& out) override;
  void reset() override;
  void trace(StepTrace& out) const override;
  [[nodiscard]] std::string_view name() const override { return "distributed_mpc"; }

  /// The last step's QP rows (A of A x ≥ b over x = (U, s_r, s_o)), for inspection and tests.
  [[nodiscard]] const qp::RowMatrix& rows() const { return rows_; }
  /// Right-hand sides of the last step's rows.
  [[nodiscard]] const Eigen::VectorXd& rhs() const { return rhs_; }
  /// Rows used by the last step.
  [[nodiscard]] int row_count() const { return row_count_; }
  /// The current plan's positions p_1..p_N, stacked (x, y) [m].
  [[nodiscard]] const Eigen::VectorXd& plan_m() const { return plan_; }
  /// The larger slack of the last solve (0 when no softened row was needed) [m].
  [[nodiscard]] double slack_m() const { return slack_; }

 private:
  /// Writes the stacked positions p_1..p_N that `inputs` reach from `start` into `positions`
  /// (sized 2N).
  void rollout(const Vec2& start, const Eigen::VectorXd& inputs, Eigen::VectorXd& positions) const;
  void ensure_rows(Eigen::Index rows);
  /// Adds the row aᵀp_k ≥ b − s over x = (U, s_robots, s_obstacles), p_k = p_0 + Ts Σ_{l<k} u_l
  /// (k ≥ 1), with s the variable in column `slack` (−1: a hard row).
  void add_position_row(Eigen::Index k, const Vec2& a, double b, Eigen::Index slack);

  int robot_;
  TeamSpec team_;
  DistributedMpcParams params_;
  Eigen::Index horizon_;
  qp::DenseQpSolver solver_;
  qp::RowMatrix rows_;
  Eigen::VectorXd rhs_;
  Eigen::MatrixXd hessian_;
  Eigen::VectorXd linear_;
  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  Eigen::VectorXd inputs_;      // the plan U
  Eigen::VectorXd plan_;        // its positions
  Eigen::VectorXd shifted_;     // the previous plan's inputs shifted one step
  Eigen::VectorXd assumed_;     // their positions: this step's linearisation points p̄_1..p̄_N
  std::vector<double> weight_;  // W_k of the position cost, k = 0..N
  std::vector<Vec2> target_;    // its target T_k
  Vec2 start_ = Vec2::Zero();
  Vec2 last_command_ = Vec2::Zero();
  std::vector<qp::QpConstraint> warm_start_;
  bool has_plan_ = false;
  int fallback_steps_ = 0;  // consecutive steps run on the shifted plan
  int row_count_ = 0;
  double slack_ = 0.0;
};

}  // namespace safeform::control
