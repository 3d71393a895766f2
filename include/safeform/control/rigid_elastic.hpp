#pragma once
/// @file
/// Baseline (i) of the paper: the rigid / elastic formation CBF-QP of Pham et al. [4]
/// (../shared/design/baselines.md §1). Per robot, over x = (u, v_ij for each formation neighbour
/// j):
///
///     min ‖u − u_nom‖² + w_ε Σ_j (v_ij + k_ε ε_ij)²
///     s.t. −2 p_ijᵀu + 2 (d_ij + E_ij) v_ij ≥ −γ_f h_u^q,   h_u = (d_ij + E_ij)² − ‖p_ij‖²
///           2 p_ijᵀu + 2 (d_ij − E_ij) v_ij ≥ −γ_f h_l^q,   h_l = ‖p_ij‖² − (d_ij − E_ij)²
///          −v_ij ≥ −γ_ε (ε̄ − ε_ij − ε_ji),   v_ij ≥ −γ_ε ε_ij          (ceiling and floor)
///           2 (p − o_k)ᵀu ≥ −γ_o h_min³  for every lidar hit o_k with h_k < h_min + κ,
///           h_k = ‖p − o_k‖² − d_o²                                    (the "hybrid" obstacle CBF)
///          |u_x|, |u_y| ≤ v_max
///
/// with p_ij = p_i − p_j, E_ij = ε_ij + ε_ji the link's tolerance (each robot owns its half ε_ij
/// and broadcasts it; ε_ji is the neighbour's), and u_nom = K (g_i − p_i) saturated. After each
/// solve ε_ij ← ε_ij + Δt v_ij. The rigid variant drops v_ij and keeps ε fixed, with cubic rows (q
/// = 3, γ_f = 2000). Obstacles and teammates alike are only lidar points (there is no pairwise
/// robot barrier, as in the source). On an infeasible QP the robot stops (u = 0, v = 0): that rule
/// is part of the method and is kept.
#include <cstdint>
#include <string_view>
#include <vector>

#include "safeform/control/controller.hpp"
#include "safeform/qp/dense_qp.hpp"

namespace safeform::control {

/// Parameters of RigidElastic (defaults: the source's simulation values, baselines.md §1).
struct RigidElasticParams {
  bool elastic = true;                ///< elastic (tolerance rates decided) or rigid (fixed ε)
  double formation_gain = 20.0;       ///< γ_f of the elastic formation rows, > 0
  double tolerance_gain = 20.0;       ///< γ_ε of the ceiling and floor rows [1/s], > 0
  double tolerance_weight = 0.1;      ///< w_ε of the tolerance-rate cost, > 0
  double tolerance_decay = 0.7;       ///< k_ε: the rate's nominal value is −k_ε ε [1/s], ≥ 0
  double tolerance_ceiling_m = 0.2;   ///< ε̄, the largest link tolerance ε_ij + ε_ji [m], > 0
  double initial_tolerance_m = 0.05;  ///< each robot's half ε_ij at the start [m], ≥ 0
  double rigid_tolerance_m = 0.05;    ///< ε of the rigid variant, per robot and link [m], > 0
  double rigid_formation_gain = 2000;  ///< γ_f of the rigid (cubic) formation rows, > 0
  double obstacle_gain = 200.0;        ///< γ_o of the hybrid obstacle rows, > 0
  double obstacle_margin_m = 0.08;     ///< gap kept between footprint and hit point [m], ≥ 0
  double active_band_m2 = 0.15;        ///< κ: hits with h_k < h_min + κ get a row [m²], > 0
  double nominal_gain = 1.0;           ///< K of u_nom = K (g_i − p_i) [1/s], > 0
  double nominal_speed_mps = 0.15;     ///< saturation of u_nom [m/s], > 0

  /// Calls v(name, field) for every field, in declaration order (scenario files, the CLI).
  template <class Visitor>
  void visit(Visitor&& v) {
    v("elastic", elastic);
    v("formation_gain", formation_gain);
    v("tolerance_gain", tolerance_gain);
    v("tolerance_weight", tolerance_weight);
    v("tolerance_decay", tolerance_decay);
    v("tolerance_ceiling_m", tolerance_ceiling_m);
    v("initial_tolerance_m", initial_tolerance_m);
    v("rigid_tolerance_m", rigid_tolerance_m);
    v("rigid_formation_gain", rigid_formation_gain);
    v("obstacle_gain", obstacle_gain);
    v("obstacle_margin_m", obstacle_margin_m);
    v("active_band_m2", active_band_m2);
    v("nominal_gain", nominal_gain);
    v("nominal_speed_mps", nominal_speed_mps);
  }

  /// @throws safeform::Error naming the first field out of range.
  void validate() const;
};

/// The rigid / elastic formation CBF-QP baseline for one robot.
class RigidElastic final : public Controller {
 public:
  /// @throws safeform::Error if the parameters are invalid or robot is not in the team.
  RigidElastic(int robot, TeamSpec team, RigidElasticParams params = {});

  [[nodiscard]] StepStatus step(const AgentInput& in, AgentOutput& out) override;
  void reset() override;
  void trace(StepTrace& out) const override;
  [[nodiscard]] std::string_view name() const override { return "rigid_elastic"; }
  /// True: its obstacle rows are built from the scan's points (baselines.md).
  [[nodiscard]] bool reads_scan_points() const override { return true; }
  /// The link's whole tolerance E_ij = ε_ij + ε_ji: its own half and the half its partner last
  /// sent.
  [[nodiscard]] double formation_tolerance_m(int neighbor) const override;

  /// The QP rows of the last step (A, b of A x ≥ b), for inspection and tests.
  [[nodiscard]] const qp::RowMatrix& rows() const { return rows_; }
  /// Right-hand sides of the last step's rows.
  [[nodiscard]] const Eigen::VectorXd& rhs() const { return rhs_; }
  /// Rows used by the last step.
  [[nodiscard]] int row_count() const { return row_count_; }
  /// This robot's half tolerance ε_ij of each formation link, in neighbour order [m].
  [[nodiscard]] const std::vector<double>& tolerances_m() const { return tolerances_; }
  /// The formation neighbours, in the order of tolerances_m().
  [[nodiscard]] const std::vector<int>& neighbors() const { return neighbors_; }

 private:
  enum class RowKind : std::uint8_t {
    FormationUpper,
    FormationLower,
    ToleranceCeiling,
    ToleranceFloor,
    ObstaclePoint
  };
  struct RowLabel {  // what a row is, for trace()
    RowKind kind = RowKind::ObstaclePoint;
    int neighbor = -1;
  };

  void ensure_capacity(int rows);

  int robot_;
  TeamSpec team_;
  RigidElasticParams params_;
  std::vector<int> neighbors_;
  std::vector<double> desired_m_;              // d_ij
  std::vector<double> tolerances_;             // own ε_ij
  std::vector<double> partner_tol_;            // last heard ε_ji
  std::vector<const NeighborMessage*> heard_;  // this step's message of each neighbour
  std::vector<RowLabel> labels_;
  qp::DenseQpSolver solver_;
  qp::RowMatrix rows_;
  Eigen::VectorXd rhs_;
  Eigen::MatrixXd hessian_;
  Eigen::VectorXd linear_;
  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  int row_count_ = 0;
  int obstacle_rows_ = 0;
  double h_min_m2_ = 0.0;
  double last_time_s_ = -1.0;
  bool stopped_ = false;
};

}  // namespace safeform::control
