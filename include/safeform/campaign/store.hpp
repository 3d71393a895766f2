#pragma once
/// @file
/// The campaign's results database: table `runs` in a SQLite file, one row per (scene, controller,
/// perception), with every metrics.json figure as a column (nested objects flattened to
/// `parent_child`, `mode_time_fraction` kept as JSON text).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "safeform/campaign/campaign.hpp"

struct sqlite3;

namespace safeform::campaign {

/// The columns of table `runs`, in order.
[[nodiscard]] std::vector<std::string> run_columns();

/// How a ResultStore opens its file.
enum class StoreAccess : std::uint8_t {
  ReadWrite,  ///< created when missing, with its table runs
  ReadOnly,   ///< must exist with its table runs; never written
};

/// An open results database. Not thread-safe: one writer.
class ResultStore {
 public:
  /// Opens `file` and its table `runs` (with ReadWrite, creating either when missing).
  /// @throws safeform::Error naming the file when it cannot be opened, is not a campaign
  ///         database, or holds a table runs with other columns (another version's).
  explicit ResultStore(const std::filesystem::path& file,
                       StoreAccess access = StoreAccess::ReadWrite);
  ~ResultStore();
  ResultStore(const ResultStore&) = delete;
  ResultStore& operator=(const ResultStore&) = delete;

  /// Inserts the run, replacing a row of the same scene, controller and perception.
  /// @throws safeform::Error when the write fails.
  void insert(const CampaignRun& run);

  /// Every stored run, ordered by seed, then class (in scene_classes() order), then controller
  /// and perception. Each has its scene (file: scenes/<scene>.yaml beside the database), its
  /// controller, perception, stop reason, wall time and error, and of its metrics the figures
  /// that summary_table and is_safety_failure read: robots, steps, reached_goal, deadlock,
  /// stop_reason, the minimum distances, the contact counts and qp_fallbacks. The other metrics
  /// keep their defaults; the table has them all.
  /// @throws safeform::Error when the read fails.
  [[nodiscard]] std::vector<CampaignRun> runs() const;

  /// Copies every row of the campaign database `other` into this one, replacing rows of the same
  /// scene, controller and perception.
  /// @throws safeform::Error naming `other` when it cannot be read or has other columns.
  void copy_from(const std::filesystem::path& other);

 private:
  void execute(const std::string& sql) const;
  void check_columns();  // throws unless table runs has exactly run_columns()
  std::filesystem::path file_;
  sqlite3* db_ = nullptr;
};

}  // namespace safeform::campaign
