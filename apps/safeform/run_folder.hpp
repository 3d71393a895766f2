#pragma once
/// @file
/// A run folder: the files `safeform run` and `safeform table1` write for one run, which
/// `safeform plot` and `safeform replay` read (docs/metrics.md lists every file and column).

#include <string>
#include <utility>
#include <vector>

#include "safeform/metrics/metrics.hpp"
#include "safeform/scenario/scenario.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::app {

/// The obstacle estimates each robot's controller was given, recorded every `every_steps` steps
/// while a run goes (lidar perception: what each robot estimated).
class EstimateRecorder {
 public:
  /// Records robots 0..robots − 1 at steps 0, every_steps, 2·every_steps, … below `steps`;
  /// every_steps 0 records nothing.
  EstimateRecorder(int robots, int steps, int every_steps, double dt_s);
  /// The observer that records them (sim::StepObserver: called concurrently for different
  /// robots, each writing only its own slots).
  [[nodiscard]] sim::StepObserver observer();
  /// estimates.csv: t_s, robot, estimate, vertex, x_m, y_m, one row per vertex, by instant, robot
  /// and estimate.
  [[nodiscard]] std::string csv() const;

 private:
  // Instants recorded, every_steps_ apart.
  [[nodiscard]] std::size_t instants() const {
    return robots_ > 0 ? outlines_.size() / static_cast<std::size_t>(robots_) : 0;
  }
  int robots_;
  int every_steps_;
  double dt_s_;
  std::vector<std::vector<std::vector<Vec2>>> outlines_;  // [instant · robots + robot][estimate]
};

/// A run folder's files, named, in the order they are written; metrics.json is last, so that once
/// it is new, so is everything beside it.
struct RunFolderFiles {
  metrics::RunMetrics metrics;                             ///< what metrics.json holds
  std::vector<std::pair<std::string, std::string>> files;  ///< (file name, text)
};

/// Every file of a run's folder but its trace: metrics.json, trajectory.csv, trajectory.svg,
/// timeseries.csv, robots.csv, formation.csv, obstacles.csv, world.json, and estimates.csv when
/// `estimates` is given. Computed on `threads` threads; the same text for any count.
[[nodiscard]] RunFolderFiles run_folder_files(const scenario::Scenario& s,
                                              const sim::RunRecord& record, int threads,
                                              const EstimateRecorder* estimates = nullptr);

}  // namespace safeform::app
