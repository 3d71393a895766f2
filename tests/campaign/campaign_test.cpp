// Scene generators (every class loads, is reproducible and keeps its documented bounds) and the
// campaign runner with its SQLite results.
#include "safeform/campaign/campaign.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <filesystem>

#include "safeform/campaign/generators.hpp"
#include "safeform/campaign/store.hpp"
#include "safeform/core/error.hpp"
#include "safeform/geometry/signed_distance.hpp"
#include "safeform/scenario/scenario.hpp"

namespace safeform::campaign {
namespace {

constexpr double kRadiusM = 0.045;
constexpr double kClearanceWidthM = 2.0 * (0.045 + 0.08);

scenario::Scenario scene(std::string_view name, std::uint64_t seed) {
  return scenario::parse_scenario(generate_scene(name, seed), scene_file_name(name, seed));
}

// The largest speed of an obstacle, sampled every 0.05 s over the run [m/s].
double peak_speed(const sim::MovingObstacle& o, const sim::SimulationSpec& spec) {
  double peak = 0.0;
  for (double t = 0.0; t < spec.steps * spec.dt_s; t += 0.05) {
    peak = std::max(peak, o.velocity_mps(t).norm());
  }
  return peak;
}

TEST(Generators, EveryClassLoadsStartsClearAndIsReproducible) {
  for (const SceneClass& c : scene_classes()) {
    for (std::uint64_t seed = 1; seed <= 8; ++seed) {
      const std::string text = generate_scene(c.name, seed);
      EXPECT_EQ(text, generate_scene(c.name, seed)) << c.name;
      scenario::Scenario s;
      ASSERT_NO_THROW(s = scene(c.name, seed)) << c.name << " " << seed;
      EXPECT_FALSE(scenario::find_start_problem(s.simulation)) << c.name << " " << seed;
      EXPECT_EQ(s.simulation.seed, seed);
      EXPECT_EQ(s.simulation.name, fmt::format("{}_{}", c.name, seed));
    }
    EXPECT_NE(generate_scene(c.name, 1), generate_scene(c.name, 2)) << c.name;
  }
  EXPECT_THROW((void)generate_scene("no_such_class", 1), Error);
}

TEST(Generators, MoverSpeedsKeepTheirClassBounds) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    for (const auto& [name, lo, hi] :
         {std::tuple{"movers", 0.25, 1.0}, std::tuple{"fast_movers", 1.0, 2.0}}) {
      const scenario::Scenario s = scene(name, seed);
      const double v_max = s.simulation.team.max_speed_mps;
      int movers = 0;
      for (const sim::MovingObstacle& o : s.simulation.obstacles) {
        if (o.is_static()) continue;
        ++movers;
        const double peak = peak_speed(o, s.simulation);
        EXPECT_LE(peak, hi * v_max + 1e-3) << name << " " << seed;
        EXPECT_GE(peak, lo * v_max - 1e-3) << name << " " << seed;
      }
      EXPECT_GE(movers, 1) << name << " " << seed;
    }
  }
}

TEST(Generators, GapsAreOneRobotWideGiveOrTakeTheirBounds) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const scenario::Scenario s = scene("gaps", seed);
    ASSERT_EQ(s.simulation.obstacles.size(), 2U);
    double gap = std::numeric_limits<double>::infinity();
    for (const Vec2& v : s.simulation.obstacles[0].shape_at_start().vertices()) {
      gap = std::min(
          gap, geometry::signed_distance(s.simulation.obstacles[1].shape_at_start(), v).distance_m);
    }
    EXPECT_GE(gap, 1.1 * kClearanceWidthM - 1e-3) << seed;
    EXPECT_LE(gap, 1.6 * kClearanceWidthM + 1e-3) << seed;
  }
}

TEST(Generators, TightStartsBeginAtDminAndAtTheMargin) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const scenario::Scenario s = scene("tight_starts", seed);
    const auto& starts = s.simulation.starts;
    EXPECT_NEAR((starts[0].position_m - starts[1].position_m).norm(), 0.1, 3e-3) << seed;
    const double d =
        geometry::signed_distance(s.simulation.obstacles[0].shape_at_start(), starts[0].position_m)
            .distance_m;
    EXPECT_NEAR(d, kRadiusM + 0.08, 2e-3) << seed;
  }
}

TEST(Generators, DeadRobotSceneHaltsOneRobotMidRun) {
  const scenario::Scenario s = scene("dead_robot", 3);
  ASSERT_EQ(s.simulation.faults.size(), 1U);
  EXPECT_GT(s.simulation.faults[0].halt_at_s, 0.0);
  EXPECT_LT(s.simulation.faults[0].halt_at_s, s.simulation.steps * s.simulation.dt_s);
}

