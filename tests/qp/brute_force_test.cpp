// The solver against an independent oracle: enumerate every candidate active set.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <bit>
#include <cmath>
#include <limits>
#include <optional>

#include "safeform/qp/dense_qp.hpp"
#include "support/random_problems.hpp"

namespace safeform::qp {
namespace {

// All constraints as rows nᵀx ≥ β: A's rows, then finite lower bounds, then finite upper bounds.
struct Stacked {
  Eigen::MatrixXd normals;  // k×n
  Eigen::VectorXd rhs;      // k
};

Stacked stack(const test::OwnedQp& qp) {
  const auto n = qp.linear.size();
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> rhs;
  for (Eigen::Index i = 0; i < qp.constraints.rows(); ++i) {
    rows.emplace_back(qp.constraints.row(i).transpose());
    rhs.push_back(qp.constraint_lower[i]);
  }
  for (Eigen::Index i = 0; i < qp.lower.size(); ++i) {
    if (std::isfinite(qp.lower[i])) {
      rows.emplace_back(Eigen::VectorXd::Unit(n, i));
      rhs.push_back(qp.lower[i]);
    }
    if (std::isfinite(qp.upper[i])) {
      rows.emplace_back(-Eigen::VectorXd::Unit(n, i));
      rhs.push_back(-qp.upper[i]);
    }
  }
  Stacked s{Eigen::MatrixXd(static_cast<Eigen::Index>(rows.size()), n),
            Eigen::VectorXd(static_cast<Eigen::Index>(rows.size()))};
  for (std::size_t i = 0; i < rows.size(); ++i) {
    s.normals.row(static_cast<Eigen::Index>(i)) = rows[i].transpose();
    s.rhs[static_cast<Eigen::Index>(i)] = rhs[i];
  }
  return s;
}

// The optimum is the minimiser subject to some linearly independent subset of its active
// constraints held as equalities. Enumerate all subsets of size ≤ n, keep the feasible minimisers,
// and return the one with the least objective.
std::optional<Eigen::VectorXd> brute_force(const test::OwnedQp& qp) {
  const Stacked s = stack(qp);
  const auto n = qp.linear.size();
  const auto k = s.normals.rows();
  std::optional<Eigen::VectorXd> best;
  double best_objective = std::numeric_limits<double>::infinity();
  for (std::uint32_t mask = 0; mask < (1U << k); ++mask) {
    const int size = std::popcount(mask);
    if (size > n) continue;
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + size, n + size);
    Eigen::VectorXd rhs(n + size);
    kkt.topLeftCorner(n, n) = qp.hessian;
    rhs.head(n) = -qp.linear;
    int row = 0;
    for (Eigen::Index c = 0; c < k; ++c) {
      if (((mask >> c) & 1U) == 0U) continue;
      kkt.block(n + row, 0, 1, n) = s.normals.row(c);
      kkt.block(0, n + row, n, 1) = s.normals.row(c).transpose();
      rhs[n + row] = s.rhs[c];
      ++row;
    }
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(kkt);
    if (!lu.isInvertible()) continue;
    const Eigen::VectorXd x = lu.solve(rhs).head(n);
    if (((s.normals * x - s.rhs).array() < -1e-9).any()) continue;
    const double objective = 0.5 * x.dot(qp.hessian * x) + qp.linear.dot(x);
    if (objective < best_objective) {
      best_objective = objective;
      best = x;
    }
  }
  return best;
}

TEST(DenseQpOracle, AgreesWithActiveSetEnumeration) {
  Rng rng(99);
  DenseQpSolver solver(3, 8);
  int constrained = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const auto n = static_cast<int>(rng.uniform_int(1, 3));
    const auto m = static_cast<int>(rng.uniform_int(0, 8));
    const test::OwnedQp qp = test::random_feasible_qp(rng, n, m, rng.bernoulli(0.4));
    const std::optional<Eigen::VectorXd> expected = brute_force(qp);
    ASSERT_TRUE(expected) << "the oracle found no feasible point in trial " << trial;
    ASSERT_EQ(solver.solve(qp.view()), QpStatus::Solved) << "trial " << trial;
    const Eigen::Map<const Eigen::VectorXd> x(solver.result().x.data(), n);
    ASSERT_LE((x - *expected).cwiseAbs().maxCoeff(), 1e-8) << "trial " << trial;
    constrained += solver.result().active_set.empty() ? 0 : 1;
  }
  EXPECT_GT(constrained, 1000);  // most trials exercise the active-set logic
}

}  // namespace
}  // namespace safeform::qp
