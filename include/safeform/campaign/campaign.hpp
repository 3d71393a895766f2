#pragma once
/// @file
/// `safeform campaign`: generated scenes (generators.hpp) run with chosen controllers, in
/// parallel, one row per run in a SQLite database (store.hpp), and a summary per class and
/// controller (docs/campaign.md).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "safeform/metrics/metrics.hpp"
#include "safeform/sim/simulation.hpp"

namespace safeform::campaign {

/// One of `count` disjoint slices of a campaign's scenes (`--shard K/N`): the scenes whose plan
/// index k has k mod count = index − 1. The slices of 1/N … N/N together are the whole campaign.
struct Shard {
  int index = 1;  ///< K, in [1, count]
  int count = 1;  ///< N, ≥ 1

  /// Parses "K/N" (decimal integers, 1 ≤ K ≤ N).
  /// @throws safeform::Error quoting the text when it is not of that form.
  [[nodiscard]] static Shard parse(std::string_view text);
};

/// What a campaign runs.
struct CampaignOptions {
  int runs = 130;                    ///< scenes, dealt round-robin over the classes, > 0
  std::uint64_t seed = 1;            ///< the k-th scene of a class has seed `seed + k`
  std::vector<std::string> classes;  ///< scene classes; empty: all, in scene_classes() order
  std::vector<std::string> controllers{"composed"};  ///< each scene runs with each of these
  std::optional<sim::Perception> perception;         ///< overrides the scenes' (lidar)
  int jobs = 0;                                      ///< parallel runs; 0: one per hardware thread
  std::filesystem::path out_dir = "out/campaign";    ///< scenes/ and campaign.sqlite go here
  Shard shard;  ///< the slice of the scenes to run (default 1/1: all); count ≤ runs

  /// @throws safeform::Error naming the first invalid option (unknown class or controller).
  void validate() const;
};

/// One scene of a campaign.
struct SceneRef {
  std::string scene_class;     ///< its class
  std::uint64_t seed = 0;      ///< its seed
  std::filesystem::path file;  ///< where it was written (out_dir/scenes/<class>_<seed>.yaml)
};

/// The outcome of one (scene, controller) run.
struct CampaignRun {
  SceneRef scene;               ///< what ran
  std::string controller;       ///< with which controller
  std::string perception;       ///< and which perception mode
  metrics::RunMetrics metrics;  ///< its figures (metrics.json)
  std::string stop_reason;      ///< sim::to_string(StopReason), or "error"
  double wall_time_s = 0.0;     ///< wall time of the run [s]
  std::string error;            ///< non-empty when the run failed (an internal error)
};

/// The scenes of a campaign's shard, in run order, before they are written: the k-th scene of the
/// whole campaign is of class classes[k mod C] with seed `seed + k / C`, and the shard holds those
/// with k mod shard.count = shard.index − 1.
[[nodiscard]] std::vector<SceneRef> plan_scenes(const CampaignOptions& options);

/// Called after each run with (runs done, runs in all, that run).
using CampaignProgress = std::function<void(int, int, const CampaignRun&)>;

/// Writes every scene, runs each with each controller on `jobs` threads and stores every row in
/// out_dir/campaign.sqlite (replacing rows of the same scene, controller and perception).
/// @returns the runs in plan order (scene-major, then controller).
/// @throws safeform::Error for invalid options or an output that cannot be written.
[[nodiscard]] std::vector<CampaignRun> run_campaign(const CampaignOptions& options,
                                                    const CampaignProgress& progress = {});

/// Joins the campaign folders `inputs` (each with campaign.sqlite and scenes/, as
/// `safeform campaign --out` writes them, typically the shards of one campaign) into `out_dir`:
/// every row of every input's table runs goes into out_dir/campaign.sqlite (replacing rows of the
/// same scene, controller and perception already there), and every scene file a row names into
/// out_dir/scenes/.
/// @returns the merged folder's runs (ResultStore::runs), ordered as one campaign would run them.
/// @throws safeform::Error naming the input when one has no campaign database or another
///         version's, when two inputs hold a row for the same scene, controller and perception,
///         when a scene file is missing or differs from one of the same name already merged, or
///         when out_dir cannot be written.
[[nodiscard]] std::vector<CampaignRun> merge_campaigns(
    const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& out_dir);

/// A Markdown table of the runs: per class and controller, the runs, those with any contact and
/// with a static-obstacle contact, the deepest contact, goals reached, deadlocks and the fallback
/// share of robot-steps.
[[nodiscard]] std::string summary_table(const std::vector<CampaignRun>& runs);

/// Runs with at least one contact (or an error).
[[nodiscard]] int runs_with_contact(const std::vector<CampaignRun>& runs);

/// Whether a run breaks the campaign's safety bar (`--fail-on-contact`): an error, any contact with
/// a static obstacle or a teammate, or any contact with a mover in a class whose movers are at
/// most v_max. Contacts with movers faster than the robots (SceneClass::fast_movers) are reported
/// but not failures: no command may escape them.
[[nodiscard]] bool is_safety_failure(const CampaignRun& run);

}  // namespace safeform::campaign
