#pragma once
/// @file
/// The campaign's results database: table `runs` in a SQLite file, one row per (scene, controller,
/// perception), with every metrics.json figure as a column (nested objects flattened to
/// `parent_child`, `mode_time_fraction` kept as JSON text).

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "safeform/campaign/campaign.hpp"

struct sqlite3;

namespace safeform::campaign {

/// The columns of table `runs`, in order.
[[nodiscard]] std::vector<std::string> run_columns();

/// An open results database. Not thread-safe: one writer.
class ResultStore {
 public:
  /// Opens (creating when missing) `file` and its table `runs`.
  /// @throws safeform::Error naming the file when it cannot be opened, is not a campaign
  ///         database, or holds a table runs with other columns (another version's).
  explicit ResultStore(const std::filesystem::path& file);
  ~ResultStore();
  ResultStore(const ResultStore&) = delete;
  ResultStore& operator=(const ResultStore&) = delete;

  /// Inserts the run, replacing a row of the same scene, controller and perception.
  /// @throws safeform::Error when the write fails.
  void insert(const CampaignRun& run);

 private:
  void execute(const std::string& sql);
  void check_columns();  // throws unless table runs has exactly run_columns()
  std::filesystem::path file_;
  sqlite3* db_ = nullptr;
};

}  // namespace safeform::campaign
