#include "remote_controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <set>
#include <string>

#include "safeform/core/error.hpp"

namespace safeform::app {
namespace {

// The mode names agents have reported, stored for the whole process: a run's record keeps them
// as string_views (a controller's mode is a static string) after its controllers are gone.
std::string_view interned_mode(const std::string& mode) {
  static std::mutex guard;
  static std::set<std::string, std::less<>> modes;
  const std::lock_guard lock(guard);
  return *modes.insert(mode).first;
}

}  // namespace

RemoteController::RemoteController(std::unique_ptr<RobotLink> link,
                                   std::unique_ptr<control::Controller> local,
                                   std::chrono::milliseconds timeout, const RealtimeClock* clock)
    : link_(std::move(link)), local_(std::move(local)), timeout_(timeout), clock_(clock) {}

control::StepStatus RemoteController::step(const control::AgentInput& in,
                                           control::AgentOutput& out) {
  if (lost_) return last_status_;
  const auto sent = std::chrono::steady_clock::now();
  // In realtime the messages may take half the time a command has.
  const std::chrono::microseconds message_wait =
      clock_ != nullptr ? clock_->deadline / 2 : kLockstepMessageWait;
  link_->publish_sensing(step_, in, message_wait);
  auto due = clock_ != nullptr ? clock_->step_start(step_) + clock_->deadline : sent + timeout_;
  std::optional<ReceivedStep> answer;
  while (true) {
    answer = link_->step_answer(step_, due);
    if (!answer || answer->step == step_) break;
    ++traffic_.rejoins;  // a hello: the restarted agent has not seen this step's sensing
    link_->publish_sensing(step_, in, message_wait);
    if (clock_ == nullptr) due = std::chrono::steady_clock::now() + timeout_;
  }
  if (!answer && (clock_ == nullptr || !link_->peer_present())) {
    lost_ = true;  // step_ stays the step it did not answer
    return last_status_;
  }
  ++step_;
  if (!answer) {
    ++traffic_.late_commands;  // late: counted as lost; its last command once, then a stop
    if (++late_in_a_row_ >= 2) out.command_mps.setZero();
    return last_status_;
  }
  late_in_a_row_ = 0;
  traffic_.round_trip_ms.push_back(
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sent).count());
  const AgentWireReport& report = answer->report;
  traffic_.sensing.add(report.sensing_bytes);
  traffic_.step.add(answer->wire_bytes);
  traffic_.message.merge({report.messages_taken, report.message_bytes, report.message_max_bytes});
  traffic_.messages_missing += report.messages_missing;
  const std::string_view mode = interned_mode(answer->mode);
  out = std::move(answer->output);
  out.mode = mode;
  tolerances_ = std::move(answer->tolerances);
  last_status_ = answer->status;
  return answer->status;
}

bool RemoteController::rejoin(int step) {
  if (!lost_) return false;
  if (!link_->take_hello()) return false;
  ++traffic_.rejoins;
  lost_ = false;
  late_in_a_row_ = 0;
  step_ = step;
  return true;
}

double RemoteController::formation_tolerance_m(int neighbor) const {
  for (const auto& [other, tolerance] : tolerances_) {
    if (other == neighbor) return tolerance;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

RemoteController::~RemoteController() {
  if (lost_) return;
  try {
    link_->publish_sensing(-1, control::AgentInput{});
  } catch (const Error&) {
    // The agent is gone or the domain is closing: nothing is left to tell.
  }
}

std::vector<std::pair<int, double>> formation_tolerances(const control::Controller& controller,
                                                         const control::TeamSpec& team, int robot) {
  std::vector<std::pair<int, double>> out;
  for (const auto& [i, j] : team.formation_edges) {
    if (i != robot && j != robot) continue;
    const int other = i == robot ? j : i;
    if (const double t = controller.formation_tolerance_m(other); !std::isnan(t)) {
      out.emplace_back(other, t);
    }
  }
  return out;
}

}  // namespace safeform::app
