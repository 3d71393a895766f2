#include "safeform/qp/dense_qp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "safeform/core/error.hpp"
#include "support/random_problems.hpp"

namespace safeform::qp {
namespace {

using test::OwnedQp;
constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::VectorXd solution(const QpResult& r) {
  return Eigen::Map<const Eigen::VectorXd>(r.x.data(), static_cast<Eigen::Index>(r.x.size()));
}

// min ‖x − target‖² (H = 2I, f = −2 target), no rows or bounds yet.
OwnedQp projection(const Eigen::VectorXd& target) {
  const auto n = target.size();
  OwnedQp qp;
  qp.hessian = 2.0 * Eigen::MatrixXd::Identity(n, n);
  qp.linear = -2.0 * target;
  qp.constraints.resize(0, n);
  qp.constraint_lower.resize(0);
  return qp;
}

void add_row(OwnedQp& qp, std::initializer_list<double> a, double b) {
  const auto m = qp.constraints.rows();
  qp.constraints.conservativeResize(m + 1, Eigen::NoChange);
  qp.constraint_lower.conservativeResize(m + 1);
  Eigen::Index c = 0;
  for (double v : a) qp.constraints(m, c++) = v;
  qp.constraint_lower[m] = b;
}

QpStatus solve(DenseQpSolver& solver, const OwnedQp& qp) {
  return solver.solve(qp.view());
}

TEST(DenseQp, StartsNotRunAndNamesStatuses) {
  const DenseQpSolver solver(2, 4);
  EXPECT_EQ(solver.result().status, QpStatus::NotRun);
  EXPECT_EQ(to_string(QpStatus::NotRun), "not_run");
  EXPECT_EQ(to_string(QpStatus::Solved), "solved");
  EXPECT_EQ(to_string(QpStatus::Infeasible), "infeasible");
  EXPECT_EQ(to_string(QpStatus::MaxIterations), "max_iterations");
  EXPECT_EQ(to_string(QpStatus::InvalidInput), "invalid_input");
}

TEST(DenseQp, UnconstrainedMinimiser) {
  Rng rng(1);
  const OwnedQp qp = test::random_feasible_qp(rng, 6, 0, false);
  DenseQpSolver solver(6, 0);
  ASSERT_EQ(solve(solver, qp), QpStatus::Solved);
  const Eigen::VectorXd expected = qp.hessian.llt().solve(-qp.linear);
  EXPECT_TRUE(solution(solver.result()).isApprox(expected, 1e-12));
  EXPECT_EQ(solver.result().iterations, 0);
  EXPECT_TRUE(solver.result().active_set.empty());
  EXPECT_NEAR(solver.result().objective, 0.5 * qp.linear.dot(expected), 1e-12);
}

TEST(DenseQp, HandComputedProjectionOntoHalfPlane) {
  // Project (2, 1) onto x + y ≤ 1: x* = (1, 0), and Hx + f = (−2, −2) = λ·(−1, −1) gives λ = 2.
  OwnedQp qp = projection(Eigen::Vector2d(2, 1));
  add_row(qp, {-1, -1}, -1);
  DenseQpSolver solver(2, 1);
  ASSERT_EQ(solve(solver, qp), QpStatus::Solved);
  EXPECT_TRUE(solution(solver.result()).isApprox(Eigen::Vector2d(1, 0), 1e-14));
  EXPECT_NEAR(solver.result().row_multipliers[0], 2.0, 1e-14);
  ASSERT_EQ(solver.result().active_set.size(), 1U);
  EXPECT_EQ(solver.result().active_set[0], (QpConstraint{QpConstraint::Kind::Row, 0}));
  EXPECT_LE(solver.result().kkt_residual, 1e-14);
}

TEST(DenseQp, HandComputedBoxBounds) {
  // Project (2, −3) onto [−1, 1]²: x* = (1, −1), z = (Hx + f) = (−2, 4) → z_0 = −2 (upper), z_1 = 4
  // (lower).
  OwnedQp qp = projection(Eigen::Vector2d(2, -3));
  qp.lower = Eigen::Vector2d(-1, -1);
  qp.upper = Eigen::Vector2d(1, 1);
  DenseQpSolver solver(2, 0);
  ASSERT_EQ(solve(solver, qp), QpStatus::Solved);
  EXPECT_TRUE(solution(solver.result()).isApprox(Eigen::Vector2d(1, -1), 1e-14));
  EXPECT_NEAR(solver.result().bound_multipliers[0], -2.0, 1e-14);
  EXPECT_NEAR(solver.result().bound_multipliers[1], 4.0, 1e-14);
}

TEST(DenseQp, KktResidualsOnTenThousandRandomFeasibleProblems) {
  Rng rng(20261214);
  DenseQpSolver solver(8, 40);
  double worst = 0.0;
  for (int trial = 0; trial < 10000; ++trial) {
    const auto n = static_cast<int>(rng.uniform_int(1, 8));
    const auto m = static_cast<int>(rng.uniform_int(0, 40));
    const OwnedQp qp = test::random_feasible_qp(rng, n, m, rng.bernoulli(0.5));
    ASSERT_EQ(solve(solver, qp), QpStatus::Solved) << "trial " << trial << " n " << n << " m " << m;
    const test::KktResiduals k = test::kkt_residuals(qp, solver.result());
    ASSERT_LE(k.worst(), 1e-9) << "trial " << trial << ": stationarity " << k.stationarity
                               << " primal " << k.primal << " dual " << k.dual
                               << " complementarity " << k.complementarity;
    EXPECT_LE(solver.result().kkt_residual, 1e-9);
    worst = std::max(worst, k.worst());
  }
  RecordProperty("worst_kkt_residual", std::to_string(worst));
}

TEST(DenseQp, KktResidualsAtMpcSize) {
  // The largest shape the controllers use: n = 60 unknowns, m = 300 rows, with bounds.
  Rng rng(60300);
  DenseQpSolver solver(60, 300);
  for (int trial = 0; trial < 20; ++trial) {
    const OwnedQp qp = test::random_feasible_qp(rng, 60, 300, true);
    ASSERT_EQ(solve(solver, qp), QpStatus::Solved) << "trial " << trial;
    const test::KktResiduals k = test::kkt_residuals(qp, solver.result());
    EXPECT_LE(k.worst(), 1e-9) << "trial " << trial << ": stationarity " << k.stationarity
                               << " primal " << k.primal << " dual " << k.dual
                               << " complementarity " << k.complementarity;
  }
}

TEST(DenseQp, InfeasibleProblemsAreReported) {
  DenseQpSolver solver(2, 4);
  {  // x ≥ 1 and x ≤ 0 as rows
    OwnedQp qp = projection(Eigen::Vector2d(0, 0));
    add_row(qp, {1, 0}, 1);
    add_row(qp, {-1, 0}, 0);
    EXPECT_EQ(solve(solver, qp), QpStatus::Infeasible);
    EXPECT_EQ(solver.result().kkt_residual, kInf);
  }
  {  // x ≥ 1, y ≥ 1, x + y ≤ 1: a triangle of half-planes with empty intersection
    OwnedQp qp = projection(Eigen::Vector2d(3, -2));
    add_row(qp, {1, 0}, 1);
    add_row(qp, {0, 1}, 1);
    add_row(qp, {-1, -1}, -1);
    EXPECT_EQ(solve(solver, qp), QpStatus::Infeasible);
  }
  {  // a row that contradicts the bounds
    OwnedQp qp = projection(Eigen::Vector2d(0, 0));
    add_row(qp, {1, 1}, 3);
    qp.lower = Eigen::Vector2d(-1, -1);
    qp.upper = Eigen::Vector2d(1, 1);
    EXPECT_EQ(solve(solver, qp), QpStatus::Infeasible);
  }
  {  // crossed bounds, and bounds at infinity
    OwnedQp qp = projection(Eigen::Vector2d(0, 0));
    qp.lower = Eigen::Vector2d(0, 1);
    qp.upper = Eigen::Vector2d(1, 0);
    EXPECT_EQ(solve(solver, qp), QpStatus::Infeasible);
    qp.lower = Eigen::Vector2d(kInf, 0);
    qp.upper = Eigen::Vector2d(kInf, 1);
    EXPECT_EQ(solve(solver, qp), QpStatus::Infeasible);
  }
  {  // zero row with a positive right-hand side, and b = +inf
    OwnedQp qp = projection(Eigen::Vector2d(0, 0));
    add_row(qp, {0, 0}, 0.5);
    EXPECT_EQ(solve(solver, qp), QpStatus::Infeasible);
    qp.constraints.row(0) << 1, 0;
    qp.constraint_lower[0] = kInf;
    EXPECT_EQ(solve(solver, qp), QpStatus::Infeasible);
  }
}

TEST(DenseQp, RandomProblemsMadeInfeasibleAreReported) {
  Rng rng(31);
  DenseQpSolver solver(8, 42);
  for (int trial = 0; trial < 2000; ++trial) {
    const auto n = static_cast<int>(rng.uniform_int(1, 8));
    const auto m = static_cast<int>(rng.uniform_int(0, 40));
    OwnedQp qp = test::random_feasible_qp(rng, n, m, rng.bernoulli(0.5));
    // Append a ≥ β and −a ≥ −β + gap: no point satisfies both.
    Eigen::VectorXd a(n);
    for (int i = 0; i < n; ++i) a[i] = rng.normal(0, 1);
    const double beta = rng.normal(0, 1);
    qp.constraints.conservativeResize(m + 2, Eigen::NoChange);
    qp.constraint_lower.conservativeResize(m + 2);
    qp.constraints.row(m) = a.transpose();
    qp.constraints.row(m + 1) = -a.transpose();
    qp.constraint_lower[m] = beta;
    qp.constraint_lower[m + 1] = -beta + rng.uniform(1e-3, 1.0);
    ASSERT_EQ(solve(solver, qp), QpStatus::Infeasible) << "trial " << trial;
  }
}

TEST(DenseQp, DegenerateConstraints) {
  DenseQpSolver solver(3, 8);
  const Eigen::Vector3d target(2, 1, -1);
  OwnedQp base = projection(target);
  add_row(base, {-1, -1, 0}, -1);  // x + y ≤ 1
  ASSERT_EQ(solve(solver, base), QpStatus::Solved);
  const Eigen::VectorXd expected = solution(solver.result());
  const auto check = [&](const OwnedQp& qp, const char* what) {
    ASSERT_EQ(solve(solver, qp), QpStatus::Solved) << what;
    EXPECT_TRUE(solution(solver.result()).isApprox(expected, 1e-12)) << what;
    EXPECT_LE(test::kkt_residuals(qp, solver.result()).worst(), 1e-12) << what;
  };
  OwnedQp duplicate = base;
  add_row(duplicate, {-1, -1, 0}, -1);
  add_row(duplicate, {-1, -1, 0}, -1);
  check(duplicate, "duplicate rows");
  OwnedQp parallel = base;
  add_row(parallel, {-3, -3, 0}, -3);  // the same half-plane, scaled
  add_row(parallel, {-2, -2, 0}, -5);  // a parallel, looser half-plane
  check(parallel, "parallel rows");
  OwnedQp zero = base;
  add_row(zero, {0, 0, 0}, 0);
  add_row(zero, {0, 0, 0}, -1);
  check(zero, "zero rows");
  OwnedQp redundant = base;
  redundant.lower = Eigen::Vector3d(-10, -10, -kInf);
  redundant.upper = Eigen::Vector3d(10, 1e6, kInf);
  add_row(redundant, {1, 0, 0}, -10);  // a row equal to a bound
  check(redundant, "redundant bounds");
  // Four constraints through the optimum of a 2D vertex (degenerate vertex).
  OwnedQp vertex = projection(Eigen::Vector3d(2, 2, 0));
  add_row(vertex, {-1, 0, 0}, 0);
  add_row(vertex, {0, -1, 0}, 0);
  add_row(vertex, {-1, -1, 0}, 0);
  add_row(vertex, {-2, -1, 0}, 0);
  ASSERT_EQ(solve(solver, vertex), QpStatus::Solved);
  EXPECT_TRUE(solution(solver.result()).isZero(1e-12));
  EXPECT_LE(test::kkt_residuals(vertex, solver.result()).worst(), 1e-12);
}

TEST(DenseQp, EqualityWrittenAsTwoInequalities) {
  Rng rng(8);
  DenseQpSolver solver(8, 42);
  for (int trial = 0; trial < 500; ++trial) {
    const auto n = static_cast<int>(rng.uniform_int(2, 8));
    OwnedQp qp = test::random_feasible_qp(rng, n, static_cast<int>(rng.uniform_int(0, 20)), false);
    const auto m = qp.constraints.rows();
    Eigen::VectorXd a(n);
    for (int i = 0; i < n; ++i) a[i] = rng.normal(0, 1);
    const double beta = a.dot(qp.feasible_point);
    qp.constraints.conservativeResize(m + 2, Eigen::NoChange);
    qp.constraint_lower.conservativeResize(m + 2);
    qp.constraints.row(m) = a.transpose();
    qp.constraints.row(m + 1) = -a.transpose();
    qp.constraint_lower[m] = beta;
    qp.constraint_lower[m + 1] = -beta;
    ASSERT_EQ(solve(solver, qp), QpStatus::Solved) << "trial " << trial;
    EXPECT_NEAR(a.dot(solution(solver.result())), beta, 1e-10 * (1 + std::abs(beta)));
    EXPECT_LE(test::kkt_residuals(qp, solver.result()).worst(), 1e-9);
  }
}

TEST(DenseQp, WarmStartGivesTheColdStartAnswer) {
  Rng rng(404);
  DenseQpSolver cold(8, 40);
  DenseQpSolver warm(8, 40);
  int zero_iteration_restarts = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const auto n = static_cast<int>(rng.uniform_int(1, 8));
    const auto m = static_cast<int>(rng.uniform_int(0, 40));
    OwnedQp qp = test::random_feasible_qp(rng, n, m, rng.bernoulli(0.5));
    ASSERT_EQ(solve(cold, qp), QpStatus::Solved);
    const std::vector<QpConstraint> active = cold.result().active_set;
    // Same problem from its own optimal active set: no iterations needed.
    ASSERT_EQ(warm.solve(qp.view(), active), QpStatus::Solved);
    EXPECT_TRUE(solution(warm.result()).isApprox(solution(cold.result()), 1e-9));
    zero_iteration_restarts += warm.result().iterations == 0 ? 1 : 0;
    // A perturbed problem (the next control step) from the previous active set.
    for (int i = 0; i < n; ++i) qp.linear[i] += rng.normal(0, 0.3);
    ASSERT_EQ(solve(cold, qp), QpStatus::Solved);
    ASSERT_EQ(warm.solve(qp.view(), active), QpStatus::Solved);
    EXPECT_TRUE(solution(warm.result()).isApprox(solution(cold.result()), 1e-9))
        << "trial " << trial;
    EXPECT_LE(test::kkt_residuals(qp, warm.result()).worst(), 1e-9);
  }
  EXPECT_EQ(zero_iteration_restarts, 2000);
}

TEST(DenseQp, WarmStartSkipsUnusableEntries) {
  OwnedQp qp = projection(Eigen::Vector2d(2, 1));
  add_row(qp, {-1, -1}, -1);
  qp.lower = Eigen::Vector2d(-kInf, 0.5);
  qp.upper = Eigen::Vector2d(kInf, kInf);
  DenseQpSolver solver(2, 1);
  const std::vector<QpConstraint> junk{
      {QpConstraint::Kind::Row, 7},   {QpConstraint::Kind::Row, -1}, {QpConstraint::Kind::Lower, 0},
      {QpConstraint::Kind::Upper, 1}, {QpConstraint::Kind::Row, 0},  {QpConstraint::Kind::Row, 0},
      {QpConstraint::Kind::Lower, 1}, {QpConstraint::Kind::Lower, 9}};
  ASSERT_EQ(solver.solve(qp.view(), junk), QpStatus::Solved);
  EXPECT_TRUE(solution(solver.result()).isApprox(Eigen::Vector2d(0.5, 0.5), 1e-12));
}

TEST(DenseQp, InvalidInputIsAStatus) {
  DenseQpSolver solver(2, 1);
  OwnedQp qp = projection(Eigen::Vector2d(1, 1));
  add_row(qp, {1, 0}, 0);
  const double nan = std::nan("");
  OwnedQp bad = qp;
  bad.hessian(0, 1) = nan;
  EXPECT_EQ(solve(solver, bad), QpStatus::InvalidInput);
  bad = qp;
  bad.linear[1] = kInf;
  EXPECT_EQ(solve(solver, bad), QpStatus::InvalidInput);
  bad = qp;
  bad.constraints(0, 0) = nan;
  EXPECT_EQ(solve(solver, bad), QpStatus::InvalidInput);
  bad = qp;
  bad.constraint_lower[0] = nan;
  EXPECT_EQ(solve(solver, bad), QpStatus::InvalidInput);
  bad = qp;
  bad.lower = Eigen::Vector2d(nan, 0);
  bad.upper = Eigen::Vector2d(1, 1);
  EXPECT_EQ(solve(solver, bad), QpStatus::InvalidInput);
  bad = qp;
  bad.hessian << 1, 0, 0, -1;  // indefinite
  EXPECT_EQ(solve(solver, bad), QpStatus::InvalidInput);
  bad.hessian << 1, 0, 0, 0;  // semidefinite
  EXPECT_EQ(solve(solver, bad), QpStatus::InvalidInput);
  bad.hessian << 2, 1, 0, 2;  // not symmetric
  EXPECT_EQ(solve(solver, bad), QpStatus::InvalidInput);
  EXPECT_EQ(solver.result().status, QpStatus::InvalidInput);
  // b = −inf disables a row.
  bad = qp;
  bad.constraint_lower[0] = -kInf;
  EXPECT_EQ(solve(solver, bad), QpStatus::Solved);
}

TEST(DenseQp, MisuseThrows) {
  EXPECT_THROW(DenseQpSolver(0, 1), Error);
  EXPECT_THROW(DenseQpSolver(2, -1), Error);
  EXPECT_THROW(DenseQpSolver(2, 1, QpSettings{.feasibility_tolerance = 0.0}), Error);
  EXPECT_THROW(DenseQpSolver(2, 1, QpSettings{.dependence_tolerance = 1.0}), Error);
  EXPECT_THROW(DenseQpSolver(2, 1, QpSettings{.max_iterations = -3}), Error);
  DenseQpSolver solver(2, 1);
  OwnedQp qp = projection(Eigen::Vector3d(1, 1, 1));
  EXPECT_THROW((void)solve(solver, qp), Error);  // n = 3 > 2
  OwnedQp rows = projection(Eigen::Vector2d(1, 1));
  add_row(rows, {1, 0}, 0);
  add_row(rows, {0, 1}, 0);
  EXPECT_THROW((void)solve(solver, rows), Error);  // m = 2 > 1
  OwnedQp mismatch = projection(Eigen::Vector2d(1, 1));
  mismatch.lower = Eigen::Vector2d(0, 0);  // upper missing
  EXPECT_THROW((void)solve(solver, mismatch), Error);
}

TEST(DenseQp, IterationLimitIsAStatus) {
  OwnedQp qp = projection(Eigen::Vector3d(5, 5, 5));
  add_row(qp, {-1, 0, 0}, 0);
  add_row(qp, {0, -1, 0}, 0);
  add_row(qp, {0, 0, -1}, 0);
  DenseQpSolver solver(3, 3, QpSettings{.max_iterations = 2});
  EXPECT_EQ(solve(solver, qp), QpStatus::MaxIterations);
  EXPECT_EQ(solver.result().iterations, 2);
}

TEST(DenseQp, VaryingRowCountThroughBlocks) {
  // One solver, one row buffer, views of its first m rows.
  Rng rng(12);
  const OwnedQp full = test::random_feasible_qp(rng, 4, 30, true);
  DenseQpSolver solver(4, 30);
  for (Eigen::Index m = 0; m <= 30; m += 5) {
    const QpProblemView view{
        full.hessian, full.linear, full.constraints.topRows(m), full.constraint_lower.head(m),
        full.lower,   full.upper};
    ASSERT_EQ(solver.solve(view), QpStatus::Solved);
    EXPECT_EQ(solver.result().row_multipliers.size(), static_cast<std::size_t>(m));
    OwnedQp cut = full;
    cut.constraints = full.constraints.topRows(m);
    cut.constraint_lower = full.constraint_lower.head(m);
    EXPECT_LE(test::kkt_residuals(cut, solver.result()).worst(), 1e-9);
  }
}

}  // namespace
}  // namespace safeform::qp
