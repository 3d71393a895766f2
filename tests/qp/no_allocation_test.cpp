// solve() must not allocate once the solver is sized. This binary replaces the global operator
// new to count allocations (std::vector and every other standard container allocate through it).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "safeform/qp/dense_qp.hpp"
#include "support/random_problems.hpp"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (counting.load()) allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t /*size*/) noexcept {
  std::free(p);
}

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
  counting = true;
  for (const QpProblemView& view : views) {
    solved += solver.solve(view) == QpStatus::Solved ? 1 : 0;
    warm.assign(solver.result().active_set.begin(), solver.result().active_set.end());
    solved += solver.solve(view, warm) == QpStatus::Solved ? 1 : 0;
  }
  counting = false;
  EXPECT_EQ(allocations.load(), 0);
  EXPECT_EQ(solved, 400);
}

}  // namespace
}  // namespace safeform::qp
