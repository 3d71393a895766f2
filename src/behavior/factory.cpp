// BehaviorTree.CPP v4 XML loader (../shared/design/behavior-tree.md §A.1–A.3, A.7).
#include "safeform/behavior/factory.hpp"

#include <fmt/format.h>
#include <tinyxml2.h>

#include <algorithm>
#include <array>
#include <set>
#include <system_error>
#include <utility>

#include "builtin_nodes.hpp"
#include "safeform/core/text_file.hpp"

namespace safeform::behavior {
namespace {

/// One XML element, copied out of tinyxml2 so that definitions outlive their documents.
struct Element {
  std::string tag;
  std::vector<std::pair<std::string, std::string>> attributes;
  int line = 0;
  std::vector<Element> children;

  [[nodiscard]] const std::string* attribute(std::string_view key) const {
    for (const auto& [name, value] : attributes) {
      if (name == key) return &value;
    }
    return nullptr;
  }
};

/// A <BehaviorTree> definition.
struct TreeDefinition {
  std::string id;
  std::string source;
  int line = 0;
  Element root;
};

constexpr std::array<std::string_view, 8> kScriptAttributes = {
    "_skipIf",    "_successIf", "_failureIf", "_while",
    "_onSuccess", "_onFailure", "_onHalted",  "_post"};
constexpr std::array<std::string_view, 4> kExplicitTags = {"Action", "Condition", "Control",
                                                           "Decorator"};

template <std::size_t N>
bool contains(const std::array<std::string_view, N>& names, std::string_view name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

Element copy_element(const tinyxml2::XMLElement& xml) {
  Element out{xml.Name(), {}, xml.GetLineNum(), {}};
  for (const tinyxml2::XMLAttribute* a = xml.FirstAttribute(); a != nullptr; a = a->Next()) {
    out.attributes.emplace_back(a->Name(), a->Value());
  }
  for (const tinyxml2::XMLElement* c = xml.FirstChildElement(); c != nullptr;
       c = c->NextSiblingElement()) {
    out.children.push_back(copy_element(*c));
  }
  return out;
}

/// BT.CPP's name rule (4.8.4+): no whitespace, no < > & " ' / \ : * ? | . and no control chars.
bool is_legal_id(std::string_view id) {
  if (id.empty() || id == "Root" || id == "root") return false;
  return std::none_of(id.begin(), id.end(), [](char c) {
    return static_cast<unsigned char>(c) < 0x20 ||
           std::string_view(" <>&\"'/\\:*?|.").find(c) != std::string_view::npos;
  });
}

/// "{key}" → key (trimmed), "{=}" → the port name; nullopt for a literal.
std::optional<std::string> blackboard_key(std::string_view value, std::string_view port) {
  if (value.size() < 2 || value.front() != '{' || value.back() != '}') return std::nullopt;
  std::string_view key = value.substr(1, value.size() - 2);
  while (!key.empty() && key.front() == ' ') key.remove_prefix(1);
  while (!key.empty() && key.back() == ' ') key.remove_suffix(1);
  if (key == "=") return std::string(port);
  return std::string(key);
}

// Whether a parsed value lies in the port's range (a port without one, or a non-number, accepts
// it).
bool in_range(const PortInfo& port, const PortValue& value) {
  if (!port.range) return true;
  if (const double* number = std::get_if<double>(&value)) return port.range->contains(*number);
  if (const int* number = std::get_if<int>(&value)) return port.range->contains(*number);
  return true;
}

[[noreturn]] void fail(const std::string& source, int line, std::string_view message) {
  throw Error(fmt::format("{}:{}: {}", source, line, message));
}

/// The port bindings of an element: literals parsed, keys extracted, defaults filled in.
std::map<std::string, PortBinding, std::less<>> bind_ports(const Element& e,
                                                           const NodeManifest& manifest,
                                                           const std::string& source) {
  std::map<std::string, PortBinding, std::less<>> bindings;
  for (const auto& attribute : e.attributes) {
    const std::string& name = attribute.first;
    const std::string& value = attribute.second;
    if (name == "name" || name == "ID" || name.empty() ||
        !std::isalpha(static_cast<unsigned char>(name.front()))) {
      continue;  // the instance name, the explicit ID, or a non-port attribute (_uid, ...)
    }
    const auto port = std::find_if(manifest.ports.begin(), manifest.ports.end(),
                                   [&](const PortInfo& p) { return p.name == name; });
    if (port == manifest.ports.end()) {
      fail(source, e.line,
           fmt::format("a port with name [{}] is found in the XML, but {} does "
                       "not declare it",
                       name, manifest.id));
    }
    if (auto key = blackboard_key(value, name)) {
      if (key->empty()) fail(source, e.line, fmt::format("port [{}]: empty blackboard key", name));
      bindings[name] = {std::nullopt, *key, port->range};
      continue;
    }
    if (port->direction != PortDirection::Input) {
      fail(source, e.line,
           fmt::format("output port [{}] of {} must name a blackboard key "
                       "{{key}}, not the literal '{}'",
                       name, manifest.id, value));
    }
    std::optional<PortValue> literal = parse_port_value(port->type, value);
    if (!literal) {
      fail(source, e.line,
           fmt::format("port [{}] of {}: '{}' is not a valid {}", name, manifest.id, value,
                       to_string(port->type)));
    }
    if (!in_range(*port, *literal)) {
      fail(source, e.line,
           fmt::format("port [{}] of {}: {} is outside {}", name, manifest.id, value,
                       port->range->text()));
    }
    bindings[name] = {std::move(literal), {}, port->range};
  }
  for (const PortInfo& port : manifest.ports) {
    if (bindings.contains(port.name) || port.direction == PortDirection::Output) continue;
    if (!port.default_value) {
      fail(source, e.line,
           fmt::format("{} needs input port [{}], which has no default", manifest.id, port.name));
    }
    bindings[port.name] = {parse_port_value(port.type, *port.default_value), {}, port.range};
  }
  return bindings;
}

}  // namespace

struct Factory::Impl {
  std::map<std::string, NodeManifest, std::less<>> manifests;
  std::map<std::string, NodeBuilder, std::less<>> builders;
  std::map<std::string, TreeDefinition, std::less<>> trees;
  std::string main_tree;
  std::string main_location;  // "SOURCE:LINE" of the first document's <root>, empty before one
  bool any_document = false;
  std::vector<std::string> warnings;
  std::vector<std::filesystem::path> loading;  // files being loaded, to reject include cycles