TEST(Campaign, PlansRoundRobinOverTheClasses) {
  CampaignOptions options;
  options.runs = 5;
  options.seed = 10;
  options.classes = {"clutter", "gaps"};
  const std::vector<SceneRef> scenes = plan_scenes(options);
  ASSERT_EQ(scenes.size(), 5U);
  EXPECT_EQ(scenes[0].scene_class, "clutter");
  EXPECT_EQ(scenes[1].scene_class, "gaps");
  EXPECT_EQ(scenes[2].seed, 11U);
  EXPECT_EQ(scenes[4].scene_class, "clutter");
  EXPECT_EQ(scenes[4].seed, 12U);
  options.classes = {"nope"};
  EXPECT_THROW(options.validate(), Error);
  options.classes = {};
  options.controllers = {"nope"};
  EXPECT_THROW(options.validate(), Error);
  options.controllers = {"composed"};
  options.runs = 0;
  EXPECT_THROW(options.validate(), Error);
}

TEST(Campaign, StoresOneRowPerRunWithEveryMetric) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "safeform_campaign_test";
  std::filesystem::remove_all(dir);
  CampaignOptions options;
  options.runs = 2;
  options.classes = {"clutter"};
  options.controllers = {"composed", "distributed_cbf"};
  options.perception = sim::Perception::Oracle;
  options.jobs = 2;
  options.out_dir = dir;
  int calls = 0;
  const std::vector<CampaignRun> runs =
      run_campaign(options, [&](int, int total, const CampaignRun&) {
        ++calls;
        EXPECT_EQ(total, 4);
      });
  EXPECT_EQ(calls, 4);
  ASSERT_EQ(runs.size(), 4U);
  for (const CampaignRun& run : runs) {
    EXPECT_TRUE(run.error.empty()) << run.error;
    EXPECT_EQ(run.perception, "oracle");
    EXPECT_TRUE(std::filesystem::exists(run.scene.file));
  }
  EXPECT_EQ(runs[1].controller, "distributed_cbf");
  // The same run again from its scene file gives the same figures.
  scenario::Scenario s = scenario::load_scenario(runs[0].scene.file);
  s.simulation.perception = sim::Perception::Oracle;
  const metrics::RunMetrics again = metrics::compute_metrics(
      s.simulation, sim::run_simulation(s.simulation, scenario::controller_factory(s)), "composed");
  EXPECT_EQ(again.min_robot_obstacle_distance_m, runs[0].metrics.min_robot_obstacle_distance_m);
  EXPECT_EQ(again.steps, runs[0].metrics.steps);

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "campaign.sqlite").string().c_str(), &db), SQLITE_OK);
  sqlite3_stmt* statement = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT * FROM runs ORDER BY scene, controller", -1, &statement,
                               nullptr),
            SQLITE_OK);
  const std::vector<std::string> columns = run_columns();
  ASSERT_EQ(sqlite3_column_count(statement), static_cast<int>(columns.size()));
  for (const char* key : {"scene", "class", "seed", "controller", "perception", "contact",
                          "stop_reason", "wall_time_s", "collisions", "static_obstacle_contacts",
                          "messages_beacons_sent", "sensor_beams", "mode_time_fraction"}) {
    EXPECT_NE(std::find(columns.begin(), columns.end(), key), columns.end()) << key;
  }
  int rows = 0;
  while (sqlite3_step(statement) == SQLITE_ROW) {
    ++rows;
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(sqlite3_column_text(statement, 1))),
              "clutter");
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  EXPECT_EQ(rows, 4);
  // A second campaign into the same folder replaces its rows instead of adding to them.
  (void)run_campaign(options);
  ASSERT_EQ(sqlite3_open((dir / "campaign.sqlite").string().c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT COUNT(*) FROM runs", -1, &statement, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(statement), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(statement, 0), 4);
  sqlite3_finalize(statement);
  sqlite3_close(db);
  const std::string table = summary_table(runs);
  EXPECT_NE(table.find("| clutter | composed | 2 |"), std::string::npos) << table;
  std::filesystem::remove_all(dir);
}

TEST(Campaign, ShardsParseAndSliceThePlanDisjointly) {
  const Shard shard = Shard::parse("2/3");
  EXPECT_EQ(shard.index, 2);
  EXPECT_EQ(shard.count, 3);
  for (const char* bad :
       {"0/3", "4/3", "1/0", "-1/2", "a/b", "3", "1/2/3", "", "/", "1/", " 1/2"}) {
    EXPECT_THROW((void)Shard::parse(bad), Error) << bad;
  }
  CampaignOptions options;
  options.runs = 11;
  const std::vector<SceneRef> all = plan_scenes(options);
  std::vector<std::string> joined;
  joined.reserve(all.size());
  for (int k = 1; k <= 3; ++k) {
    options.shard = {k, 3};
    options.validate();
    for (const SceneRef& scene : plan_scenes(options)) joined.push_back(scene.file.string());
  }
  std::vector<std::string> whole;
  for (const SceneRef& scene : all) whole.push_back(scene.file.string());
  std::sort(joined.begin(), joined.end());
  std::sort(whole.begin(), whole.end());
  EXPECT_EQ(joined, whole);  // disjoint (no file twice) and together the whole plan
  options.shard = {1, 12};
  EXPECT_THROW(options.validate(), Error);  // more shards than runs
  options.shard = {3, 2};
  EXPECT_THROW(options.validate(), Error);
}

// Every column of every row, but the wall-clock timings, ordered by scene, controller, perception.
std::vector<std::string> stored_rows(const std::filesystem::path& file) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(file.string().c_str(), &db), SQLITE_OK);
  sqlite3_stmt* statement = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, "SELECT * FROM runs ORDER BY scene, controller, perception", -1,
                               &statement, nullptr),
            SQLITE_OK);
  std::vector<std::string> rows;
  while (sqlite3_step(statement) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < sqlite3_column_count(statement); ++c) {
      const std::string name = sqlite3_column_name(statement, c);
      if (name == "wall_time_s" || name.ends_with("_time_ms")) continue;
      const unsigned char* text = sqlite3_column_text(statement, c);
      row += name + "=" + (text != nullptr ? reinterpret_cast<const char*>(text) : "NULL") + ";";
    }
    rows.push_back(row);
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return rows;
}

