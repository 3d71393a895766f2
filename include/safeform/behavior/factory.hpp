#pragma once
/// @file
/// Registers node types by ID, loads BehaviorTree.CPP v4 XML (../shared/design/behavior-tree.md
/// §A.1–A.3, A.7) and builds trees. Every load error reads "SOURCE:LINE: message".
///
///     behavior::Factory factory;
///     factory.register_node_type<IsObstacleTooClose>("IsObstacleTooClose", &context);
///     factory.register_trees_from_file("trees/formation.xml");
///     behavior::Tree tree = factory.create_tree();   // main_tree_to_execute
///     tree.root_blackboard()->set("d_obs_min", 0.4);
///     tree.tick_once();

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "safeform/behavior/tree_node.hpp"

namespace safeform::behavior {

/// The deepest a built tree may nest, counting every node on the way down, through SubTrees:
/// deeper trees are refused with the SubTree chain that reached the limit.
inline constexpr int kMaxTreeDepth = 1000;

/// The deepest one XML file may nest its elements below <BehaviorTree> (tinyxml2 reads 99 nested
/// elements, <root> and <BehaviorTree> included); a deeper tree can be split into SubTrees.
inline constexpr int kMaxElementDepth = 97;

/// What the factory knows about a registered node type.
struct NodeManifest {
  std::string id;                    ///< registered ID (the XML element name in the compact form)
  NodeKind kind = NodeKind::Action;  ///< category
  PortList ports;                    ///< declared ports
  bool builtin = false;              ///< built-in nodes are left out of the TreeNodesModel
};

/// Builds one node instance.
using NodeBuilder =
    std::function<std::unique_ptr<TreeNode>(const std::string& name, NodeConfig config)>;

/// A built tree: owns its nodes and blackboards. Ticking is single-threaded.
class Tree {
 public:
  Tree() = default;
  Tree(Tree&&) noexcept = default;
  /// Halts this tree's Running nodes, then takes `other`'s.
  Tree& operator=(Tree&& other) noexcept;
  Tree(const Tree&) = delete;
  Tree& operator=(const Tree&) = delete;
  /// Halts whatever is still Running.
  ~Tree();

  /// One tick of the root. When the root finishes (not Running) it is reset to Idle, so the next
  /// tick starts afresh.
  NodeStatus tick_once();
  /// Halts every Running node and resets the tree to Idle.
  void halt_tree();
  /// The blackboard of the main tree.
  [[nodiscard]] const std::shared_ptr<Blackboard>& root_blackboard() const { return blackboard_; }
  /// The root node (null for an empty Tree).
  [[nodiscard]] TreeNode* root() const { return root_; }
  /// Every node, in depth-first order.
  [[nodiscard]] const std::vector<std::unique_ptr<TreeNode>>& nodes() const { return nodes_; }
  /// An indented listing: one node per line with its ID, name and port bindings.
  [[nodiscard]] std::string structure() const;

 private:
  friend class Factory;
  std::vector<std::unique_ptr<TreeNode>> nodes_;
  std::vector<std::shared_ptr<Blackboard>> subtree_blackboards_;
  std::shared_ptr<Blackboard> blackboard_;
  TreeNode* root_ = nullptr;
};

/// Registry of node types and loaded tree definitions.
class Factory {
 public:
  /// A factory with the built-in nodes: Sequence, Fallback, ReactiveSequence, ReactiveFallback,
  /// SequenceWithMemory, Inverter, ForceSuccess, ForceFailure, AlwaysSuccess, AlwaysFailure.
  Factory();
  ~Factory();
  Factory(Factory&&) noexcept;
  Factory& operator=(Factory&&) noexcept;

  /// Registers node type T (derived from ConditionNode, SyncActionNode, StatefulActionNode,
  /// ControlNode or DecoratorNode, with a static `PortList provided_ports()` if it has ports).
  /// Each instance is built as T(name, config, args...).
  /// @throws safeform::Error if the ID is taken or not a legal ID.
  template <class T, class... Args>
  void register_node_type(const std::string& id, Args... args) {
    PortList ports;
    if constexpr (requires { T::provided_ports(); }) ports = T::provided_ports();
    register_builder({id, kind_of<T>(), std::move(ports), false},
                     [args...](const std::string& name, NodeConfig config) {
                       return std::make_unique<T>(name, std::move(config), args...);
                     });
  }
  /// Registers a condition given as a function of the node (to read its ports).
  void register_simple_condition(const std::string& id,
                                 const std::function<NodeStatus(TreeNode&)>& tick,
                                 PortList ports = {});
  /// Registers a synchronous action given as a function of the node.
  void register_simple_action(const std::string& id,
                              const std::function<NodeStatus(TreeNode&)>& tick,
                              PortList ports = {});
  /// Registers a node type from its manifest and builder.
  /// @throws safeform::Error if the ID is taken or not a legal ID.
  void register_builder(NodeManifest manifest, NodeBuilder builder);

  /// Loads the <BehaviorTree> definitions of an XML document; `source` names it in messages and
  /// `<include path>` is resolved against `base_directory`.
  /// @throws safeform::Error "SOURCE:LINE: message" for malformed XML, a wrong root or format,
  ///         an unknown node, a wrong child count, an undeclared port, a literal that does not
  ///         parse, a missing required port, an unsupported script attribute or a duplicate tree.
  void register_trees_from_text(std::string_view xml, const std::string& source,
                                const std::filesystem::path& base_directory = ".");
  /// Loads the <BehaviorTree> definitions of a file (as register_trees_from_text).
  void register_trees_from_file(const std::filesystem::path& file);

  /// Builds tree `tree_id`; an empty ID means main_tree_to_execute of the first loaded document,
  /// or the only tree. `blackboard` becomes the main tree's blackboard (a new one if null).
  /// @throws safeform::Error for an unknown tree, a SubTree cycle, or one blackboard key bound to
  ///         ports of different types.
  [[nodiscard]] Tree create_tree(std::string_view tree_id = {},
                                 std::shared_ptr<Blackboard> blackboard = nullptr) const;

  /// IDs of the loaded trees, sorted.
  [[nodiscard]] std::vector<std::string> tree_ids() const;
  /// Every registered node type, by ID.
  [[nodiscard]] const std::map<std::string, NodeManifest, std::less<>>& manifests() const;
  /// Warnings from loading (a missing BTCPP_format attribute).
  [[nodiscard]] const std::vector<std::string>& warnings() const;
  /// A `<root BTCPP_format="4"><TreeNodesModel>` document listing every non-built-in node type
  /// and its ports, as BehaviorTree.CPP's writeTreeNodesModelXML writes it (for Groot2).
  [[nodiscard]] std::string tree_nodes_model_xml() const;

 private:
  template <class T>
  static constexpr NodeKind kind_of() {
    if constexpr (std::is_base_of_v<ConditionNode, T>) return NodeKind::Condition;
    if constexpr (std::is_base_of_v<ControlNode, T>) return NodeKind::Control;
    if constexpr (std::is_base_of_v<DecoratorNode, T>) return NodeKind::Decorator;
    return NodeKind::Action;
  }

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace safeform::behavior
