#pragma once
/// @file
/// Behavior-tree nodes with BehaviorTree.CPP v4 tick and halt semantics
/// (../shared/design/behavior-tree.md §A.5): the TreeNode base, the leaf kinds users derive from
/// (ConditionNode, SyncActionNode, StatefulActionNode) and the Control and Decorator bases.

#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "safeform/behavior/blackboard.hpp"
#include "safeform/core/error.hpp"

namespace safeform::behavior {

/// The status of a node after a tick. Idle means not ticked since the last reset.
enum class NodeStatus : std::uint8_t { Idle, Running, Success, Failure };

/// "IDLE", "RUNNING", "SUCCESS" or "FAILURE".
[[nodiscard]] std::string_view to_string(NodeStatus status);

/// The category of a node, as in a TreeNodesModel.
enum class NodeKind : std::uint8_t { Action, Condition, Control, Decorator, SubTree };

/// "Action", "Condition", "Control", "Decorator" or "SubTree".
[[nodiscard]] std::string_view to_string(NodeKind kind);

/// Whether a port is read, written or both.
enum class PortDirection : std::uint8_t { Input, Output, InOut };

/// The numbers an int or double port accepts: an interval, each end open or closed. NaN lies in
/// none.
struct NumberRange {
  double min = -std::numeric_limits<double>::infinity();  ///< lower end
  double max = std::numeric_limits<double>::infinity();   ///< upper end
  bool min_open = false;                                  ///< min itself is refused
  bool max_open = false;                                  ///< max itself is refused

  /// Whether `value` lies in the interval.
  [[nodiscard]] constexpr bool contains(double value) const {
    return (min_open ? value > min : value >= min) && (max_open ? value < max : value <= max);
  }
  /// The interval as "[0, inf)".
  [[nodiscard]] std::string text() const;
};

/// A finite number ≥ 0: a distance, a duration, a rate.
inline constexpr NumberRange kNonNegative{0.0, std::numeric_limits<double>::infinity(), false,
                                          true};
/// A number ≥ 0, or inf for "never".
inline constexpr NumberRange kNonNegativeOrInfinite{0.0, std::numeric_limits<double>::infinity(),
                                                    false, false};
/// A finite number > 0.
inline constexpr NumberRange kPositive{0.0, std::numeric_limits<double>::infinity(), true, true};

/// A declared port of a node type.
struct PortInfo {
  std::string name;                                ///< attribute name in the XML
  PortDirection direction = PortDirection::Input;  ///< read, written or both
  PortType type = PortType::String;                ///< value type
  std::optional<std::string> default_value;        ///< used when the XML does not set the port
  std::string description;                         ///< shown in Groot2
  /// Int and double ports: the values accepted, from the XML, the default or the blackboard
  /// (none: every value that parses).
  std::optional<NumberRange> range;

  /// This port, accepting only the numbers in `accepted`.
  [[nodiscard]] PortInfo within(NumberRange accepted) && {
    range = accepted;
    return std::move(*this);
  }
};

/// The ports of a node type.
using PortList = std::vector<PortInfo>;

/// An input port of type T with no default (the XML must set it).
template <class T>
PortInfo input_port(std::string name, std::string description = {}) {
  return {std::move(name), PortDirection::Input,   port_type_of<T>(),
          std::nullopt,    std::move(description), std::nullopt};
}

/// An input port of type T with a default value, written as the XML would write it.
template <class T>
PortInfo input_port(std::string name, std::string default_text, std::string description) {
  return {std::move(name),         PortDirection::Input,   port_type_of<T>(),
          std::move(default_text), std::move(description), std::nullopt};
}

/// An output port of type T.
template <class T>
PortInfo output_port(std::string name, std::string description = {}) {
  return {std::move(name), PortDirection::Output,  port_type_of<T>(),
          std::nullopt,    std::move(description), std::nullopt};
}

/// How one port of a node instance is bound: a literal (already parsed) or a blackboard key.
struct PortBinding {
  std::optional<PortValue> literal;  ///< set for a literal value or a default
  std::string key;                   ///< blackboard key, for "{key}"
  std::optional<NumberRange> range;  ///< the port's accepted numbers, checked on the blackboard's
};

/// What a node instance is built with: its blackboard, its port bindings and where it came from.
struct NodeConfig {
  std::shared_ptr<Blackboard> blackboard;                 ///< the blackboard of its (sub)tree
  std::map<std::string, PortBinding, std::less<>> ports;  ///< every declared port that is bound
  std::string type_id;                                    ///< registered ID
  std::string source;  ///< file (or text source) it was loaded from
  int line = 0;        ///< line of its XML element
};

/// Base of every node. Ticks go through execute_tick(), halts through halt_node().
class TreeNode {
 public:
  /// A node named `name` (the XML name attribute, or its ID).
  TreeNode(std::string name, NodeConfig config)
      : name_(std::move(name)), config_(std::move(config)) {}
  virtual ~TreeNode() = default;
  TreeNode(const TreeNode&) = delete;
  TreeNode& operator=(const TreeNode&) = delete;

