#include "tree.hpp"

#include <fmt/format.h>

#include "safeform/behavior/factory.hpp"
#include "safeform/control/composed_nodes.hpp"

namespace safeform::app {

int check_tree(const std::string& path) {
  behavior::Factory factory;
  control::register_composed_nodes(factory, nullptr);
  const std::string source = path.empty() ? "trees/formation.xml (built in)" : path;
  if (path.empty()) {
    factory.register_trees_from_text(control::default_formation_tree_xml(), source);
  } else {
    factory.register_trees_from_file(path);
  }
  for (const std::string& warning : factory.warnings()) {
    fmt::print(stderr, "warning: {}\n", warning);
  }
  const behavior::Tree tree = factory.create_tree();
  fmt::print("{}: valid: {} tree(s) ({}), main tree has {} nodes\n{}", source,
             factory.tree_ids().size(), fmt::join(factory.tree_ids(), ", "), tree.nodes().size(),
             tree.structure());
  return 0;
}

int print_tree_models() {
  behavior::Factory factory;
  control::register_composed_nodes(factory, nullptr);
  fmt::print("{}", factory.tree_nodes_model_xml());
  return 0;
}

}  // namespace safeform::app
