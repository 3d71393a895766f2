// Tick and halt semantics follow BehaviorTree.CPP 4 (../shared/design/behavior-tree.md §A.5).
#include "builtin_nodes.hpp"

#include <array>

#include "safeform/behavior/factory.hpp"

namespace safeform::behavior {
namespace {

/// Ticks children in order; resumes at a Running child; Failure resets and fails.
class Sequence final : public ControlNode {
 public:
  using ControlNode::ControlNode;

 private:
  NodeStatus tick() override {
    while (current_ < children().size()) {
      switch (children()[current_]->execute_tick()) {
        case NodeStatus::Running: return NodeStatus::Running;
        case NodeStatus::Failure:
          reset_children();
          current_ = 0;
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

/// Ticks children in order until one succeeds; resumes at a Running child.
class Fallback final : public ControlNode {
 public:
  using ControlNode::ControlNode;

 private:
  NodeStatus tick() override {
    while (current_ < children().size()) {
      switch (children()[current_]->execute_tick()) {
        case NodeStatus::Running: return NodeStatus::Running;
        case NodeStatus::Success:
          reset_children();
          current_ = 0;
          return NodeStatus::Success;
        default: ++current_;
      }
    }
    reset_children();
    current_ = 0;
    return NodeStatus::Failure;
  }
  void halt() override {
    current_ = 0;
    ControlNode::halt();
  }
  std::size_t current_ = 0;
};

/// Ticks every child from the first on each tick; a Running child halts all the others.
class ReactiveSequence final : public ControlNode {
 public:
  using ControlNode::ControlNode;

 private:
  NodeStatus tick() override {
    for (std::size_t i = 0; i < children().size(); ++i) {
      switch (children()[i]->execute_tick()) {
        case NodeStatus::Running:
          for (std::size_t j = 0; j < children().size(); ++j) {
            if (j != i) halt_child(j);
          }
          return NodeStatus::Running;
        case NodeStatus::Failure: reset_children(); return NodeStatus::Failure;
        default: break;
      }
    }
    reset_children();
    return NodeStatus::Success;
  }
};

/// Ticks every child from the first on each tick until one succeeds; a Running child halts all
/// the others, and a success halts a lower-priority Running child.
class ReactiveFallback final : public ControlNode {
 public:
  using ControlNode::ControlNode;

 private:
  NodeStatus tick() override {
    for (std::size_t i = 0; i < children().size(); ++i) {
      switch (children()[i]->execute_tick()) {
        case NodeStatus::Running:
          for (std::size_t j = 0; j < children().size(); ++j) {
            if (j != i) halt_child(j);
          }
          return NodeStatus::Running;
        case NodeStatus::Success: reset_children(); return NodeStatus::Success;
        default: break;
      }
    }
    reset_children();
    return NodeStatus::Failure;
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
  register_builtin<Sequence>(factory, "Sequence", NodeKind::Control);
  register_builtin<SequenceWithMemory>(factory, "SequenceWithMemory", NodeKind::Control);
  register_builtin<Fallback>(factory, "Fallback", NodeKind::Control);
  register_builtin<ReactiveSequence>(factory, "ReactiveSequence", NodeKind::Control);
  register_builtin<ReactiveFallback>(factory, "ReactiveFallback", NodeKind::Control);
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