TEST(Campaign, MergedShardsEqualOneUnshardedCampaign) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "safeform_shard_test";
  std::filesystem::remove_all(dir);
  CampaignOptions options;
  options.runs = 5;
  options.classes = {"clutter", "tight_starts"};
  options.controllers = {"composed", "distributed_cbf"};
  options.perception = sim::Perception::Oracle;
  options.jobs = 2;
  options.out_dir = dir / "whole";
  const std::vector<CampaignRun> whole = run_campaign(options);
  std::vector<std::filesystem::path> shards;
  for (int k = 1; k <= 2; ++k) {
    options.shard = {k, 2};
    options.out_dir = dir / fmt::format("shard{}", k);
    EXPECT_EQ(run_campaign(options).size(), k == 1 ? 6U : 4U);
    shards.push_back(options.out_dir);
  }
  const std::vector<CampaignRun> merged = merge_campaigns(shards, dir / "merged");
  const std::vector<std::string> expected = stored_rows(dir / "whole" / "campaign.sqlite");
  ASSERT_EQ(expected.size(), 10U);
  EXPECT_EQ(stored_rows(dir / "merged" / "campaign.sqlite"), expected);
  // The runs read back, in plan order, summarise as the unsharded campaign's do.
  ASSERT_EQ(merged.size(), whole.size());
  for (std::size_t k = 0; k < whole.size(); ++k) {
    EXPECT_EQ(merged[k].scene.file.filename(), whole[k].scene.file.filename()) << k;
    EXPECT_EQ(merged[k].controller, whole[k].controller) << k;
    EXPECT_TRUE(std::filesystem::exists(merged[k].scene.file)) << merged[k].scene.file;
    EXPECT_EQ(is_safety_failure(merged[k]), is_safety_failure(whole[k])) << k;
  }
  EXPECT_EQ(summary_table(merged), summary_table(whole));
  // Overlapping inputs are refused, naming both, and nothing is merged from them.
  shards.push_back(dir / "whole");
  try {
    (void)merge_campaigns(shards, dir / "overlap");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("whole"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("shard1"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "overlap" / "campaign.sqlite"));
  // A folder without a campaign database is named, and not created.
  try {
    (void)merge_campaigns({dir / "none"}, dir / "merged");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "none" / "campaign.sqlite").string()),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "none"));
  std::filesystem::remove_all(dir);
}

TEST(ResultStore, NamesTheFileItCannotOpen) {
  try {
    ResultStore store("/nonexistent_folder/x/campaign.sqlite");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_folder/x/campaign.sqlite"),
              std::string::npos);
  }
}

TEST(ResultStore, RefusesATableWithOtherColumns) {
  // Another version's database: its table runs lacks a column this one writes.
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / "safeform_store_other_columns.sqlite";
  std::filesystem::remove(file);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file.string().c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE runs (scene, controller, perception)", nullptr, nullptr,
                         nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  try {
    ResultStore store(file);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("other columns"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace safeform::campaign
