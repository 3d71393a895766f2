// solve() must not allocate once the solver is sized. This binary counts allocations through the
// global operator new (support/counting_new.cpp), which std::vector and every other standard
// container use.
#include <gtest/gtest.h>

#include "safeform/qp/dense_qp.hpp"
#include "support/counting_new.hpp"
#include "support/random_problems.hpp"

namespace safeform::qp {
namespace {

TEST(DenseQpAllocation, SolveDoesNotAllocateOnceSized) {
  Rng rng(3);
  std::vector<test::OwnedQp> problems;
  for (int i = 0; i < 200; ++i) {
    problems.push_back(test::random_feasible_qp(rng, static_cast<int>(rng.uniform_int(1, 8)),
                                                static_cast<int>(rng.uniform_int(0, 40)),
                                                rng.bernoulli(0.5)));
  }
  std::vector<QpProblemView> views;
  views.reserve(problems.size());
  for (const test::OwnedQp& p : problems) views.push_back(p.view());
  DenseQpSolver solver(8, 40);
  std::vector<QpConstraint> warm;
  warm.reserve(8);
  int solved = 0;
  test::start_counting_allocations();
  for (const QpProblemView& view : views) {
    solved += solver.solve(view) == QpStatus::Solved ? 1 : 0;
    warm.assign(solver.result().active_set.begin(), solver.result().active_set.end());
    solved += solver.solve(view, warm) == QpStatus::Solved ? 1 : 0;
  }
  const long allocations = test::stop_counting_allocations();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(solved, 400);
}

}  // namespace
}  // namespace safeform::qp
