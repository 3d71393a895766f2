#pragma once
/// @file
/// `safeform tree`: check a behavior-tree file against the composed controller's nodes, or print
/// their TreeNodesModel for Groot2.

#include <string>

namespace safeform::app {

/// Loads `path` (empty: the built-in trees/formation.xml) with every composed-controller node
/// registered, builds its main tree and prints its structure. @returns 0.
/// @throws safeform::Error "FILE:LINE: message" for the first problem.
int check_tree(const std::string& path);

/// Prints the <TreeNodesModel> of every composed-controller node (Groot2's "Import Models").
/// @returns 0.
int print_tree_models();

}  // namespace safeform::app
