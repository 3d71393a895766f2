// ForceFailure: maps the child's SUCCESS to FAILURE and FAILURE to FAILURE; RUNNING passes through.
#include <gtest/gtest.h>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

constexpr const char* kTree = R"(<ForceFailure><Act name="a"/></ForceFailure>)";

TEST(ForceFailure, MapsFinishedStatuses) {
  Harness h(kTree);
  h.scripts["a"].results = {NodeStatus::Success, NodeStatus::Failure};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Failure);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Failure);
  EXPECT_EQ(h.scripts["a"].starts, 2);  // the child is reset after it finishes
}

TEST(ForceFailure, PassesRunningThroughAndHaltsItsChild) {
  Harness h(kTree);
  h.scripts["a"].results = {NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  h.tree.halt_tree();
  EXPECT_EQ(h.scripts["a"].halts, 1);
}

TEST(ForceFailure, NeedsExactlyOneChild) {
  EXPECT_THROW(Harness(R"(<ForceFailure><Act name="a"/><Act name="b"/></ForceFailure>)"), Error);
  EXPECT_THROW(Harness(R"(<ForceFailure/>)"), Error);
}

}  // namespace
}  // namespace safeform::behavior::test
