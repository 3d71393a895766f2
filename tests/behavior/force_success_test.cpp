// ForceSuccess: maps the child's SUCCESS to SUCCESS and FAILURE to SUCCESS; RUNNING passes through.
#include <gtest/gtest.h>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

constexpr const char* kTree = R"(<ForceSuccess><Act name="a"/></ForceSuccess>)";

TEST(ForceSuccess, MapsFinishedStatuses) {
  Harness h(kTree);
  h.scripts["a"].results = {NodeStatus::Success, NodeStatus::Failure};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["a"].starts, 2);  // the child is reset after it finishes
}

TEST(ForceSuccess, PassesRunningThroughAndHaltsItsChild) {
  Harness h(kTree);
  h.scripts["a"].results = {NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  h.tree.halt_tree();
  EXPECT_EQ(h.scripts["a"].halts, 1);
}

TEST(ForceSuccess, NeedsExactlyOneChild) {
  EXPECT_THROW(Harness(R"(<ForceSuccess><Act name="a"/><Act name="b"/></ForceSuccess>)"), Error);
  EXPECT_THROW(Harness(R"(<ForceSuccess/>)"), Error);
}

}  // namespace
}  // namespace safeform::behavior::test
