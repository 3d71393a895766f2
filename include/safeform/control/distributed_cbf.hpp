#pragma once
/// @file
/// Baseline (ii) of the paper: a distributed CBF safety filter with no formation term
/// (../shared/design/baselines.md §2, Robotarium barrier-certificate conventions).
///
///     min ‖u − u_nom‖²  s.t.  2 p_ijᵀ u ≥ −(γ/2)·h_ij³,  h_ij = ‖p_ij‖² − D_s²   (each neighbour
///     j)
///                             n_oᵀ u ≥ −γ_o·h_o,       h_o = sd(p, P_o) − r − d_o − m_o  (each
///                             obstacle o) a_kᵀ u ≤ v_max cos(π/8)   (octagon inside ‖u‖ ≤ v_max)
///
/// with p_ij = p_i − p_j, r the robot radius, d_o the obstacle margin, m_o the estimate's own
/// uncertainty margin, and u_nom = K (g_i − p_i) saturated at `nominal_speed_mps`. Obstacles are
/// treated as fixed at their current pose. Each robot takes half of every pairwise constraint, so
/// the pair together satisfies ḣ_ij ≥ −γ h_ij³ when both apply it. The QP, two inputs and a Hessian
/// of 2I, is solved as the nearest point to u_nom in the rows' half-planes
/// (qp::nearest_in_half_planes). On an infeasible QP the command is u = 0 (stop) and the step
/// returns SafeFallback.

#include <string_view>
#include <vector>

#include "safeform/control/controller.hpp"
#include "safeform/qp/dense_qp.hpp"  // qp::RowMatrix

namespace safeform::control {

/// Parameters of DistributedCbf.
struct DistributedCbfParams {
  double pair_gain = 100.0;         ///< γ of the cubic pairwise barrier [1/(m⁶·s)], > 0
  double pair_distance_m = 0.15;    ///< D_s, centre-to-centre distance kept [m], > 0
  double obstacle_gain = 5.0;       ///< γ_o of the linear obstacle barrier [1/s], > 0
  double obstacle_margin_m = 0.08;  ///< d_o, gap kept between footprint and obstacle [m], ≥ 0
  double nominal_gain = 1.0;        ///< K of u_nom = K (g_i − p_i) [1/s], > 0
  double nominal_speed_mps = 0.15;  ///< saturation of u_nom [m/s], > 0
  int reserved_rows = 64;  ///< QP rows sized up front; more neighbours or obstacles grow it,
                           ///< 0..kMaxReservedRows

  /// Calls v(name, field) for every field, in declaration order (scenario files, the CLI).
  template <class Visitor>
  void visit(Visitor&& v) {
    v("pair_gain", pair_gain);
    v("pair_distance_m", pair_distance_m);
    v("obstacle_gain", obstacle_gain);
    v("obstacle_margin_m", obstacle_margin_m);
    v("nominal_gain", nominal_gain);
    v("nominal_speed_mps", nominal_speed_mps);
    v("reserved_rows", reserved_rows);
  }

  /// @throws safeform::Error naming the first field out of range.
  void validate() const;
};

/// The distributed CBF baseline for one robot.
class DistributedCbf final : public Controller {
 public:
  /// @throws safeform::Error if the parameters are invalid or robot is not in the team.
  DistributedCbf(int robot, TeamSpec team, DistributedCbfParams params = {});

  [[nodiscard]] StepStatus step(const AgentInput& in, AgentOutput& out) override;
  /// True: a caller's AgentInput::nominal_mps replaces u_nom (saturated at v_max), which makes
  /// this the Robotarium's single-integrator barrier certificate, decentralised.
  [[nodiscard]] bool takes_nominal() const override { return true; }
  void reset() override {}
  [[nodiscard]] std::string_view name() const override { return "distributed_cbf"; }

  /// The QP rows of the last step (A, b of A u ≥ b), for inspection and tests.
  [[nodiscard]] const qp::RowMatrix& rows() const { return rows_; }
  /// Right-hand sides of the last step's rows.
  [[nodiscard]] const Eigen::VectorXd& rhs() const { return rhs_; }
  /// The nominal command of the last step [m/s].
  [[nodiscard]] const Vec2& nominal_mps() const { return nominal_; }

 private:
  void ensure_rows(int rows);

  int robot_;
  TeamSpec team_;
  DistributedCbfParams params_;
  qp::RowMatrix rows_;
  Eigen::VectorXd rhs_;
  Vec2 nominal_ = Vec2::Zero();
};

}  // namespace safeform::control
