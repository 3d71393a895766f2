#include "campaign.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "run.hpp"
#include "safeform/campaign/campaign.hpp"
#include "safeform/core/error.hpp"
#include "safeform/scenario/scenario.hpp"

namespace safeform::app {
namespace {

/// Prints the summary of `runs` and writes it to out_dir/summary.md; 1 with fail_on_contact when a
/// run breaks the safety bar, else 0.
int report(const std::vector<campaign::CampaignRun>& runs, const std::string& what,
           const std::filesystem::path& out_dir, bool fail_on_contact) {
  const std::string table = campaign::summary_table(runs);
  const int contact = campaign::runs_with_contact(runs);
  const auto failures = std::count_if(
      runs.begin(), runs.end(),
      [](const campaign::CampaignRun& run) { return campaign::is_safety_failure(run); });
  const std::string summary = fmt::format(
      "safeform campaign: {} runs ({}), {} with a contact or an error, {} below the safety bar "
      "(any contact but with movers faster than the robots)\n\n{}",
      runs.size(), what, contact, failures, table);
  write_file(out_dir / "summary.md", summary);
  fmt::print("{}", summary);
  fmt::print("wrote campaign.sqlite, scenes/ and summary.md to {}\n", out_dir.string());
  return fail_on_contact && failures > 0 ? 1 : 0;
}

}  // namespace

int run_campaign_cli(const CampaignCliOptions& options) {
  if (options.seed < 0) throw Error(fmt::format("--seed must be >= 0 (got {})", options.seed));
  campaign::CampaignOptions c;
  c.runs = options.runs;
  c.seed = static_cast<std::uint64_t>(options.seed);
  c.classes = options.classes;
  if (!options.controllers.empty()) c.controllers = options.controllers;
  if (!options.perception.empty()) {
    c.perception = scenario::perception_named(options.perception, "--perception");
  }
  c.jobs = options.jobs;
  c.out_dir = options.out_dir;
  if (!options.shard.empty()) c.shard = campaign::Shard::parse(options.shard);
  const auto start = std::chrono::steady_clock::now();
  const std::vector<campaign::CampaignRun> runs =
      campaign::run_campaign(c, [&](int done, int total, const campaign::CampaignRun& run) {
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::string outcome = run.error.empty() ? fmt::format("{}, {} contacts", run.stop_reason,
                                                              run.metrics.collisions)
                                                : fmt::format("error: {}", run.error);
        fmt::print(stderr, "[{}/{}] {:>7.1f} s  {} / {} / {}: {}\n", done, total, elapsed,
                   run.scene.file.stem().string(), run.controller, run.perception, outcome);
      });
  const std::string what = c.shard.count > 1 ? fmt::format("shard {}/{} of {} scenes",
                                                           c.shard.index, c.shard.count, c.runs)
                                             : fmt::format("{} scenes", c.runs);
  return report(runs, fmt::format("{} from seed {}", what, c.seed), c.out_dir,
                options.fail_on_contact);
}

int merge_campaigns_cli(const CampaignMergeOptions& options) {
  std::vector<std::filesystem::path> inputs(options.inputs.begin(), options.inputs.end());
  const std::vector<campaign::CampaignRun> runs =
      campaign::merge_campaigns(inputs, options.out_dir);
  return report(
      runs, fmt::format("merged from {} folder{}", inputs.size(), inputs.size() == 1 ? "" : "s"),
      options.out_dir, options.fail_on_contact);
}

}  // namespace safeform::app
