// ReactiveFallback: every tick starts at the first child; a higher-priority success halts a
// lower-priority Running action.
#include <gtest/gtest.h>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

constexpr const char* kTree =
    R"(<ReactiveFallback><Cond name="urgent"/><Act name="a"/></ReactiveFallback>)";

TEST(ReactiveFallback, HigherPrioritySuccessHaltsTheRunningAction) {
  Harness h(kTree);
  h.scripts["urgent"].results = {NodeStatus::Failure, NodeStatus::Failure, NodeStatus::Success};
  h.scripts["a"].otherwise = NodeStatus::Running;
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["urgent"].ticks, 3);
  EXPECT_EQ(h.scripts["a"].ticks, 2);
  EXPECT_EQ(h.scripts["a"].halts, 1);
}

TEST(ReactiveFallback, FailsWhenEveryChildFails) {
  Harness h(kTree);
  h.scripts["urgent"].otherwise = NodeStatus::Failure;
  h.scripts["a"].otherwise = NodeStatus::Failure;
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Failure);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Failure);
  EXPECT_EQ(h.scripts["a"].starts, 2);
}

}  // namespace
}  // namespace safeform::behavior::test
