// The planar solver against two independent oracles: enumeration of every candidate answer (the
// target, its projection on each row's line, each pair of lines' crossing: the nearest feasible
// one is the optimum, and none feasible means infeasible), and DenseQpSolver on the same problem
// (H = 2I, f = −2·target). Then the statuses of degenerate and invalid input.
#include "safeform/qp/planar_qp.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"

namespace safeform::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Problem {
  Vec2 target;
  RowMatrix rows;
  Eigen::VectorXd lower;
};

bool feasible(const Problem& p, const Vec2& x) {
  for (Eigen::Index i = 0; i < p.rows.rows(); ++i) {
    if (p.rows.row(i).dot(x) < p.lower[i] - 1e-9) return false;
  }
  return true;
}

std::optional<Vec2> enumerate(const Problem& p) {
  std::vector<Vec2> candidates{p.target};
  const Eigen::Index m = p.rows.rows();
  for (Eigen::Index i = 0; i < m; ++i) {
    const Vec2 a = p.rows.row(i).transpose();
    candidates.emplace_back(p.target + a * (p.lower[i] - a.dot(p.target)) / a.squaredNorm());
    for (Eigen::Index j = i + 1; j < m; ++j) {
      Eigen::Matrix2d both;
      both << p.rows.row(i), p.rows.row(j);
      if (std::abs(both.determinant()) < 1e-9) continue;
      candidates.emplace_back(both.inverse() * Vec2(p.lower[i], p.lower[j]));
    }
  }
  std::optional<Vec2> best;
  for (const Vec2& x : candidates) {
    if (feasible(p, x) && (!best || (x - p.target).norm() < (*best - p.target).norm())) best = x;
  }
  return best;
}

// Rows of random directions; feasible ones pass at or outside a random point, so that it meets
// them all, and the rest are drawn anywhere (often infeasible together).
Problem random_problem(Rng& rng, int m, bool feasible_by_construction) {
  Problem p{Vec2(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)), RowMatrix(m, 2),
            Eigen::VectorXd(m)};
  const Vec2 inside(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2));
  for (int i = 0; i < m; ++i) {
    const double angle = rng.uniform(0.0, 2.0 * std::numbers::pi);
    const double length = rng.uniform(0.05, 3.0);
    const Vec2 a = length * Vec2(std::cos(angle), std::sin(angle));
    p.rows.row(i) = a.transpose();
    p.lower[i] = feasible_by_construction ? a.dot(inside) - rng.uniform(0.0, 0.2) * length
                                          : rng.uniform(-0.2, 0.2) * length;
  }
  return p;
}

TEST(PlanarQp, MatchesEnumerationAndTheDenseSolver) {
  Rng rng(11);
  DenseQpSolver dense(2, 40);
  const Eigen::MatrixXd hessian = 2.0 * Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd no_bounds;
  int infeasible = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Problem p = random_problem(rng, trial % 25, trial % 3 != 0);
    const PlanarQpResult planar = nearest_in_half_planes(p.target, p.rows, p.lower);
    const std::optional<Vec2> oracle = enumerate(p);
    const Eigen::VectorXd linear = -2.0 * p.target;
    const QpStatus status = dense.solve({hessian, linear, p.rows, p.lower, no_bounds, no_bounds});
    ASSERT_EQ(planar.status == QpStatus::Solved, oracle.has_value()) << "trial " << trial;
    ASSERT_EQ(planar.status, status) << "trial " << trial;
    if (!oracle) {
      ++infeasible;
      continue;
    }
    EXPECT_LT((planar.x - *oracle).norm(), 1e-9) << "trial " << trial;
    EXPECT_LT((planar.x - Vec2(dense.result().x[0], dense.result().x[1])).norm(), 1e-12)
        << "trial " << trial;
    EXPECT_TRUE(feasible(p, planar.x)) << "trial " << trial;
  }
  EXPECT_GT(infeasible, 300);  // both outcomes are exercised
  EXPECT_LT(infeasible, 1700);
}

TEST(PlanarQp, NoRowsOrMetRowsLeaveTheTarget) {
  const Vec2 target(0.1, -0.2);
  const PlanarQpResult none = nearest_in_half_planes(target, RowMatrix(0, 2), Eigen::VectorXd(0));
  EXPECT_EQ(none.status, QpStatus::Solved);
  EXPECT_EQ(none.x, target);
  RowMatrix rows(2, 2);
  rows << 1.0, 0.0, 0.0, 1.0;
  const PlanarQpResult met = nearest_in_half_planes(target, rows, Eigen::Vector2d(0.0, -kInf));
  EXPECT_EQ(met.status, QpStatus::Solved);
  EXPECT_EQ(met.x, target);
  EXPECT_EQ(met.projections, 0);
}

TEST(PlanarQp, StripsEqualitiesAndParallelRows) {
  RowMatrix rows(2, 2);
  rows << 1.0, 0.0, -1.0, 0.0;  // 0.1 ≤ x ≤ 0.3
  PlanarQpResult r = nearest_in_half_planes(Vec2(1.0, 2.0), rows, Eigen::Vector2d(0.1, -0.3));
  EXPECT_EQ(r.status, QpStatus::Solved);
  EXPECT_NEAR((r.x - Vec2(0.3, 2.0)).norm(), 0.0, 1e-15);
  // x = 0.2 as two rows
  r = nearest_in_half_planes(Vec2(1.0, 2.0), rows, Eigen::Vector2d(0.2, -0.2));
  EXPECT_EQ(r.status, QpStatus::Solved);
  EXPECT_NEAR((r.x - Vec2(0.2, 2.0)).norm(), 0.0, 1e-15);
  // 0.3 ≤ x ≤ 0.1
  r = nearest_in_half_planes(Vec2(1.0, 2.0), rows, Eigen::Vector2d(0.3, -0.1));
  EXPECT_EQ(r.status, QpStatus::Infeasible);
}

TEST(PlanarQp, DegenerateAndInvalidInputAreStatuses) {
  RowMatrix zero(1, 2);
  zero << 0.0, 0.0;
  EXPECT_EQ(nearest_in_half_planes(Vec2::Zero(), zero, Eigen::VectorXd::Constant(1, -1.0)).status,
            QpStatus::Solved);
  EXPECT_EQ(nearest_in_half_planes(Vec2::Zero(), zero, Eigen::VectorXd::Constant(1, 1.0)).status,
            QpStatus::Infeasible);
  RowMatrix one(1, 2);
  one << 1.0, 0.0;
  EXPECT_EQ(nearest_in_half_planes(Vec2::Zero(), one, Eigen::VectorXd::Constant(1, kInf)).status,
            QpStatus::Infeasible);
  EXPECT_EQ(
      nearest_in_half_planes(Vec2::Zero(), one, Eigen::VectorXd::Constant(1, std::nan(""))).status,
      QpStatus::InvalidInput);
  EXPECT_EQ(nearest_in_half_planes(Vec2(std::nan(""), 0.0), one, Eigen::VectorXd::Zero(1)).status,
            QpStatus::InvalidInput);
  one(0, 1) = kInf;
  EXPECT_EQ(nearest_in_half_planes(Vec2::Zero(), one, Eigen::VectorXd::Zero(1)).status,
            QpStatus::InvalidInput);
  EXPECT_THROW((void)nearest_in_half_planes(Vec2::Zero(), RowMatrix(2, 3), Eigen::VectorXd(2)),
               Error);
  EXPECT_THROW((void)nearest_in_half_planes(Vec2::Zero(), RowMatrix(2, 2), Eigen::VectorXd(3)),
               Error);
}

}  // namespace
}  // namespace safeform::qp