  /// Ticks the node and records its status.
  /// @throws safeform::Error if tick() returns Idle or a leaf breaks its contract.
  NodeStatus execute_tick();
  /// Halts the node if it is Running, then resets it to Idle.
  void halt_node();
  /// Sets the status back to Idle without halting.
  void reset_status() { status_ = NodeStatus::Idle; }

  /// The category of this node.
  [[nodiscard]] virtual NodeKind kind() const = 0;
  /// The instance name.
  [[nodiscard]] const std::string& name() const { return name_; }
  /// The registered ID.
  [[nodiscard]] const std::string& type_id() const { return config_.type_id; }
  /// The status of the last tick (Idle after a reset).
  [[nodiscard]] NodeStatus status() const { return status_; }
  /// The node's configuration (bindings, source line).
  [[nodiscard]] const NodeConfig& config() const { return config_; }

  /// The value of input port `port` converted to T: its literal, its default, or the blackboard
  /// entry it names. nullopt if the entry is missing or does not convert.
  /// @throws safeform::Error naming the node, its line and the port if a blackboard number lies
  ///         outside the port's range (literals and defaults are checked when the tree loads).
  template <class T>
  [[nodiscard]] std::optional<T> get_input(std::string_view port) const {
    const auto binding = config_.ports.find(port);
    if (binding == config_.ports.end()) return std::nullopt;
    const PortValue* value = input_value(binding->second);
    if (value == nullptr) return std::nullopt;
    std::optional<T> converted = convert_port_value<T>(*value);
    if constexpr (std::is_same_v<T, double> || std::is_same_v<T, int>) {
      const PortBinding& b = binding->second;
      if (converted && !b.literal && b.range && !b.range->contains(*converted)) {
        throw_out_of_range(port, b, static_cast<double>(*converted));
      }
    }
    return converted;
  }
  /// The value of input port `port`.
  /// @throws safeform::Error naming the node, its line and the port if it has no value.
  template <class T>
  [[nodiscard]] T require_input(std::string_view port) const {
    std::optional<T> value = get_input<T>(port);
    if (!value) throw_missing_input(port);
    return *value;
  }
  /// Writes `value` to the blackboard key output port `port` is bound to (nothing if unbound).
  void set_output(std::string_view port, PortValue value);

 protected:
  /// One tick of this node's logic.
  virtual NodeStatus tick() = 0;
  /// Stops a Running node (the default does nothing).
  virtual void halt() {}

 private:
  // The literal of a bound port, or the blackboard entry it names (null if missing).
  [[nodiscard]] const PortValue* input_value(const PortBinding& binding) const;
  [[noreturn]] void throw_missing_input(std::string_view port) const;
  // `value`, read from the blackboard for `port`, lies outside the port's range.
  [[noreturn]] void throw_out_of_range(std::string_view port, const PortBinding& binding,
                                       double value) const;

  std::string name_;
  NodeConfig config_;
  NodeStatus status_ = NodeStatus::Idle;
};

/// A leaf that checks something: returns Success or Failure, never Running.
class ConditionNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  [[nodiscard]] NodeKind kind() const final { return NodeKind::Condition; }
};

/// A leaf action that finishes in the tick that starts it (Success or Failure, never Running).
class SyncActionNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  [[nodiscard]] NodeKind kind() const final { return NodeKind::Action; }
};

/// A leaf action that may run over several ticks: on_start() on the first tick from Idle,
/// on_running() on later ticks, on_halted() when a parent halts it while Running.
class StatefulActionNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  [[nodiscard]] NodeKind kind() const final { return NodeKind::Action; }

 protected:
  /// First tick after Idle.
  virtual NodeStatus on_start() = 0;
  /// Ticks while Running.
  virtual NodeStatus on_running() = 0;
  /// Called when halted while Running.
  virtual void on_halted() = 0;

 private:
  NodeStatus tick() final;
  void halt() final;
};

/// A node with one or more children (Sequence, Fallback, ...). Children are owned by the Tree.
class ControlNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  [[nodiscard]] NodeKind kind() const final { return NodeKind::Control; }
  /// Appends a child (the loader does this).
  void add_child(TreeNode* child) { children_.push_back(child); }
  /// The children in tick order.
  [[nodiscard]] const std::vector<TreeNode*>& children() const { return children_; }

 protected:
  /// Halts child i if it is Running and resets it to Idle.
  void halt_child(std::size_t i) { children_[i]->halt_node(); }
  /// Halts and resets every child.
  void reset_children();
  /// Halts and resets every child.
  void halt() override { reset_children(); }

 private:
  std::vector<TreeNode*> children_;
};

/// A node with exactly one child (Inverter, ForceSuccess, ...). The child is owned by the Tree.
class DecoratorNode : public TreeNode {
 public:
  using TreeNode::TreeNode;
  [[nodiscard]] NodeKind kind() const override { return NodeKind::Decorator; }
  /// Sets the child (the loader does this).
  void set_child(TreeNode* child) { child_ = child; }
  /// The child.
  [[nodiscard]] TreeNode* child() const { return child_; }

 protected:
  /// Halts the child if it is Running and resets it.
  void halt() override { child_->halt_node(); }

 private:
  TreeNode* child_ = nullptr;
};

}  // namespace safeform::behavior
