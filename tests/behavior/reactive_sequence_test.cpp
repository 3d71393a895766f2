// ReactiveSequence: every tick starts at the first child; a failing condition halts the action.
#include <gtest/gtest.h>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

constexpr const char* kTree =
    R"(<ReactiveSequence><Cond name="guard"/><Act name="a"/><Act name="b"/></ReactiveSequence>)";

TEST(ReactiveSequence, ReChecksConditionsEveryTick) {
  Harness h(kTree);
  h.scripts["a"].results = {NodeStatus::Running, NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["guard"].ticks, 3);
  EXPECT_EQ(h.scripts["a"].starts, 1);
  EXPECT_EQ(h.scripts["b"].ticks, 1);
}

TEST(ReactiveSequence, FailingConditionHaltsTheRunningAction) {
  Harness h(kTree);
  h.scripts["guard"].results = {NodeStatus::Success, NodeStatus::Failure};
  h.scripts["a"].results = {NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Failure);
  EXPECT_EQ(h.scripts["a"].halts, 1);
  EXPECT_EQ(h.scripts["a"].ticks, 1);
}

TEST(ReactiveSequence, RunningChildHaltsTheOthers) {
  // b runs; on the next tick a runs again (it is re-ticked from Idle) and b is halted.
  Harness h(kTree);
  h.scripts["b"].results = {NodeStatus::Running};
  h.scripts["a"].results = {NodeStatus::Success, NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.scripts["b"].halts, 1);
  EXPECT_EQ(h.scripts["a"].starts, 2);
}

}  // namespace
}  // namespace safeform::behavior::test
