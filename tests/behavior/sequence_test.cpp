// Sequence: resumes at a Running child; a failure resets it to the first child.
#include <gtest/gtest.h>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

constexpr const char* kTree =
    R"(<Sequence><Act name="a"/><Act name="b"/><Act name="c"/></Sequence>)";

TEST(Sequence, SucceedsWhenEveryChildSucceeds) {
  Harness h(kTree);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  for (const char* name : {"a", "b", "c"}) EXPECT_EQ(h.scripts[name].ticks, 1) << name;
  EXPECT_EQ(h.tree.root()->status(), NodeStatus::Idle);  // a finished root is reset
}

TEST(Sequence, ResumesAtTheRunningChildWithoutReTickingEarlierOnes) {
  Harness h(kTree);
  h.scripts["b"].results = {NodeStatus::Running, NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["a"].ticks, 1);
  EXPECT_EQ(h.scripts["b"].ticks, 3);
  EXPECT_EQ(h.scripts["b"].starts, 1);
  EXPECT_EQ(h.scripts["c"].ticks, 1);
}

TEST(Sequence, FailureStopsAndRestartsFromTheFirstChild) {
  Harness h(kTree);
  h.scripts["b"].results = {NodeStatus::Failure};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Failure);
  EXPECT_EQ(h.scripts["c"].ticks, 0);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["a"].ticks, 2);
}

TEST(Sequence, HaltTreeHaltsOnlyTheRunningChild) {
  Harness h(kTree);
  h.scripts["b"].results = {NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  h.tree.halt_tree();
  EXPECT_EQ(h.scripts["a"].halts, 0);  // a had finished: not halted
  EXPECT_EQ(h.scripts["b"].halts, 1);
  // After the halt the sequence starts over.
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["a"].ticks, 2);
  EXPECT_EQ(h.scripts["b"].starts, 2);
}

}  // namespace
}  // namespace safeform::behavior::test