  /// The registered type an element names, checking the compact/explicit forms.
  [[nodiscard]] const NodeManifest& manifest_of(const Element& e, const std::string& source) const {
    std::string id = e.tag;
    if (contains(kExplicitTags, e.tag)) {
      const std::string* explicit_id = e.attribute("ID");
      if (explicit_id == nullptr) fail(source, e.line, fmt::format("<{}> needs an ID", e.tag));
      id = *explicit_id;
    } else if (e.attribute("ID") != nullptr) {
      fail(source, e.line,
           fmt::format("attribute [ID] is not allowed in <{}> (the compact form "
                       "names the type by its element)",
                       e.tag));
    }
    const auto found = manifests.find(id);
    if (found == manifests.end()) {
      fail(source, e.line, fmt::format("node not recognized: {}", id));
    }
    return found->second;
  }

  /// Checks one node element and everything below it (no tree is built).
  void validate(const Element& e, const std::string& source) const {
    for (const auto& [name, value] : e.attributes) {
      if (contains(kScriptAttributes, name)) {
        fail(source, e.line,
             fmt::format("attribute [{}] holds a script, which safeform does not "
                         "support",
                         name));
      }
    }
    if (e.tag == "SubTree") {
      if (e.attribute("ID") == nullptr) fail(source, e.line, "<SubTree> needs an ID");
      if (!e.children.empty()) fail(source, e.line, "<SubTree> must have no children");
      if (const std::string* autoremap = e.attribute("_autoremap");
          autoremap != nullptr && !parse_port_value(PortType::Bool, *autoremap)) {
        fail(source, e.line, fmt::format("_autoremap='{}' is not a bool", *autoremap));
      }
      return;
    }
    const NodeManifest& manifest = manifest_of(e, source);
    const std::size_t children = e.children.size();
    switch (manifest.kind) {
      case NodeKind::Control:
        if (children == 0) {
          fail(source, e.line,
               fmt::format("control node {} needs at least one child", manifest.id));
        }
        break;
      case NodeKind::Decorator:
        if (children != 1) {
          fail(source, e.line,
               fmt::format("decorator {} needs exactly one child, has {}", manifest.id, children));
        }
        break;
      default:
        if (children != 0) {
          fail(source, e.line,
               fmt::format("{} {} must have no children, has {}", to_string(manifest.kind),
                           manifest.id, children));
        }
    }
    (void)bind_ports(e, manifest, source);
    for (const Element& child : e.children) validate(child, source);
  }

