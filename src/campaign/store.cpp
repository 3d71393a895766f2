#include "safeform/campaign/store.hpp"

#include <fmt/format.h>
#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string_view>
#include <tuple>

#include "safeform/campaign/generators.hpp"
#include "safeform/core/error.hpp"

namespace safeform::campaign {
namespace {

// The columns before the metrics.json figures.
// (metrics.json's stop_reason follows; a run that failed to run has "error" there.)
constexpr std::array<std::string_view, 5> kRunColumns{"scene", "class", "seed", "wall_time_s",
                                                      "error"};

// metrics.json's figures as (column, value): nested objects flattened to parent_child, except
// mode_time_fraction (its keys are the modes a run used), which stays JSON text.
void flatten(const nlohmann::ordered_json& object, const std::string& prefix,
             std::vector<std::pair<std::string, nlohmann::ordered_json>>& out) {
  for (const auto& [key, value] : object.items()) {
    std::string name = prefix;
    if (!name.empty()) name += "_";
    name += key;
    if (value.is_object() && key != "mode_time_fraction") {
      flatten(value, name, out);
    } else {
      out.emplace_back(name, value);
    }
  }
}

std::vector<std::pair<std::string, nlohmann::ordered_json>> metric_values(
    const metrics::RunMetrics& m) {
  std::vector<std::pair<std::string, nlohmann::ordered_json>> out;
  flatten(nlohmann::ordered_json::parse(metrics::to_json(m)), "", out);
  return out;
}

}  // namespace

std::vector<std::string> run_columns() {
  // A lidar run has every figure (the sensor's and the estimator's too).
  metrics::RunMetrics full;
  full.sensor = perception::LidarParams{};
  full.max_outline_error_m = 0.0;
  full.max_velocity_error_mps = 0.0;
  std::vector<std::string> columns(kRunColumns.begin(), kRunColumns.end());
  for (const auto& [name, value] : metric_values(full)) columns.push_back(name);
  return columns;
}

ResultStore::ResultStore(const std::filesystem::path& file, StoreAccess access) : file_(file) {
  const bool read_only = access == StoreAccess::ReadOnly;
  std::error_code ec;
  if (read_only && !std::filesystem::is_regular_file(file, ec)) {
    throw Error(fmt::format("{}: no campaign database there (not a file)", file.string()));
  }
  const int flags = read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  if (sqlite3_open_v2(file.string().c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw Error(fmt::format("{}: cannot open the results database: {}", file.string(), message));
  }
  sqlite3_busy_timeout(db_, 10000);
  std::string columns;
  for (const std::string& c : run_columns()) columns += fmt::format("\"{}\", ", c);
  try {
    if (!read_only) {
      execute(fmt::format(
          "CREATE TABLE IF NOT EXISTS runs ({}UNIQUE (scene, controller, perception))", columns));
    }
    check_columns();
  } catch (const Error&) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

void ResultStore::check_columns() {
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT name FROM pragma_table_info('runs')", -1, &statement,
                         nullptr) != SQLITE_OK) {
    throw Error(fmt::format("{}: {}", file_.string(), sqlite3_errmsg(db_)));
  }
  std::vector<std::string> present;
  while (sqlite3_step(statement) == SQLITE_ROW) {
    present.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(statement, 0)));
  }
  sqlite3_finalize(statement);
  if (present.empty()) {
    throw Error(fmt::format("{}: not a campaign database (it has no table runs)", file_.string()));
  }
  if (present != run_columns()) {
    throw Error(fmt::format(
        "{}: its table runs has other columns than this safeform writes (it was written by "
        "another version): write the campaign to a new --out folder, or delete the file",
        file_.string()));
  }
}

ResultStore::~ResultStore() {
  sqlite3_close(db_);
}

void ResultStore::execute(const std::string& sql) const {
  char* message = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &message) != SQLITE_OK) {
    const std::string text = message != nullptr ? message : "unknown error";
    sqlite3_free(message);
    throw Error(fmt::format("{}: {}", file_.string(), text));
  }
}

void ResultStore::insert(const CampaignRun& run) {
  std::map<std::string, nlohmann::ordered_json> values;
  values["scene"] = run.scene.file.stem().string();
  values["class"] = run.scene.scene_class;
  values["seed"] = run.scene.seed;
  values["wall_time_s"] = run.wall_time_s;
  values["error"] =
      run.error.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(run.error);
  for (auto& [name, value] : metric_values(run.metrics)) values[name] = value;
  // The row's identity comes from the run, even when it failed before its metrics existed.
  values["controller"] = run.controller;
  values["perception"] = run.perception;
  values["stop_reason"] = run.stop_reason;

  const std::vector<std::string> columns = run_columns();
  std::string names;
  std::string marks;
  for (const std::string& c : columns) {
    names += fmt::format("{}\"{}\"", names.empty() ? "" : ", ", c);
    marks += marks.empty() ? "?" : ", ?";
  }
  const std::string sql = fmt::format("INSERT OR REPLACE INTO runs ({}) VALUES ({})", names, marks);
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &statement, nullptr) != SQLITE_OK) {
    throw Error(fmt::format("{}: {}", file_.string(), sqlite3_errmsg(db_)));
  }
  for (std::size_t k = 0; k < columns.size(); ++k) {
    const int index = static_cast<int>(k) + 1;
    const auto found = values.find(columns[k]);
    const nlohmann::ordered_json value =
        found == values.end() ? nlohmann::ordered_json() : found->second;
    if (value.is_null()) {
      sqlite3_bind_null(statement, index);
    } else if (value.is_boolean()) {
      sqlite3_bind_int(statement, index, value.get<bool>() ? 1 : 0);
    } else if (value.is_number_integer()) {
      sqlite3_bind_int64(statement, index, value.get<std::int64_t>());
    } else if (value.is_number_unsigned()) {
      sqlite3_bind_int64(statement, index, static_cast<std::int64_t>(value.get<std::uint64_t>()));
    } else if (value.is_number()) {
      sqlite3_bind_double(statement, index, value.get<double>());
    } else {
      const std::string text = value.is_string() ? value.get<std::string>() : value.dump();
      sqlite3_bind_text(statement, index, text.c_str(), static_cast<int>(text.size()),
                        SQLITE_TRANSIENT);
    }
  }
  const int status = sqlite3_step(statement);
  sqlite3_finalize(statement);
  if (status != SQLITE_DONE) {
    throw Error(fmt::format("{}: cannot store the run: {}", file_.string(), sqlite3_errmsg(db_)));
  }
}

