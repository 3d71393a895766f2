// Fuzz target: the scenario loader on arbitrary text. A safeform::Error is the loader refusing the
// input (a clear FILE:LINE: FIELD message); any other exception, a crash or a sanitizer report is a
// bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "safeform/core/error.hpp"
#include "safeform/scenario/scenario.hpp"

// NOLINTNEXTLINE(readability-identifier-naming): libFuzzer's entry point
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): libFuzzer hands bytes
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)safeform::scenario::parse_scenario(text, "fuzz.yaml");
  } catch (const safeform::Error&) {
    // refused with a message: the expected outcome for most inputs
  }
  return 0;
}
