#pragma once
/// @file
/// A controller that runs in another process: `safeform world` steps each robot's agent over
/// Cyclone DDS (dds_link.hpp) in lockstep.

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "dds_link.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::app {

/// `--clock realtime`: step k's sensing goes out at start + k·dt of wall time, and its command
/// counts only if it is back within `deadline`.
struct RealtimeClock {
  std::chrono::steady_clock::time_point start;  ///< wall time of step 0
  double dt_s = 0.1;                            ///< the control period [s]
  std::chrono::microseconds deadline{50000};    ///< how long after its step starts a command counts
  /// When step k starts.
  [[nodiscard]] std::chrono::steady_clock::time_point step_start(int k) const {
    return start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(k * dt_s));
  }
};

/// Samples of one topic and their serialized sizes as their receivers took them.
struct WireCount {
  long samples = 0;    ///< samples counted
  long bytes = 0;      ///< their serialized sizes summed (CDR with its 4-byte header) [bytes]
  long max_bytes = 0;  ///< the largest [bytes]
  /// Counts one sample of `bytes`.
  void add(long bytes_in) {
    ++samples;
    bytes += bytes_in;
    max_bytes = std::max(max_bytes, bytes_in);
  }
  /// Counts `other`'s samples too.
  void merge(const WireCount& other) {
    samples += other.samples;
    bytes += other.bytes;
    max_bytes = std::max(max_bytes, other.max_bytes);
  }
};

/// What a world saw of one robot's agent: the round trips of its answers, its late commands, its
/// restarts, and the answered sensings and the answers as they went over DDS.
struct AgentTraffic {
  std::vector<double> round_trip_ms;  ///< per answer, from publishing the sensing to its arrival
  int late_commands = 0;              ///< realtime: steps whose command missed the deadline
  int rejoins = 0;                    ///< agents that said hello after the first
  WireCount sensing;                  ///< rt/robot<i>/sensing, as the agent took each it answered
  WireCount step;                     ///< rt/robot<i>/step answers, as the world took them
  WireCount message;                  ///< rt/team/message, as the agent took its teammates'
  long messages_missing = 0;          ///< of its inboxes and beacons, not come in time
};

/// In lockstep, how long an agent waits for a teammate's message the network delivers (one
/// whose agent died on that step never comes).
inline constexpr std::chrono::milliseconds kLockstepMessageWait{1000};

/// Robot `robot`'s controller as its agent process runs it: step() publishes the input as the
/// sensing of the next step and waits for the agent's answer. The same controller built here
/// (`local`, never stepped) says what it reads (reads_scan_points, takes_nominal).
class RemoteController final : public control::Controller {
 public:
  /// @param timeout how long a step waits for the agent's answer (lockstep)
  /// @param clock with `--clock realtime`, the step's deadline instead (null: lockstep)
  RemoteController(std::unique_ptr<RobotLink> link, std::unique_ptr<control::Controller> local,
                   std::chrono::milliseconds timeout, const RealtimeClock* clock = nullptr);
  /// Tells the agent that the run is over (it exits).
  ~RemoteController() override;
  RemoteController(const RemoteController&) = delete;
  RemoteController& operator=(const RemoteController&) = delete;

  /// When the agent's process is gone, or in lockstep it does not answer within the timeout, the
  /// agent is lost: `out` keeps the last answer (the robot keeps its last command for this step)
  /// and lost() is true. In realtime a command past the deadline counts as lost: the robot keeps
  /// its last command for that step, and from a second late step in a row on it stops (zero
  /// command) until a command is in time again. A hello while it waits (a restarted agent, the
  /// old one not yet known to be gone) gets the step's sensing again, and its answer counts.
  [[nodiscard]] control::StepStatus step(const control::AgentInput& in,
                                         control::AgentOutput& out) override;
  /// The agent stopped answering: the world halts the robot from the next step on.
  [[nodiscard]] bool lost() const { return lost_; }
  /// After lost(): true when a new agent has said hello since; the robot's steps go to it from
  /// step `step` on (the world resumes the robot) and lost() is false again.
  [[nodiscard]] bool rejoin(int step);
  /// The step its agent did not answer (−1 while it answers).
  [[nodiscard]] int lost_at_step() const { return lost_ ? step_ : -1; }
  /// The agent's round trips and late commands so far.
  [[nodiscard]] const AgentTraffic& traffic() const { return traffic_; }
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
  const RealtimeClock* clock_;
  int step_ = 0;
  bool lost_ = false;
  int late_in_a_row_ = 0;
  AgentTraffic traffic_;
  control::StepStatus last_status_ = control::StepStatus::Ok;
  std::vector<std::pair<int, double>> tolerances_;
};

/// The formation neighbours' tolerances of `controller` after a step, as RemoteController passes
/// them on: (neighbour, tolerance [m]) for every formation neighbour of `robot` it keeps one for.
[[nodiscard]] std::vector<std::pair<int, double>> formation_tolerances(
    const control::Controller& controller, const control::TeamSpec& team, int robot);

}  // namespace safeform::app
