#pragma once
/// @file
/// Dense convex QP solver for the per-robot control problems:
///
///     minimise    ½ xᵀ H x + fᵀ x
///     subject to  A x ≥ b           (m general rows)
///                 lo ≤ x ≤ hi       (optional simple bounds)
///
/// with H symmetric positive definite. It is the dual active-set method of Goldfarb and Idnani
/// (1983): start from the unconstrained minimiser, add the most violated constraint, drop active
/// constraints whose multiplier would turn negative, and keep the factorisation J = L⁻ᵀ Q of the
/// active set up to date with Givens rotations. Every buffer is sized when the solver is built:
/// `solve` performs no heap allocation.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace safeform::qp {

/// Outcome of a solve. Only `Solved` leaves a usable x.
enum class QpStatus {
  NotRun,         ///< solve() has not been called
  Solved,         ///< x is optimal; the KKT residual is reported in QpResult::kkt_residual
  Infeasible,     ///< the constraints admit no point (proved by the dual method)
  MaxIterations,  ///< the iteration limit was reached first
  InvalidInput,   ///< non-finite data, H not symmetric positive definite
};

/// Stable lower-case name of a status, e.g. "infeasible".
[[nodiscard]] std::string_view to_string(QpStatus status);

/// Constraint matrix type: one constraint per row, stored row by row.
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// A view of one problem; the caller owns the data. Pass blocks such as `A.topRows(m)` to vary the
/// number of rows without copying.
struct QpProblemView {
  Eigen::Ref<const Eigen::MatrixXd> hessian;           ///< H, n×n, symmetric positive definite
  Eigen::Ref<const Eigen::VectorXd> linear;            ///< f, length n
  Eigen::Ref<const RowMatrix> constraints;             ///< A, m×n (m may be 0)
  Eigen::Ref<const Eigen::VectorXd> constraint_lower;  ///< b, length m; −inf disables a row
  Eigen::Ref<const Eigen::VectorXd> lower;  ///< lo, length n, or empty for none; −inf: unbounded
  Eigen::Ref<const Eigen::VectorXd> upper;  ///< hi, length n, or empty for none; +inf: unbounded
};

/// A problem that owns its data, for callers that build one whole problem at a time.
struct QpProblem {
  Eigen::MatrixXd hessian;           ///< H, n×n, symmetric positive definite
  Eigen::VectorXd linear;            ///< f, length n
  RowMatrix constraints;             ///< A, m×n
  Eigen::VectorXd constraint_lower;  ///< b, length m
  Eigen::VectorXd lower;             ///< lo, length n or empty
  Eigen::VectorXd upper;             ///< hi, length n or empty

  /// A view of this problem for DenseQpSolver::solve.
  [[nodiscard]] QpProblemView view() const {
    return {hessian, linear, constraints, constraint_lower, lower, upper};
  }
};

/// Which constraint: a general row, or a lower or upper bound on one variable.
struct QpConstraint {
  /// Constraint family.
  enum class Kind : std::uint8_t { Row, Lower, Upper };
  Kind kind = Kind::Row;  ///< family
  int index = 0;          ///< row index into A, or variable index for a bound
  friend bool operator==(const QpConstraint&, const QpConstraint&) = default;
};

/// Solver settings. Checked once, when the solver is built.
struct QpSettings {
  /// Limit on active-set changes per solve; 0 picks 5·(n + m + 2n) + 20 (2n only with bounds).
  int max_iterations = 0;
  /// A constraint counts as violated when b − aᵀx > tol·(1 + |b| + ‖a‖₁·‖x‖∞). > 0.
  double feasibility_tolerance = 1e-12;
  /// A new constraint whose normal has a component, in the H⁻¹ metric, below this fraction of its
  /// length outside the span of the active normals is treated as linearly dependent. In (0, 1).
  double dependence_tolerance = 1e-10;
  /// H counts as symmetric when |H_ij − H_ji| ≤ tol·max|H|. ≥ 0.
  double symmetry_tolerance = 1e-10;
};

/// Output of a solve; vectors are sized to the problem (their capacity is reserved up front).
struct QpResult {
  QpStatus status = QpStatus::NotRun;   ///< outcome
  std::vector<double> x;                ///< primal solution, length n (valid when Solved)
  std::vector<double> row_multipliers;  ///< λ ≥ 0 of A x ≥ b, length m
  /// Bound multipliers z, length n: z_k > 0 when x_k is held at lo_k, z_k < 0 at hi_k.
  /// Stationarity reads H x + f − Aᵀλ − z = 0.
  std::vector<double> bound_multipliers;
  std::vector<QpConstraint> active_set;  ///< constraints active at x, to warm-start the next solve
  int iterations = 0;  ///< active-set changes in the main loop (warm-start set-up not counted)
  /// Worst of the stationarity, primal-feasibility, dual-feasibility and complementarity
  /// residuals (∞-norms, unscaled); +inf unless Solved.
  double kkt_residual = 0.0;
  double objective = 0.0;  ///< ½ xᵀHx + fᵀx at x (valid when Solved)

  /// True when the status is Solved.
  [[nodiscard]] bool solved() const { return status == QpStatus::Solved; }
};

/// Goldfarb–Idnani dual active-set solver with a workspace for problems up to a given size.
class DenseQpSolver {
 public:
  /// Sizes the workspace for up to `max_variables` unknowns and `max_rows` rows of A.
  /// @throws safeform::Error if a size is out of range (max_variables ≥ 1, max_rows ≥ 0) or a
  ///         setting is invalid.
  DenseQpSolver(int max_variables, int max_rows, QpSettings settings = {});

  /// Solves from a cold start. Infeasibility and bad numbers are statuses, never exceptions.
  /// @throws safeform::Error only for misuse: dimensions that disagree or exceed the workspace.
  [[nodiscard]] QpStatus solve(const QpProblemView& problem);

  /// Solves starting from a guess of the active set, typically the previous solve's
  /// `result().active_set`. Entries that are out of range, repeated, refer to an absent bound or
  /// are linearly dependent are skipped; the answer is the same as from a cold start.
  /// @throws safeform::Error as solve(problem).
  [[nodiscard]] QpStatus solve(const QpProblemView& problem,
                               std::span<const QpConstraint> warm_start);

  /// Result of the last solve (status NotRun before the first).
  [[nodiscard]] const QpResult& result() const { return result_; }

  /// The settings in use.
  [[nodiscard]] const QpSettings& settings() const { return settings_; }

 private:
  QpStatus run(const QpProblemView& problem, std::span<const QpConstraint> warm_start);

  int max_variables_;
  int max_rows_;
  QpSettings settings_;
  QpResult result_;
  // Workspace buffers (column-major with leading dimension n of the current problem).
  std::vector<double> j_;                        // J = L⁻ᵀ Q, n×n
  std::vector<double> r_;                        // upper-triangular R of the active normals, n×n
  std::vector<double> d_, z_, step_, u_, work_;  // length n each
  std::vector<int> active_;                      // encoded ids of active constraints, length n
  std::vector<std::uint8_t> active_flag_;        // 1 for active constraints, length m + 2n
  std::vector<double> row_norm1_;  // ‖a_i‖₁ (valid where row_norm2_ ≥ 0), length m
  std::vector<double> row_norm2_;  // ‖a_i‖₂², −1 until computed in a solve, length m
  std::vector<double> columns_;    // A copied column by column, m×n
  std::vector<double> violation_;  // b − A x at the current iterate, length m
};

}  // namespace safeform::qp
