// Leaves: AlwaysSuccess / AlwaysFailure, the Condition and SyncAction contracts, and
// StatefulActionNode's start / running / halted calls.
#include <gtest/gtest.h>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

TEST(Leaves, AlwaysSuccessAndAlwaysFailure) {
  Harness success(R"(<AlwaysSuccess name="Always"/>)");
  EXPECT_EQ(success.tree.tick_once(), NodeStatus::Success);
  Harness failure(R"(<AlwaysFailure/>)");
  EXPECT_EQ(failure.tree.tick_once(), NodeStatus::Failure);
}

TEST(Leaves, ConditionMayNotReturnRunning) {
  Harness h(R"(<Cond name="c"/>)");
  h.scripts["c"].results = {NodeStatus::Running};
  EXPECT_THROW(h.tree.tick_once(), Error);
}

TEST(Leaves, SyncActionMayNotReturnRunningOrIdle) {
  Scripts scripts;
  Factory factory;
  NodeStatus result = NodeStatus::Running;
  factory.register_simple_action("Sync", [&](TreeNode&) { return result; });
  factory.register_trees_from_text(
      R"(<root BTCPP_format="4"><BehaviorTree><Sync/></BehaviorTree></root>)", "sync.xml");
  Tree tree = factory.create_tree();
  EXPECT_THROW(tree.tick_once(), Error);
  result = NodeStatus::Idle;
  EXPECT_THROW(tree.tick_once(), Error);
  result = NodeStatus::Success;
  EXPECT_EQ(tree.tick_once(), NodeStatus::Success);
}

TEST(Leaves, StatefulActionStartsRunsAndIsHalted) {
  Harness h(R"(<Act name="a"/>)");
  h.scripts["a"].results = {NodeStatus::Running, NodeStatus::Running, NodeStatus::Success,
                            NodeStatus::Running};
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(h.scripts["a"].starts, 1);
  EXPECT_EQ(h.tree.tick_once(), NodeStatus::Running);  // a finished root restarts: on_start again
  EXPECT_EQ(h.scripts["a"].starts, 2);
  h.tree.halt_tree();
  EXPECT_EQ(h.scripts["a"].halts, 1);
  h.tree.halt_tree();  // not Running any more: no second on_halted
  EXPECT_EQ(h.scripts["a"].halts, 1);
}

TEST(Leaves, DestroyingOrReplacingATreeHaltsItsRunningNode) {
  Scripts scripts;
  Factory factory;
  factory.register_node_type<ScriptedAction>("Act", &scripts);
  factory.register_trees_from_text(
      R"(<root BTCPP_format="4"><BehaviorTree><Act name="a"/></BehaviorTree></root>)", "a.xml");
  scripts["a"].otherwise = NodeStatus::Running;
  {
    Tree tree = factory.create_tree();
    EXPECT_EQ(tree.tick_once(), NodeStatus::Running);
  }
  EXPECT_EQ(scripts["a"].halts, 1);
  Tree tree = factory.create_tree();
  EXPECT_EQ(tree.tick_once(), NodeStatus::Running);
  tree = factory.create_tree();
  EXPECT_EQ(scripts["a"].halts, 2);
}

}  // namespace
}  // namespace safeform::behavior::test
