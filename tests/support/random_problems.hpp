#pragma once
/// @file
/// Seeded generators and independent oracles shared by the tests.

#include <Eigen/Core>
#include <vector>

#include "safeform/core/random.hpp"
#include "safeform/core/types.hpp"
#include "safeform/qp/dense_qp.hpp"

namespace safeform::test {

/// A random star-shaped simple polygon (often non-convex) with `vertices` corners around `center`,
/// radii in [0.25, 1]·radius. Counter-clockwise.
std::vector<Vec2> random_star_polygon(Rng& rng, int vertices, const Vec2& center, double radius);

/// Winding number of the closed ring around `point` (non-zero means inside). Independent of the
/// library's signed distance.
int winding_number(const std::vector<Vec2>& ring, const Vec2& point);

/// A QP with a feasible point it was built around.
struct OwnedQp : qp::QpProblem {
  Eigen::VectorXd feasible_point;
};

/// A random strictly convex QP with n variables and m rows that is feasible by construction:
/// rows pass through or keep clear of a random point, and bounds (when drawn) contain it.
OwnedQp random_feasible_qp(Rng& rng, int n, int m, bool with_bounds);

/// KKT residuals of (x, λ, z) for the problem, computed here from the definition.
struct KktResiduals {
  double stationarity = 0.0;     ///< ‖Hx + f − Aᵀλ − z‖∞
  double primal = 0.0;           ///< worst violation of A x ≥ b and lo ≤ x ≤ hi
  double dual = 0.0;             ///< worst negative λ, or wrong-signed z
  double complementarity = 0.0;  ///< worst |λ_i (a_iᵀx − b_i)| and bound analogue
  [[nodiscard]] double worst() const;
};

/// Residuals of the solver's result against the problem.
KktResiduals kkt_residuals(const OwnedQp& problem, const qp::QpResult& result);

}  // namespace safeform::test
