// Tick and halt semantics follow BehaviorTree.CPP 4 (../shared/design/behavior-tree.md §A.5).
#include "builtin_nodes.hpp"

#include <array>

#include "safeform/behavior/factory.hpp"

namespace safeform::behavior {
namespace {

/// The status that is not `status` of Success / Failure.
constexpr NodeStatus opposite(NodeStatus status) {
  return status == NodeStatus::Success ? NodeStatus::Failure : NodeStatus::Success;
}

/// Sequence (Stop = Failure) and Fallback (Stop = Success): ticks children in order, resumes at a
/// Running child; the first child that returns Stop resets the node and returns Stop; when every
/// child returned the opposite, the node resets and returns that.
template <NodeStatus Stop>
class OrderedControl final : public ControlNode {
 public:
  using ControlNode::ControlNode;

 private:
  NodeStatus tick() override {
    while (current_ < children().size()) {
      const NodeStatus status = children()[current_]->execute_tick();
      if (status == NodeStatus::Running) return status;
      if (status == Stop) {
        reset_children();
        current_ = 0;
        return Stop;
      }
      ++current_;
    }
    reset_children();
    current_ = 0;
    return opposite(Stop);
  }
  void halt() override {
    current_ = 0;
    ControlNode::halt();
  }
  std::size_t current_ = 0;
};

/// Like Sequence, but a Failure keeps the index (later children are halted), so the next tick
/// retries the failed child.
class SequenceWithMemory final : public ControlNode {
 public:
  using ControlNode::ControlNode;

 private:
  NodeStatus tick() override {
    while (current_ < children().size()) {
      switch (children()[current_]->execute_tick()) {
        case NodeStatus::Running: return NodeStatus::Running;
        case NodeStatus::Failure:
          for (std::size_t j = current_ + 1; j < children().size(); ++j) halt_child(j);
          return NodeStatus::Failure;
        default: ++current_;
      }
    }
    reset_children();
    current_ = 0;
    return NodeStatus::Success;
  }
  void halt() override {
    current_ = 0;
    ControlNode::halt();
  }
  std::size_t current_ = 0;
};

/// ReactiveSequence (Stop = Failure) and ReactiveFallback (Stop = Success): ticks every child from
/// the first on each tick; a Running child halts all the others; Stop resets the children (halting
/// a lower-priority Running one) and returns Stop; when every child returned the opposite, so does
/// the node.
template <NodeStatus Stop>
class ReactiveControl final : public ControlNode {
 public:
  using ControlNode::ControlNode;

 private:
  NodeStatus tick() override {
    for (std::size_t i = 0; i < children().size(); ++i) {
      const NodeStatus status = children()[i]->execute_tick();
      if (status == NodeStatus::Running) {
        for (std::size_t j = 0; j < children().size(); ++j) {
          if (j != i) halt_child(j);
        }
        return status;
      }
      if (status == Stop) {
        reset_children();
        return Stop;
      }
    }
    reset_children();
    return opposite(Stop);
  }
};

/// Returns OnSuccess or OnFailure for the child's Success or Failure; Running passes through.
template <NodeStatus OnSuccess, NodeStatus OnFailure>
class MappingDecorator final : public DecoratorNode {
 public:
  using DecoratorNode::DecoratorNode;

 private:
  NodeStatus tick() override {
    const NodeStatus status = child()->execute_tick();
    if (status == NodeStatus::Running) return status;
    child()->reset_status();
    constexpr std::array<NodeStatus, 2> kResult{OnFailure, OnSuccess};  // [failed, succeeded]
    return kResult[status == NodeStatus::Success ? 1 : 0];
  }
};

template <NodeStatus Result>
class ConstantAction final : public SyncActionNode {
 public:
  using SyncActionNode::SyncActionNode;

 private:
  NodeStatus tick() override { return Result; }
};

template <class T>
void register_builtin(Factory& factory, const std::string& id, NodeKind kind) {
  factory.register_builder({id, kind, {}, true}, [](const std::string& name, NodeConfig config) {
    return std::make_unique<T>(name, std::move(config));
  });
}

}  // namespace

void register_builtin_nodes(Factory& factory) {
  register_builtin<OrderedControl<NodeStatus::Failure>>(factory, "Sequence", NodeKind::Control);
  register_builtin<SequenceWithMemory>(factory, "SequenceWithMemory", NodeKind::Control);
  register_builtin<OrderedControl<NodeStatus::Success>>(factory, "Fallback", NodeKind::Control);
  register_builtin<ReactiveControl<NodeStatus::Failure>>(factory, "ReactiveSequence",
                                                         NodeKind::Control);
  register_builtin<ReactiveControl<NodeStatus::Success>>(factory, "ReactiveFallback",
                                                         NodeKind::Control);
  register_builtin<MappingDecorator<NodeStatus::Failure, NodeStatus::Success>>(factory, "Inverter",
                                                                               NodeKind::Decorator);
  register_builtin<MappingDecorator<NodeStatus::Success, NodeStatus::Success>>(
      factory, "ForceSuccess", NodeKind::Decorator);
  register_builtin<MappingDecorator<NodeStatus::Failure, NodeStatus::Failure>>(
      factory, "ForceFailure", NodeKind::Decorator);
  register_builtin<ConstantAction<NodeStatus::Success>>(factory, "AlwaysSuccess", NodeKind::Action);
  register_builtin<ConstantAction<NodeStatus::Failure>>(factory, "AlwaysFailure", NodeKind::Action);
}

}  // namespace safeform::behavior
