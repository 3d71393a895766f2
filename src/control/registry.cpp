#include "safeform/control/registry.hpp"

#include <fmt/format.h>

#include "safeform/core/error.hpp"

namespace safeform::control {

std::vector<std::string> controller_names() {
  return {"composed", "distributed_cbf", "distributed_mpc", "rigid_elastic"};
}

std::unique_ptr<Controller> make_controller(std::string_view name, int robot, const TeamSpec& team,
                                            const ControllerConfig& config) {
  if (name == "composed") return std::make_unique<ComposedController>(robot, team, config.composed);
  if (name == "distributed_cbf") {
    return std::make_unique<DistributedCbf>(robot, team, config.distributed_cbf);
  }
  if (name == "distributed_mpc") {
    return std::make_unique<DistributedMpc>(robot, team, config.distributed_mpc);
  }
  if (name == "rigid_elastic") {
    return std::make_unique<RigidElastic>(robot, team, config.rigid_elastic);
  }
  const std::vector<std::string> names = controller_names();
  throw Error(
      fmt::format("unknown controller '{}'; valid controllers: {}", name, fmt::join(names, ", ")));
}

}  // namespace safeform::control
