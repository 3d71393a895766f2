// Fuzz target: `safeform validate` end to end. The input is written to a scenario file, which is
// read, parsed and checked as `run` checks it before its first step (every controller and tree
// built). The file lies in a private folder beside a link `trees` to the project's trees/, so a
// `tree_file: trees/….xml` resolves. A safeform::Error is the input refused with a message; any
// other exception, a crash or a sanitizer report is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "safeform/core/error.hpp"
#include "safeform/scenario/scenario.hpp"

namespace {

// A private folder for the scenario file, with a link `trees` to the project's trees/; removed at
// exit.
class ScenarioFolder {
 public:
  ScenarioFolder() {
    std::string folder = (std::filesystem::temp_directory_path() / "safeform-fuzz-XXXXXX").string();
    if (mkdtemp(folder.data()) == nullptr) std::abort();
    folder_ = folder;
    std::filesystem::create_directory_symlink(SAFEFORM_TREES_DIR, folder_ / "trees");
  }
  ScenarioFolder(const ScenarioFolder&) = delete;
  ScenarioFolder& operator=(const ScenarioFolder&) = delete;
  ~ScenarioFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(folder_, ignored);
  }
  [[nodiscard]] std::filesystem::path file() const { return folder_ / "scenario.yaml"; }

 private:
  std::filesystem::path folder_;
};

}  // namespace

// NOLINTNEXTLINE(readability-identifier-naming): libFuzzer's entry point
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ScenarioFolder folder;
  const std::filesystem::path file = folder.file();
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): libFuzzer hands bytes
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) std::abort();
  }
  try {
    safeform::scenario::check_runnable(safeform::scenario::load_scenario(file));
  } catch (const safeform::Error&) {
    // refused with a message: the expected outcome for most inputs
  }
  return 0;
}