std::vector<CampaignRun> ResultStore::runs() const {
  constexpr const char* kSql =
      "SELECT scene, class, seed, wall_time_s, error, controller, perception, stop_reason, robots, "
      "steps, reached_goal, deadlock, min_robot_obstacle_distance_m, min_robot_robot_distance_m, "
      "min_static_obstacle_distance_m, collisions, static_obstacle_contacts, "
      "moving_obstacle_contacts, robot_contacts, halted_robot_contacts, qp_fallbacks, "
      "time_to_settle_s FROM runs";
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(db_, kSql, -1, &statement, nullptr) != SQLITE_OK) {
    throw Error(fmt::format("{}: {}", file_.string(), sqlite3_errmsg(db_)));
  }
  const auto text = [&](int column) {
    const unsigned char* value = sqlite3_column_text(statement, column);
    return value != nullptr ? std::string(reinterpret_cast<const char*>(value)) : std::string();
  };
  const auto distance = [&](int column) {  // null: no such pair in the run
    return sqlite3_column_type(statement, column) == SQLITE_NULL
               ? std::numeric_limits<double>::infinity()
               : sqlite3_column_double(statement, column);
  };
  const auto count = [&](int column) { return sqlite3_column_int(statement, column); };
  const std::filesystem::path scenes = file_.parent_path() / "scenes";
  std::vector<CampaignRun> out;
  int status = SQLITE_ROW;
  while ((status = sqlite3_step(statement)) == SQLITE_ROW) {
    CampaignRun run;
    run.scene.file = scenes / (text(0) + ".yaml");
    run.scene.scene_class = text(1);
    run.scene.seed = static_cast<std::uint64_t>(sqlite3_column_int64(statement, 2));
    run.wall_time_s = sqlite3_column_double(statement, 3);
    run.error = text(4);
    run.controller = text(5);
    run.perception = text(6);
    run.stop_reason = text(7);
    metrics::RunMetrics& m = run.metrics;
    m.controller = run.controller;
    m.perception = run.perception;
    m.stop_reason = run.stop_reason;
    m.robots = count(8);
    m.steps = count(9);
    m.reached_goal = count(10) != 0;
    m.deadlock = count(11) != 0;
    m.min_robot_obstacle_distance_m = distance(12);
    m.min_robot_robot_distance_m = distance(13);
    m.min_static_obstacle_distance_m = distance(14);
    m.collisions = count(15);
    m.static_obstacle_contacts = count(16);
    m.moving_obstacle_contacts = count(17);
    m.robot_contacts = count(18);
    m.halted_robot_contacts = count(19);
    m.qp_fallbacks = count(20);
    if (sqlite3_column_type(statement, 21) != SQLITE_NULL) {
      m.time_to_settle_s = sqlite3_column_double(statement, 21);
    }
    out.push_back(std::move(run));
  }
  sqlite3_finalize(statement);
  if (status != SQLITE_DONE) {
    throw Error(fmt::format("{}: cannot read the runs: {}", file_.string(), sqlite3_errmsg(db_)));
  }
  std::map<std::string, std::size_t> class_order;
  for (const SceneClass& c : scene_classes()) class_order.emplace(c.name, class_order.size());
  const auto rank = [&](const CampaignRun& run) {
    const auto found = class_order.find(run.scene.scene_class);
    return std::tuple(run.scene.seed,
                      found != class_order.end() ? found->second : class_order.size(),
                      run.scene.scene_class, run.controller, run.perception);
  };
  std::sort(out.begin(), out.end(),
            [&](const CampaignRun& a, const CampaignRun& b) { return rank(a) < rank(b); });
  return out;
}

void ResultStore::copy_from(const std::filesystem::path& other) {
  (void)ResultStore(other, StoreAccess::ReadOnly);  // a campaign database of this version
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(db_, "ATTACH DATABASE ? AS source", -1, &statement, nullptr) !=
      SQLITE_OK) {
    throw Error(fmt::format("{}: {}", file_.string(), sqlite3_errmsg(db_)));
  }
  const std::string name = other.string();
  sqlite3_bind_text(statement, 1, name.c_str(), static_cast<int>(name.size()), SQLITE_TRANSIENT);
  const int status = sqlite3_step(statement);
  sqlite3_finalize(statement);
  if (status != SQLITE_DONE) {
    throw Error(fmt::format("{}: cannot read the database: {}", name, sqlite3_errmsg(db_)));
  }
  try {
    execute("INSERT OR REPLACE INTO runs SELECT * FROM source.runs");
  } catch (const Error&) {
    execute("DETACH DATABASE source");
    throw;
  }
  execute("DETACH DATABASE source");
}

}  // namespace safeform::campaign
