#pragma once
// Scripted fake nodes for the behavior-tree tests: each instance returns the statuses queued for
// its name, one per tick (then `otherwise`), and counts its ticks and halts.
#include <deque>
#include <map>
#include <string>

#include "safeform/behavior/factory.hpp"

namespace safeform::behavior::test {

/// What one named fake node returns and what happened to it.
struct Script {
  std::deque<NodeStatus> results;              ///< next statuses, front first
  NodeStatus otherwise = NodeStatus::Success;  ///< once results run out
  int ticks = 0;                               ///< ticks received
  int halts = 0;                               ///< halts received while Running
  int starts = 0;                              ///< on_start calls (stateful actions)

  NodeStatus next() {
    ++ticks;
    if (results.empty()) return otherwise;
    const NodeStatus status = results.front();
    results.pop_front();
    return status;
  }
};

using Scripts = std::map<std::string, Script>;

/// A stateful action ("Act") driven by its script.
class ScriptedAction final : public StatefulActionNode {
 public:
  ScriptedAction(const std::string& name, NodeConfig config, Scripts* scripts)
      : StatefulActionNode(name, std::move(config)), script_(&(*scripts)[name]) {}

 private:
  NodeStatus on_start() override {
    ++script_->starts;
    return script_->next();
  }
  NodeStatus on_running() override { return script_->next(); }
  void on_halted() override { ++script_->halts; }
  Script* script_;
};

/// A condition ("Cond") driven by its script.
class ScriptedCondition final : public ConditionNode {
 public:
  ScriptedCondition(const std::string& name, NodeConfig config, Scripts* scripts)
      : ConditionNode(name, std::move(config)), script_(&(*scripts)[name]) {}

 private:
  NodeStatus tick() override { return script_->next(); }
  Script* script_;
};

/// A factory with Act and Cond registered, and the tree of one XML body built from it.
struct Harness {
  Scripts scripts;
  Factory factory;
  Tree tree;

  /// `body` is the single child of <BehaviorTree ID="Main">.
  explicit Harness(const std::string& body) {
    factory.register_node_type<ScriptedAction>("Act", &scripts);
    factory.register_node_type<ScriptedCondition>("Cond", &scripts);
    factory.register_trees_from_text(
        "<root BTCPP_format=\"4\"><BehaviorTree ID=\"Main\">" + body + "</BehaviorTree></root>",
        "test.xml");
    tree = factory.create_tree("Main");
  }
};

}  // namespace safeform::behavior::test