  void load(std::string_view xml, const std::string& source,
            const std::filesystem::path& base_directory);
};

Factory::Factory() : impl_(std::make_unique<Impl>()) {
  register_builtin_nodes(*this);
}
Factory::~Factory() = default;
Factory::Factory(Factory&&) noexcept = default;
Factory& Factory::operator=(Factory&&) noexcept = default;

void Factory::register_builder(NodeManifest manifest, NodeBuilder builder) {
  if (!is_legal_id(manifest.id)) {
    throw Error(fmt::format("'{}' is not a legal node ID (no spaces or < > & \" ' / \\ : * ? | .)",
                            manifest.id));
  }
  if (impl_->manifests.contains(manifest.id)) {
    throw Error(fmt::format("node ID '{}' is already registered", manifest.id));
  }
  for (const PortInfo& port : manifest.ports) {
    if (!is_legal_id(port.name) || !std::isalpha(static_cast<unsigned char>(port.name.front()))) {
      throw Error(fmt::format("node {}: '{}' is not a legal port name", manifest.id, port.name));
    }
    const std::optional<PortValue> default_value =
        port.default_value ? parse_port_value(port.type, *port.default_value) : std::nullopt;
    if (port.default_value && !default_value) {
      throw Error(fmt::format("node {}: default '{}' of port [{}] is not a valid {}", manifest.id,
                              *port.default_value, port.name, to_string(port.type)));
    }
    if (default_value && !in_range(port, *default_value)) {
      throw Error(fmt::format("node {}: default '{}' of port [{}] is outside {}", manifest.id,
                              *port.default_value, port.name, port.range->text()));
    }
  }
  const std::string id = manifest.id;
  impl_->manifests.emplace(id, std::move(manifest));
  impl_->builders.emplace(id, std::move(builder));
}

namespace {

/// A leaf whose tick is a function of the node.
template <class Base>
class SimpleLeaf final : public Base {
 public:
  SimpleLeaf(const std::string& name, NodeConfig config,
             std::function<NodeStatus(TreeNode&)> function)
      : Base(name, std::move(config)), function_(std::move(function)) {}

