#include "support/random_problems.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace safeform::test {

std::vector<Vec2> random_star_polygon(Rng& rng, int vertices, const Vec2& center, double radius) {
  std::vector<double> angles(static_cast<std::size_t>(vertices));
  for (double& a : angles) a = rng.uniform(0.0, 2.0 * std::numbers::pi);
  std::sort(angles.begin(), angles.end());
  std::vector<Vec2> ring;
  for (double a : angles) {
    const double r = radius * rng.uniform(0.25, 1.0);
    ring.emplace_back(center + r * Vec2(std::cos(a), std::sin(a)));
  }
  return ring;
}

int winding_number(const std::vector<Vec2>& ring, const Vec2& point) {
  int winding = 0;
  for (std::size_t i = 0, n = ring.size(); i < n; ++i) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[(i + 1) % n];
    const double side = cross(b - a, point - a);
    if (a.y() <= point.y()) {
      if (b.y() > point.y() && side > 0) ++winding;
    } else if (b.y() <= point.y() && side < 0) {
      --winding;
    }
  }
  return winding;
}

OwnedQp random_feasible_qp(Rng& rng, int n, int m, bool with_bounds) {
  OwnedQp qp;
  Eigen::MatrixXd factor(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) factor(i, j) = rng.normal(0.0, 1.0);
  }
  qp.hessian = factor.transpose() * factor + 0.1 * Eigen::MatrixXd::Identity(n, n);
  qp.linear.resize(n);
  for (int i = 0; i < n; ++i) qp.linear[i] = rng.normal(0.0, 3.0);
  qp.feasible_point.resize(n);
  for (int i = 0; i < n; ++i) qp.feasible_point[i] = rng.normal(0.0, 1.0);
  qp.constraints.resize(m, n);
  qp.constraint_lower.resize(m);
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < n; ++c) qp.constraints(r, c) = rng.normal(0.0, 1.0);
    const double clearance = rng.bernoulli(0.3) ? 0.0 : std::abs(rng.normal(0.0, 1.0));
    qp.constraint_lower[r] = qp.constraints.row(r).dot(qp.feasible_point) - clearance;
  }
  if (with_bounds) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    qp.lower.resize(n);
    qp.upper.resize(n);
    for (int i = 0; i < n; ++i) {
      qp.lower[i] = rng.bernoulli(0.2) ? -kInf : qp.feasible_point[i] - rng.uniform(0.0, 1.5);
      qp.upper[i] = rng.bernoulli(0.2) ? kInf : qp.feasible_point[i] + rng.uniform(0.0, 1.5);
    }
  }
  return qp;
}

double KktResiduals::worst() const {
  return std::max({stationarity, primal, dual, complementarity});
}

KktResiduals kkt_residuals(const OwnedQp& problem, const qp::QpResult& result) {
  const auto n = problem.linear.size();
  const Eigen::Map<const Eigen::VectorXd> x(result.x.data(), n);
  const Eigen::Map<const Eigen::VectorXd> lambda(result.row_multipliers.data(),
                                                 problem.constraints.rows());
  const Eigen::Map<const Eigen::VectorXd> z(result.bound_multipliers.data(), n);
  KktResiduals k;
  Eigen::VectorXd gradient = problem.hessian * x + problem.linear - z;
  if (problem.constraints.rows() > 0) gradient -= problem.constraints.transpose() * lambda;
  k.stationarity = gradient.cwiseAbs().maxCoeff();
  for (Eigen::Index i = 0; i < problem.constraints.rows(); ++i) {
    const double slack = problem.constraints.row(i).dot(x) - problem.constraint_lower[i];
    k.primal = std::max(k.primal, -slack);
    k.dual = std::max(k.dual, -lambda[i]);
    k.complementarity = std::max(k.complementarity, std::abs(lambda[i] * slack));
  }
  const bool bounded = problem.lower.size() == n;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double lo = bounded ? problem.lower[i] : -std::numeric_limits<double>::infinity();
    const double hi = bounded ? problem.upper[i] : std::numeric_limits<double>::infinity();
    k.primal = std::max({k.primal, lo - x[i], x[i] - hi});
    // z > 0 needs an active lower bound, z < 0 an active upper bound.
    if (z[i] > 0) {
      k.dual = std::isfinite(lo) ? k.dual : std::max(k.dual, z[i]);
      if (std::isfinite(lo)) k.complementarity = std::max(k.complementarity, z[i] * (x[i] - lo));
    } else if (z[i] < 0) {
      k.dual = std::isfinite(hi) ? k.dual : std::max(k.dual, -z[i]);
      if (std::isfinite(hi)) k.complementarity = std::max(k.complementarity, -z[i] * (hi - x[i]));
    }
  }
  return k;
}

}  // namespace safeform::test
