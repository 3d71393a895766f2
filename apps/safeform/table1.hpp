#pragma once
/// @file
/// `safeform table1`: the paper's Table I regenerated, five scenarios × the controllers.

#include <string>
#include <vector>

namespace safeform::app {

/// Options of `safeform table1`.
struct Table1Options {
  std::string out_dir = "out/table1";      ///< where table1.md, table1.csv and the runs go
  std::string scenario_dir = "scenarios";  ///< folder holding the table1_*.yaml files
  int jobs = 0;                            ///< parallel runs; 0: one per hardware thread
  std::vector<std::string> controllers;    ///< empty: all four, in the paper's order
  std::string perception;                  ///< empty: as each file sets it; else oracle or lidar
  bool plots = false;  ///< add each run's figures and a comparison per scenario (safeform plot)
};

/// Runs every Table I scenario with every chosen controller (in parallel), prints the table in the
/// paper's layout with the paper's value beside each cell, and writes DIR/table1.md,
/// DIR/table1.csv and every run's folder, DIR/<scenario>/<controller>/ (run_folder_files); with
/// `plots`, their figures and DIR/<scenario>/comparison.png. @returns 0, or the plotting tool's
/// status where it fails.
/// @throws safeform::Error for an unknown controller, a missing scenario file, or an unwritable
///         output folder.
int run_table1(const Table1Options& options);

}  // namespace safeform::app
