#pragma once
/// @file
/// `safeform plot` and `safeform replay`: the Python package's figure and replay tools, run from
/// the command line.

#include <string>
#include <string_view>
#include <vector>

namespace safeform::app {

/// Runs `python -m safeform.<module> args…` (module "plot" or "replay") with the interpreter the
/// build chose, the package of this build tree first on its path where the build has one, and
/// waits for it. Its output goes to this process's.
/// @returns its exit status (2 when the safeform package or matplotlib does not import: the
///          message says how to get them).
/// @throws safeform::Error when the interpreter cannot be started.
int run_python_tool(std::string_view module, const std::vector<std::string>& args);

}  // namespace safeform::app
