// Fuzz target: the behavior-tree loader and builder on arbitrary XML, with the composed
// controller's nodes registered as `safeform tree` does. A safeform::Error is the loader refusing
// the input; any other exception, a crash or a sanitizer report is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "safeform/behavior/factory.hpp"
#include "safeform/control/composed_nodes.hpp"
#include "safeform/core/error.hpp"

// NOLINTNEXTLINE(readability-identifier-naming): libFuzzer's entry point
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): libFuzzer hands bytes
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    safeform::behavior::Factory factory;
    safeform::control::register_composed_nodes(factory, nullptr);
    factory.register_trees_from_text(text, "fuzz.xml");
    (void)factory.create_tree();
  } catch (const safeform::Error&) {
    // refused with a message: the expected outcome for most inputs
  }
  return 0;
}
