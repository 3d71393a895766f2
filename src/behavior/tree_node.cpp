#include "safeform/behavior/tree_node.hpp"

#include <fmt/format.h>

namespace safeform::behavior {

std::string_view to_string(NodeStatus status) {
  switch (status) {
    case NodeStatus::Idle: return "IDLE";
    case NodeStatus::Running: return "RUNNING";
    case NodeStatus::Success: return "SUCCESS";
    case NodeStatus::Failure: return "FAILURE";
  }
  return "UNKNOWN";
}

std::string_view to_string(NodeKind kind) {
  switch (kind) {
    case NodeKind::Action: return "Action";
    case NodeKind::Condition: return "Condition";
    case NodeKind::Control: return "Control";
    case NodeKind::Decorator: return "Decorator";
    case NodeKind::SubTree: return "SubTree";
  }
  return "Unknown";
}

NodeStatus TreeNode::execute_tick() {
  const NodeStatus result = tick();
  if (result == NodeStatus::Idle) {
    throw Error(fmt::format("{}:{}: node '{}' ({}) returned IDLE from tick()", config_.source,
                            config_.line, name_, config_.type_id));
  }
  if (result == NodeStatus::Running &&
      (kind() == NodeKind::Condition ||
       (kind() == NodeKind::Action && dynamic_cast<StatefulActionNode*>(this) == nullptr))) {
    throw Error(
        fmt::format("{}:{}: node '{}' ({}) returned RUNNING, which only a stateful action "
                    "may return",
                    config_.source, config_.line, name_, config_.type_id));
  }
  status_ = result;
  return result;
}

void TreeNode::halt_node() {
  if (status_ == NodeStatus::Running) halt();
  status_ = NodeStatus::Idle;
}

namespace {

// Where a port bound to `key` reads and writes: "{@key}" is the root blackboard's key.
std::pair<Blackboard*, std::string> target(Blackboard& board, const std::string& key) {
  if (!key.empty() && key.front() == '@') return {&board.root(), key.substr(1)};
  return {&board, key};
}

}  // namespace

const PortValue* TreeNode::input_value(const PortBinding& binding) const {
  if (binding.literal) return &*binding.literal;
  const auto [board, key] = target(*config_.blackboard, binding.key);
  return board->find(key);
}

void TreeNode::throw_missing_input(std::string_view port) const {
  const auto binding = config_.ports.find(port);
  const std::string where = binding == config_.ports.end()
                                ? "is not bound"
                                : fmt::format(
                                      "names blackboard entry '{}', which is missing "
                                      "or has the wrong type",
                                      binding->second.key);
  throw Error(fmt::format("{}:{}: node '{}' ({}): input port [{}] {}", config_.source, config_.line,
                          name_, config_.type_id, port, where));
}

void TreeNode::throw_out_of_range(std::string_view port, const PortBinding& binding,
                                  double value) const {
  throw Error(
      fmt::format("{}:{}: node '{}' ({}): input port [{}]: blackboard entry '{}' is {}, "
                  "outside {}",
                  config_.source, config_.line, name_, config_.type_id, port, binding.key, value,
                  binding.range->text()));
}

std::string NumberRange::text() const {
  return fmt::format("{}{}, {}{}", min_open ? '(' : '[', min, max, max_open ? ')' : ']');
}

void TreeNode::set_output(std::string_view port, PortValue value) {
  const auto binding = config_.ports.find(port);
  if (binding == config_.ports.end() || binding->second.key.empty()) return;
  const auto [board, key] = target(*config_.blackboard, binding->second.key);
  board->set(key, std::move(value));
}

NodeStatus StatefulActionNode::tick() {
  return status() == NodeStatus::Idle ? on_start() : on_running();
}

void StatefulActionNode::halt() {
  on_halted();
}

void ControlNode::reset_children() {
  for (TreeNode* child : children_) child->halt_node();
}

}  // namespace safeform::behavior
