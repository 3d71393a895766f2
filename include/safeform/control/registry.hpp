#pragma once
/// @file
/// Builds controllers by name, with their parameter blocks.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "safeform/control/composed.hpp"
#include "safeform/control/controller.hpp"
#include "safeform/control/distributed_cbf.hpp"
#include "safeform/control/distributed_mpc.hpp"
#include "safeform/control/rigid_elastic.hpp"

namespace safeform::control {

/// One parameter block per controller; a scenario file sets any of them.
struct ControllerConfig {
  ComposedParams composed;               ///< parameters of "composed" (the paper's controller)
  DistributedCbfParams distributed_cbf;  ///< parameters of "distributed_cbf"
  DistributedMpcParams distributed_mpc;  ///< parameters of "distributed_mpc"
  RigidElasticParams rigid_elastic;      ///< parameters of "rigid_elastic"

  /// Calls `f(block)` with the parameter block of the controller named `name`.
  /// @returns false, without calling `f`, for a name with no block.
  template <class F>
  bool with_block(std::string_view name, F&& f) {
    if (name == "composed") {
      f(composed);
    } else if (name == "distributed_cbf") {
      f(distributed_cbf);
    } else if (name == "distributed_mpc") {
      f(distributed_mpc);
    } else if (name == "rigid_elastic") {
      f(rigid_elastic);
    } else {
      return false;
    }
    return true;
  }
};

/// Names accepted by make_controller, sorted.
[[nodiscard]] std::vector<std::string> controller_names();

/// Builds the named controller for `robot` of `team` with its block of `config`.
/// @throws safeform::Error for an unknown name (the message lists the valid ones), invalid
///         parameters, or a robot index outside the team.
[[nodiscard]] std::unique_ptr<Controller> make_controller(std::string_view name, int robot,
                                                          const TeamSpec& team,
                                                          const ControllerConfig& config = {});

}  // namespace safeform::control
