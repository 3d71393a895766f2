// Inverter: maps the child's SUCCESS to FAILURE and FAILURE to SUCCESS; RUNNING passes through.
#include <gtest/gtest.h>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

constexpr const char* kTree = R"(<Inverter><Act name="a"/></Inverter>)";

TEST(Inverter, MapsFinishedStatuses) {
  Harness h(kTree);
  h.scripts["a"].results = {NodeStatus::Success, NodeStatus::Failure};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Failure);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["a"].starts, 2);  // the child is reset after it finishes
}

TEST(Inverter, PassesRunningThroughAndHaltsItsChild) {
  Harness h(kTree);
  h.scripts["a"].results = {NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  h.tree.halt_tree();
  EXPECT_EQ(h.scripts["a"].halts, 1);
}

TEST(Inverter, NeedsExactlyOneChild) {
  EXPECT_THROW(Harness(R"(<Inverter><Act name="a"/><Act name="b"/></Inverter>)"), Error);
  EXPECT_THROW(Harness(R"(<Inverter/>)"), Error);
}

}  // namespace
}  // namespace safeform::behavior::test
