#pragma once
/// @file
/// A controller that runs in another process: `safeform world` steps each robot's agent over
/// Cyclone DDS (dds_link.hpp) in lockstep.

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "dds_link.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::app {

/// Robot `robot`'s controller as its agent process runs it: step() publishes the input as the
/// sensing of the next step and waits for the agent's answer. The same controller built here
/// (`local`, never stepped) says what it reads (reads_scan_points, takes_nominal).
class RemoteController final : public control::Controller {
 public:
  /// @param timeout how long a step waits for the agent's answer
  RemoteController(std::unique_ptr<RobotLink> link, std::unique_ptr<control::Controller> local,
                   std::chrono::milliseconds timeout);
  /// Tells the agent that the run is over (it exits).
  ~RemoteController() override;
  RemoteController(const RemoteController&) = delete;
  RemoteController& operator=(const RemoteController&) = delete;

  /// When the agent does not answer in time, or its process is gone, the agent is lost: `out`
  /// keeps the last answer (the robot keeps its last command for this step) and lost() is true.
  [[nodiscard]] control::StepStatus step(const control::AgentInput& in,
                                         control::AgentOutput& out) override;
  /// The agent stopped answering: the world halts the robot from the next step on.
  [[nodiscard]] bool lost() const { return lost_; }
  /// The step its agent did not answer (−1 while it answers).
  [[nodiscard]] int lost_at_step() const { return lost_ ? step_ : -1; }
  void reset() override { step_ = 0; }
  [[nodiscard]] std::string_view name() const override { return local_->name(); }
  [[nodiscard]] bool reads_scan_points() const override { return local_->reads_scan_points(); }
  [[nodiscard]] bool takes_nominal() const override { return local_->takes_nominal(); }
  /// As the agent reported it with its last answer.
  [[nodiscard]] double formation_tolerance_m(int neighbor) const override;

 private:
  std::unique_ptr<RobotLink> link_;
  std::unique_ptr<control::Controller> local_;
  std::chrono::milliseconds timeout_;
  int step_ = 0;
  bool lost_ = false;
  control::StepStatus last_status_ = control::StepStatus::Ok;
  std::vector<std::pair<int, double>> tolerances_;
};

/// The formation neighbours' tolerances of `controller` after a step, as RemoteController passes
/// them on: (neighbour, tolerance [m]) for every formation neighbour of `robot` it keeps one for.
[[nodiscard]] std::vector<std::pair<int, double>> formation_tolerances(
    const control::Controller& controller, const control::TeamSpec& team, int robot);

}  // namespace safeform::app
