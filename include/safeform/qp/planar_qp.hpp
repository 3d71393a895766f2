#pragma once
/// @file
/// The nearest point to a target within half-planes of the plane, the QP of a controller with two
/// inputs (one robot's velocity):
///
///     minimise    ‖x − target‖²
///     subject to  A x ≥ b           (m rows, x ∈ ℝ²)
///
/// It is DenseQpSolver's problem with H = 2I and f = −2·target, solved incrementally: the nearest
/// point of the first i rows stays the answer while it satisfies row i + 1; otherwise the answer of
/// the first i + 1 rows lies on that row's line, at the point of an interval of it nearest to the
/// target (a strictly convex objective over a convex set; Seidel's argument, without the random
/// order). O(m) when few rows bind, O(m²) at worst; no allocation.

#include <Eigen/Core>

#include "safeform/core/types.hpp"
#include "safeform/qp/dense_qp.hpp"

namespace safeform::qp {

/// Output of nearest_in_half_planes.
struct PlanarQpResult {
  QpStatus status = QpStatus::NotRun;  ///< Solved, Infeasible or InvalidInput
  Vec2 x = Vec2::Zero();               ///< the nearest feasible point (valid when Solved)
  int projections = 0;                 ///< rows whose line the answer was moved onto
};

/// Solves the problem above for the rows of `constraints` (m×2) and `constraint_lower` (length m).
/// A row counts as met when b − aᵀx ≤ 10⁻¹²·(1 + |b| + ‖a‖₁·‖x‖∞), DenseQpSolver's default
/// tolerance. A row with b = −∞ is ignored; b = +∞ is Infeasible, and a non-finite target, entry
/// of A or NaN in b is InvalidInput: statuses, never exceptions.
/// @throws safeform::Error only for misuse: A without two columns, or b of another length.
[[nodiscard]] PlanarQpResult nearest_in_half_planes(
    const Vec2& target, const Eigen::Ref<const RowMatrix>& constraints,
    const Eigen::Ref<const Eigen::VectorXd>& constraint_lower);

}  // namespace safeform::qp