 private:
  NodeStatus tick() override { return function_(*this); }
  std::function<NodeStatus(TreeNode&)> function_;
};

}  // namespace

void Factory::register_simple_condition(const std::string& id,
                                        const std::function<NodeStatus(TreeNode&)>& tick,
                                        PortList ports) {
  register_builder({id, NodeKind::Condition, std::move(ports), false},
                   [tick](const std::string& name, NodeConfig config) {
                     return std::make_unique<SimpleLeaf<ConditionNode>>(name, std::move(config),
                                                                        tick);
                   });
}

void Factory::register_simple_action(const std::string& id,
                                     const std::function<NodeStatus(TreeNode&)>& tick,
                                     PortList ports) {
  register_builder({id, NodeKind::Action, std::move(ports), false}, [tick](const std::string& name,
                                                                           NodeConfig config) {
    return std::make_unique<SimpleLeaf<SyncActionNode>>(name, std::move(config), tick);
  });
}

void Factory::Impl::load(std::string_view xml, const std::string& source,
                         const std::filesystem::path& base_directory) {
  require_no_nul(xml, source);
  tinyxml2::XMLDocument document;
  if (document.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
    if (document.ErrorID() == tinyxml2::XML_ELEMENT_DEPTH_EXCEEDED) {
      fail(source, document.ErrorLineNum(),
           fmt::format("elements nest deeper than {} levels below <BehaviorTree>, the most "
                       "safeform reads from one file; split the tree into SubTrees",
                       kMaxElementDepth));
    }
    fail(source, document.ErrorLineNum(),
         fmt::format("malformed XML: {}", document.ErrorStr() ? document.ErrorStr() : "?"));
  }
  const tinyxml2::XMLElement* root = document.RootElement();
  if (root == nullptr) fail(source, 1, "the XML has no elements");
  if (std::string_view(root->Name()) != "root") {
    fail(source, root->GetLineNum(),
         fmt::format("the XML must have a root node called <root>, not <{}>", root->Name()));
  }
  if (const char* format = root->Attribute("BTCPP_format")) {
    if (std::string_view(format) != "4") {
      fail(source, root->GetLineNum(),
           fmt::format("BTCPP_format=\"{}\" is not supported (only \"4\")", format));
    }
  } else {
    warnings.push_back(
        fmt::format("{}:{}: <root> should contain the attribute "
                    "[BTCPP_format=\"4\"]",
                    source, root->GetLineNum()));
  }
  // The first document loaded (not one it includes) names the main tree.
  const bool first_document = !any_document;
  if (first_document) main_location = fmt::format("{}:{}", source, root->GetLineNum());
  any_document = true;
  // Definitions are staged and committed only if the whole document (and its includes) is valid.
  std::vector<TreeDefinition> staged;
  std::set<std::string, std::less<>> staged_ids;  // their IDs, for the duplicate test
  int anonymous = 0;
  std::size_t tree_count = 0;
  for (const tinyxml2::XMLElement* c = root->FirstChildElement(); c != nullptr;
       c = c->NextSiblingElement()) {
    tree_count += std::string_view(c->Name()) == "BehaviorTree" ? 1 : 0;
  }
  for (const tinyxml2::XMLElement* c = root->FirstChildElement(); c != nullptr;
       c = c->NextSiblingElement()) {
    const std::string_view tag = c->Name();
    if (tag == "TreeNodesModel") continue;
    if (tag == "include") {
      const char* path = c->Attribute("path");
      if (path == nullptr) fail(source, c->GetLineNum(), "<include> needs a path");
      const std::filesystem::path file = base_directory / path;
      std::error_code resolve_error;  // e.g. a name too long for the file system
      const std::filesystem::path canonical =
          std::filesystem::weakly_canonical(file, resolve_error);
      if (resolve_error) {
        fail(source, c->GetLineNum(),
             fmt::format("<include path=\"{}\">: cannot resolve the path: {}", path,
                         resolve_error.message()));
      }
      if (std::find(loading.begin(), loading.end(), canonical) != loading.end()) {
        fail(source, c->GetLineNum(), fmt::format("<include path=\"{}\"> includes itself", path));
      }
      std::string text;
      try {
        text = read_text_file(file);
      } catch (const Error& e) {
        fail(source, c->GetLineNum(), fmt::format("<include path=\"{}\">: {}", path, e.what()));
      }
      loading.push_back(canonical);
      load(text, file.string(), file.parent_path());
      loading.pop_back();
      continue;
    }
    if (tag != "BehaviorTree") {
      fail(source, c->GetLineNum(),
           fmt::format("<{}> is not allowed under <root> (expected <BehaviorTree>, <include> or "
                       "<TreeNodesModel>)",
                       tag));
    }
    const char* id_attribute = c->Attribute("ID");
    if (id_attribute == nullptr && tree_count > 1) {
      fail(source, c->GetLineNum(), "<BehaviorTree> needs an ID when a file holds several trees");
    }
    std::string id = id_attribute ? id_attribute : fmt::format("BehaviorTree_{}", anonymous++);
    if (!is_legal_id(id)) {
      fail(source, c->GetLineNum(), fmt::format("'{}' is not a legal tree ID", id));
    }
    if (manifests.contains(id)) {
      fail(source, c->GetLineNum(), fmt::format("tree ID '{}' is the name of a node type", id));
    }
    if (trees.contains(id) || !staged_ids.insert(id).second) {
      fail(source, c->GetLineNum(), fmt::format("tree '{}' is defined twice", id));
    }
    int children = 0;
    for (const tinyxml2::XMLElement* g = c->FirstChildElement(); g != nullptr;
         g = g->NextSiblingElement()) {
      ++children;
    }
    if (children != 1) {
      fail(source, c->GetLineNum(),
           fmt::format("<BehaviorTree ID=\"{}\"> must have exactly one child, has {}", id,
                       children));
    }
    TreeDefinition definition{id, source, c->GetLineNum(), copy_element(*c->FirstChildElement())};
    validate(definition.root, source);
    staged.push_back(std::move(definition));
  }
  if (first_document) {
    if (const char* main = root->Attribute("main_tree_to_execute")) main_tree = main;
  }
  for (TreeDefinition& definition : staged) trees.emplace(definition.id, std::move(definition));
}

void Factory::register_trees_from_text(std::string_view xml, const std::string& source,
                                       const std::filesystem::path& base_directory) {
  impl_->load(xml, source, base_directory);
}

void Factory::register_trees_from_file(const std::filesystem::path& file) {
  const std::string text = read_text_file(file);
  std::error_code resolve_error;
  std::filesystem::path canonical = std::filesystem::weakly_canonical(file, resolve_error);
  if (resolve_error) {
    throw Error(
        fmt::format("{}: cannot resolve the path: {}", file.string(), resolve_error.message()));
  }
  impl_->loading.push_back(std::move(canonical));
  try {
    impl_->load(text, file.string(), file.parent_path());
  } catch (...) {
    impl_->loading.pop_back();
    throw;
  }
  impl_->loading.pop_back();
}

namespace {

/// Builds the nodes of one tree definition, recursing into SubTrees.
class TreeBuilder {
 public:
  TreeBuilder(const std::map<std::string, NodeManifest, std::less<>>& manifests,
              const std::map<std::string, NodeBuilder, std::less<>>& builders,
              const std::map<std::string, TreeDefinition, std::less<>>& trees,
              std::vector<std::unique_ptr<TreeNode>>& nodes,
              std::vector<std::shared_ptr<Blackboard>>& blackboards)
      : manifests_(manifests),
        builders_(builders),
        trees_(trees),
        nodes_(nodes),
        blackboards_(blackboards) {}

