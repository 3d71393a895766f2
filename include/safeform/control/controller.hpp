#pragma once
/// @file
/// The interface every controller implements, and the registry that builds them by name.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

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

/// Names accepted by make_controller, sorted.
[[nodiscard]] std::vector<std::string> controller_names();

/// Builds the named controller for `robot` of `team`, with default parameters.
/// @throws safeform::Error for an unknown name (the message lists the valid ones), or a robot
///         index outside the team.
[[nodiscard]] std::unique_ptr<Controller> make_controller(std::string_view name, int robot,
                                                          const TeamSpec& team);

}  // namespace safeform::control
