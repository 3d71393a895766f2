#include "safeform/qp/planar_qp.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "safeform/core/error.hpp"

namespace safeform::qp {
namespace {

constexpr double kTolerance = 1e-12;  // DenseQpSolver's feasibility tolerance
// A row whose normal has less than this fraction of its length along a line is parallel to it.
constexpr double kParallel = 1e-12;

double violation_allowed(const Vec2& a, double b, const Vec2& x) {
  return kTolerance * (1.0 + std::abs(b) + a.lpNorm<1>() * x.lpNorm<Eigen::Infinity>());
}

}  // namespace

PlanarQpResult nearest_in_half_planes(const Vec2& target,
                                      const Eigen::Ref<const RowMatrix>& constraints,
                                      const Eigen::Ref<const Eigen::VectorXd>& constraint_lower) {
  if (constraints.cols() != 2 || constraints.rows() != constraint_lower.size()) {
    throw Error(fmt::format("nearest_in_half_planes: A is {}x{} and b has {} entries (need m×2, m)",
                            constraints.rows(), constraints.cols(), constraint_lower.size()));
  }
  PlanarQpResult result;
  if (!target.allFinite() || !constraints.allFinite() || constraint_lower.hasNaN()) {
    result.status = QpStatus::InvalidInput;
    return result;
  }
  const Eigen::Index m = constraints.rows();
  const auto row = [&](Eigen::Index i) { return Vec2(constraints(i, 0), constraints(i, 1)); };
  Vec2 x = target;
  for (Eigen::Index i = 0; i < m; ++i) {
    const double b = constraint_lower[i];
    const Vec2 a = row(i);
    if (b == -std::numeric_limits<double>::infinity()) continue;
    if (b != std::numeric_limits<double>::infinity() &&
        b - a.dot(x) <= violation_allowed(a, b, x)) {
      continue;
    }
    ++result.projections;
    const double norm2 = a.squaredNorm();
    if (!(norm2 > 0.0) || std::isinf(b)) {  // 0 ≥ b > 0, or aᵀx ≥ +∞
      result.status = QpStatus::Infeasible;
      return result;
    }
    // Row i's line: x = on_line + t·along, |along| = 1; rows j < i bound t to [low, high].
    const Vec2 on_line = a * (b / norm2);
    const Vec2 along = Vec2(-a.y(), a.x()) / std::sqrt(norm2);
    double low = -std::numeric_limits<double>::infinity();
    double high = std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < i; ++j) {
      const double b_j = constraint_lower[j];
      if (b_j == -std::numeric_limits<double>::infinity()) continue;
      const Vec2 a_j = row(j);
      const double rate = a_j.dot(along);
      const double shortfall = b_j - a_j.dot(on_line);  // rate·t ≥ shortfall
      if (std::abs(rate) <= kParallel * a_j.norm()) {
        if (shortfall > violation_allowed(a_j, b_j, on_line)) {
          result.status = QpStatus::Infeasible;
          return result;
        }
        continue;
      }
      if (rate > 0.0) {
        low = std::max(low, shortfall / rate);
      } else {
        high = std::min(high, shortfall / rate);
      }
    }
    double t = along.dot(target - on_line);
    if (low <= high) {
      t = std::clamp(t, low, high);
    } else if (low - high <= kTolerance * (1.0 + std::abs(low) + std::abs(high))) {
      t = 0.5 * (low + high);  // an interval of one point, crossed by round-off
    } else {
      result.status = QpStatus::Infeasible;
      return result;
    }
    x = on_line + t * along;
  }
  result.status = QpStatus::Solved;
  result.x = x;
  return result;
}

}  // namespace safeform::qp