  TreeNode* build_tree(const TreeDefinition& tree, const std::shared_ptr<Blackboard>& board) {
    stack_.push_back(tree.id);
    std::map<std::string, PortType, std::less<>> key_types;
    TreeNode* root = build(tree.root, tree.source, board, key_types);
    stack_.pop_back();
    return root;
  }

 private:
  TreeNode* build(const Element& e, const std::string& source,
                  const std::shared_ptr<Blackboard>& board,
                  std::map<std::string, PortType, std::less<>>& key_types) {
    if (depth_ == kMaxTreeDepth) {
      constexpr std::size_t kShown = 3;  // trees named at each end of the chain
      const std::string chain =
          stack_.size() <= 2 * kShown
              ? fmt::format("{}", fmt::join(stack_, " -> "))
              : fmt::format("{} -> ... -> {} ({} trees)",
                            fmt::join(stack_.begin(), stack_.begin() + kShown, " -> "),
                            fmt::join(stack_.end() - kShown, stack_.end(), " -> "), stack_.size());
      throw Error(fmt::format(
          "{}:{}: the tree nests deeper than {} nodes, the most safeform builds (through the "
          "SubTrees {})",
          source, e.line, kMaxTreeDepth, chain));
    }
    const DepthGuard guard(depth_);
    if (e.tag == "SubTree") return build_subtree(e, source, board);
    const std::string* type_id = contains(kExplicitTags, e.tag) ? e.attribute("ID") : &e.tag;
    if (type_id == nullptr) {  // load-time validation guarantees it; keep the message anyway
      throw Error(fmt::format("{}:{}: <{}> needs an ID", source, e.line, e.tag));
    }
    const std::string& id = *type_id;
    const NodeManifest& manifest = manifests_.find(id)->second;
    NodeConfig config{board, bind_ports(e, manifest, source), id, source, e.line};
    for (const auto& bound : config.ports) {
      const std::string& port = bound.first;
      const PortBinding& binding = bound.second;
      if (binding.key.empty()) continue;
      const PortInfo& info = *std::find_if(manifest.ports.begin(), manifest.ports.end(),
                                           [&](const PortInfo& p) { return p.name == port; });
      if (info.type == PortType::String) continue;  // strings convert to anything
      const auto [known, inserted] = key_types.emplace(binding.key, info.type);
      if (!inserted && known->second != info.type) {
        throw Error(fmt::format(
            "{}:{}: port [{}] of {} binds blackboard key '{}' as {}, but "
            "another port binds it as {}",
            source, e.line, port, id, binding.key, to_string(info.type), to_string(known->second)));
      }
    }
    const std::string* name = e.attribute("name");
    std::unique_ptr<TreeNode> node =
        builders_.find(id)->second(name ? *name : id, std::move(config));
    TreeNode* raw = node.get();
    nodes_.push_back(std::move(node));
    for (const Element& child : e.children) {
      TreeNode* built = build(child, source, board, key_types);
      if (auto* control = dynamic_cast<ControlNode*>(raw)) {
        control->add_child(built);
      } else if (auto* decorator = dynamic_cast<DecoratorNode*>(raw)) {
        decorator->set_child(built);
      }
    }
    return raw;
  }

