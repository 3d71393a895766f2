#include "python_tools.hpp"

#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "safeform/core/error.hpp"

extern char** environ;  // NOLINT(readability-redundant-declaration): POSIX declares it nowhere

namespace safeform::app {
namespace {

// Imports the tool (a clear error where the package or its dependencies are missing) and runs
// its main() on the arguments after the script.
constexpr const char* kLauncher =
    "import sys\n"
    "name = sys.argv[1]\n"
    "try:\n"
    "    import importlib\n"
    "    tool = importlib.import_module('safeform.' + name)\n"
    "except ImportError as e:\n"
    "    print(f'safeform {name}: error: {e}: it needs the safeform Python package and matplotlib "
    "'\n"
    "          '(scripts/install-deps, then build the release preset or pip install the package: "
    "'\n"
    "          'docs/python.md)', file=sys.stderr)\n"
    "    sys.exit(2)\n"
    "sys.exit(tool.main(sys.argv[2:]))\n";

}  // namespace

int run_python_tool(std::string_view module, const std::vector<std::string>& args) {
  std::vector<std::string> argv_text = {SAFEFORM_PYTHON, "-c", kLauncher, std::string(module)};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  argv.reserve(argv_text.size() + 1);
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);

  // The environment, with this build's package first on PYTHONPATH where there is one.
  std::vector<std::string> env_text;
  std::string python_path;
#ifdef SAFEFORM_PYTHON_BUILD_DIR
  if (std::error_code ec; std::filesystem::is_directory(SAFEFORM_PYTHON_BUILD_DIR, ec)) {
    python_path = SAFEFORM_PYTHON_BUILD_DIR;
  }
#endif
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string_view entry(*e);
    if (entry.starts_with("PYTHONPATH=")) {
      const std::string_view rest = entry.substr(std::strlen("PYTHONPATH="));
      if (!rest.empty()) python_path += (python_path.empty() ? "" : ":") + std::string(rest);
      continue;
    }
    env_text.emplace_back(entry);
  }
  if (!python_path.empty()) env_text.push_back("PYTHONPATH=" + python_path);
  std::vector<char*> envp;
  envp.reserve(env_text.size() + 1);
  for (std::string& e : env_text) envp.push_back(e.data());
  envp.push_back(nullptr);

  std::fflush(nullptr);  // what this process printed comes before the tool's output
  pid_t child = 0;
  if (const int error = posix_spawnp(&child, argv[0], nullptr, nullptr, argv.data(), envp.data());
      error != 0) {
    throw Error(
        fmt::format("safeform {}: cannot start {}: {} (it needs Python 3 with the safeform "
                    "package and matplotlib: docs/python.md)",
                    module, SAFEFORM_PYTHON, std::strerror(error)));
  }
  int status = 0;
  while (waitpid(child, &status, 0) < 0) {
    if (errno != EINTR) {
      throw Error(
          fmt::format("safeform {}: lost its Python process: {}", module, std::strerror(errno)));
    }
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  throw Error(
      fmt::format("safeform {}: its Python process ended by signal {}", module, WTERMSIG(status)));
}

}  // namespace safeform::app
