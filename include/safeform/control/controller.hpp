#pragma once
/// @file
/// The interface every controller implements (the registry is in registry.hpp).

#include <string_view>

#include "safeform/control/agent_io.hpp"

namespace safeform::control {

/// One robot's controller. A step reads only its AgentInput and writes a caller-owned
/// AgentOutput; once built, steps do not allocate beyond the outbox payload.
class Controller {
 public:
  virtual ~Controller() = default;
  /// Computes this step's command. Infeasibility is a status (SafeFallback), never an exception.
  [[nodiscard]] virtual StepStatus step(const AgentInput& in, AgentOutput& out) = 0;
  /// Drops warm starts and any internal state.
  virtual void reset() = 0;
  /// The registry name of this controller.
  [[nodiscard]] virtual std::string_view name() const = 0;
};

}  // namespace safeform::control