  TreeNode* build_subtree(const Element& e, const std::string& source,
                          const std::shared_ptr<Blackboard>& parent) {
    const std::string& id = *e.attribute("ID");
    const auto tree = trees_.find(id);
    if (tree == trees_.end()) {
      throw Error(fmt::format("{}:{}: <SubTree ID=\"{}\">: no tree with that ID is loaded", source,
                              e.line, id));
    }
    if (std::find(stack_.begin(), stack_.end(), id) != stack_.end()) {
      throw Error(fmt::format("{}:{}: <SubTree ID=\"{}\"> makes a cycle: {} -> {}", source, e.line,
                              id, fmt::join(stack_, " -> "), id));
    }
    std::shared_ptr<Blackboard> board = Blackboard::create(parent);
    blackboards_.push_back(board);
    for (const auto& [key, value] : e.attributes) {
      if (key == "ID" || key == "name" || key.empty() ||
          !std::isalpha(static_cast<unsigned char>(key.front()))) {
        continue;
      }
      if (auto parent_key = blackboard_key(value, key)) {
        board->add_remapping(key, *parent_key);
      } else if (auto as_int = parse_port_value(PortType::Int, value)) {
        board->set(key, *as_int);
      } else if (auto as_double = parse_port_value(PortType::Double, value)) {
        board->set(key, *as_double);
      } else {
        board->set(key, value);
      }
    }
    if (const std::string* autoremap = e.attribute("_autoremap")) {
      board->enable_autoremap(std::get<bool>(*parse_port_value(PortType::Bool, *autoremap)));
    }
    // The SubTree instance is a pass-through decorator over the subtree's root.
    const std::string* name = e.attribute("name");
    auto node =
        std::make_unique<SubTreeNode>(name ? *name : id, NodeConfig{board, {}, id, source, e.line});
    SubTreeNode* raw = node.get();
    nodes_.push_back(std::move(node));
    raw->set_child(build_tree(tree->second, board));
    return raw;
  }

  /// A <SubTree> instance: ticks the subtree's root.
  class SubTreeNode final : public DecoratorNode {
   public:
    using DecoratorNode::DecoratorNode;
    [[nodiscard]] NodeKind kind() const override { return NodeKind::SubTree; }

   private:
    NodeStatus tick() override { return child()->execute_tick(); }
  };

  const std::map<std::string, NodeManifest, std::less<>>& manifests_;
  const std::map<std::string, NodeBuilder, std::less<>>& builders_;
  const std::map<std::string, TreeDefinition, std::less<>>& trees_;
  std::vector<std::unique_ptr<TreeNode>>& nodes_;
  std::vector<std::shared_ptr<Blackboard>>& blackboards_;
  std::vector<std::string> stack_;
  int depth_ = 0;  // nodes on the way down to the one being built

  class DepthGuard {
   public:
    explicit DepthGuard(int& depth) : depth_(depth) { ++depth_; }
    DepthGuard(const DepthGuard&) = delete;
    DepthGuard& operator=(const DepthGuard&) = delete;
    ~DepthGuard() { --depth_; }

