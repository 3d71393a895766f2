#include "safeform/control/agent_io.hpp"

namespace safeform::control {

std::string_view to_string(StepStatus status) {
  switch (status) {
    case StepStatus::Ok: return "ok";
    case StepStatus::SafeFallback: return "safe_fallback";
    case StepStatus::InvalidInput: return "invalid_input";
  }
  return "unknown";
}

}  // namespace safeform::control
