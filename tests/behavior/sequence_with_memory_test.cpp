// SequenceWithMemory: a failure keeps the index, so finished children are not re-ticked.
#include <gtest/gtest.h>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

TEST(SequenceWithMemory, RetriesTheFailedChildWithoutReTickingEarlierOnes) {
  Harness h(R"(<SequenceWithMemory><Act name="a"/><Act name="b"/></SequenceWithMemory>)");
  h.scripts["b"].results = {NodeStatus::Failure};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Failure);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["a"].ticks, 1);
  EXPECT_EQ(h.scripts["b"].ticks, 2);
}

TEST(SequenceWithMemory, HaltStartsOver) {
  Harness h(R"(<SequenceWithMemory><Act name="a"/><Act name="b"/></SequenceWithMemory>)");
  h.scripts["b"].results = {NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  h.tree.halt_tree();
  EXPECT_EQ(h.scripts["b"].halts, 1);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["a"].ticks, 2);
}

}  // namespace
}  // namespace safeform::behavior::test
