// Fallback: the first success wins; resumes at a Running child.
#include <gtest/gtest.h>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

constexpr const char* kTree =
    R"(<Fallback><Cond name="c1"/><Act name="a"/><Act name="b"/></Fallback>)";

TEST(Fallback, FirstSuccessStopsTheScan) {
  Harness h(kTree);
  h.scripts["c1"].otherwise = NodeStatus::Failure;
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["a"].ticks, 1);
  EXPECT_EQ(h.scripts["b"].ticks, 0);
}

TEST(Fallback, FailsWhenEveryChildFails) {
  Harness h(kTree);
  for (const char* name : {"c1", "a", "b"}) h.scripts[name].otherwise = NodeStatus::Failure;
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Failure);
  for (const char* name : {"c1", "a", "b"}) EXPECT_EQ(h.scripts[name].ticks, 1) << name;
}

TEST(Fallback, ResumesAtTheRunningChildAndSkipsHigherPriorityConditions) {
  Harness h(kTree);
  h.scripts["c1"].otherwise = NodeStatus::Failure;
  h.scripts["a"].results = {NodeStatus::Running, NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  h.scripts["c1"].otherwise = NodeStatus::Success;  // would win, but is not looked at
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["c1"].ticks, 1);
  EXPECT_EQ(h.scripts["a"].ticks, 3);
}

TEST(Fallback, HaltStopsTheRunningChild) {
  Harness h(kTree);
  h.scripts["c1"].otherwise = NodeStatus::Failure;
  h.scripts["a"].results = {NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  h.tree.halt_tree();
  EXPECT_EQ(h.scripts["a"].halts, 1);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["c1"].ticks, 2);  // starts over from the first child
}

}  // namespace
}  // namespace safeform::behavior::test