   private:
    int& depth_;
  };
};

}  // namespace

Tree Factory::create_tree(std::string_view tree_id, std::shared_ptr<Blackboard> blackboard) const {
  std::string id(tree_id);
  const auto loaded = [&] {  // for the messages only
    return impl_->trees.empty() ? std::string("none")
                                : fmt::format("{}", fmt::join(tree_ids(), ", "));
  };
  if (id.empty() && impl_->main_location.empty()) throw Error("no behavior tree file is loaded");
  if (id.empty() && !impl_->main_tree.empty()) {
    if (!impl_->trees.contains(impl_->main_tree)) {
      throw Error(
          fmt::format("{}: main_tree_to_execute=\"{}\": no tree with that ID is loaded "
                      "(loaded: {})",
                      impl_->main_location, impl_->main_tree, loaded()));
    }
    id = impl_->main_tree;
  }
  if (id.empty()) {
    if (impl_->trees.empty()) {
      throw Error(fmt::format("{}: no <BehaviorTree> is defined", impl_->main_location));
    }
    if (impl_->trees.size() != 1) {
      throw Error(
          fmt::format("{}: {} trees are loaded ({}) and <root> names none in "
                      "main_tree_to_execute",
                      impl_->main_location, impl_->trees.size(), loaded()));
    }
    id = impl_->trees.begin()->first;
  }
  const auto tree = impl_->trees.find(id);
  if (tree == impl_->trees.end()) {
    throw Error(fmt::format("no behavior tree '{}' is loaded (loaded: {})", id, loaded()));
  }
  Tree out;
  out.blackboard_ = blackboard ? std::move(blackboard) : Blackboard::create();
  TreeBuilder builder(impl_->manifests, impl_->builders, impl_->trees, out.nodes_,
                      out.subtree_blackboards_);
  out.root_ = builder.build_tree(tree->second, out.blackboard_);
  return out;
}

std::vector<std::string> Factory::tree_ids() const {
  std::vector<std::string> ids;
  for (const auto& [id, definition] : impl_->trees) ids.push_back(id);
  return ids;
}

const std::map<std::string, NodeManifest, std::less<>>& Factory::manifests() const {
  return impl_->manifests;
}

const std::vector<std::string>& Factory::warnings() const {
  return impl_->warnings;
}

std::string Factory::tree_nodes_model_xml() const {
  tinyxml2::XMLDocument document;
  tinyxml2::XMLElement* root = document.NewElement("root");
  root->SetAttribute("BTCPP_format", "4");
  document.InsertEndChild(root);
  tinyxml2::XMLElement* model = document.NewElement("TreeNodesModel");
  root->InsertEndChild(model);
  for (const auto& [id, manifest] : impl_->manifests) {  // sorted by ID
    if (manifest.builtin) continue;
    tinyxml2::XMLElement* node = document.NewElement(std::string(to_string(manifest.kind)).c_str());
    node->SetAttribute("ID", id.c_str());
    for (const PortInfo& port : manifest.ports) {
      const char* tag = port.direction == PortDirection::Input    ? "input_port"
                        : port.direction == PortDirection::Output ? "output_port"
                                                                  : "inout_port";
      tinyxml2::XMLElement* element = document.NewElement(tag);
      element->SetAttribute("name", port.name.c_str());
      element->SetAttribute("type", std::string(to_string(port.type)).c_str());
      if (port.default_value) element->SetAttribute("default", port.default_value->c_str());
      std::string description = port.description;
      if (port.range) {
        description += fmt::format("{}in {}", description.empty() ? "" : "; ", port.range->text());
      }
      if (!description.empty()) element->SetText(description.c_str());
      node->InsertEndChild(element);
    }
    model->InsertEndChild(node);
  }
  tinyxml2::XMLPrinter printer;
  document.Print(&printer);
  return printer.CStr();
}

Tree& Tree::operator=(Tree&& other) noexcept {
  if (this != &other) {
    halt_tree();
    nodes_ = std::move(other.nodes_);
    subtree_blackboards_ = std::move(other.subtree_blackboards_);
    blackboard_ = std::move(other.blackboard_);
    root_ = std::exchange(other.root_, nullptr);
  }
  return *this;
}

Tree::~Tree() {
  if (root_ != nullptr) halt_tree();
}

NodeStatus Tree::tick_once() {
  if (root_ == nullptr) throw Error("tick_once on an empty tree");
  const NodeStatus status = root_->execute_tick();
  if (status != NodeStatus::Running) root_->reset_status();
  return status;
}

void Tree::halt_tree() {
  if (root_ != nullptr) root_->halt_node();
}

namespace {

void describe(const TreeNode& node, int depth, std::string& out) {
  out += std::string(static_cast<std::size_t>(2 * depth), ' ');
  out += node.type_id();
  if (node.name() != node.type_id()) out += fmt::format(" \"{}\"", node.name());
  for (const auto& bound : node.config().ports) {
    const std::string& port = bound.first;
    if (!bound.second.key.empty()) {
      out += fmt::format(" {}={{{}}}", port, bound.second.key);
    } else if (bound.second.literal) {
      std::visit([&](const auto& v) { out += fmt::format(" {}={}", port, v); },
                 *bound.second.literal);
    }
  }
  out += '\n';
  if (const auto* control = dynamic_cast<const ControlNode*>(&node)) {
    for (const TreeNode* child : control->children()) describe(*child, depth + 1, out);
  } else if (const auto* decorator = dynamic_cast<const DecoratorNode*>(&node)) {
    describe(*decorator->child(), depth + 1, out);
  }
}

}  // namespace

std::string Tree::structure() const {
  std::string out;
  if (root_ != nullptr) describe(*root_, 0, out);
  return out;
}

}  // namespace safeform::behavior
