#include <fmt/format.h>

#include <algorithm>

#include "safeform/control/controller.hpp"
#include "safeform/control/distributed_cbf.hpp"
#include "safeform/core/error.hpp"

namespace safeform::control {

std::vector<std::string> controller_names() {
  return {"distributed_cbf"};
}

std::unique_ptr<Controller> make_controller(std::string_view name, int robot,
                                            const TeamSpec& team) {
  if (name == "distributed_cbf") return std::make_unique<DistributedCbf>(robot, team);
  const std::vector<std::string> names = controller_names();
  throw Error(
      fmt::format("unknown controller '{}'; valid controllers: {}", name, fmt::join(names, ", ")));
}

}  // namespace safeform::control
