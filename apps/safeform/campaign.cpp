#include "campaign.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

#include "run.hpp"
#include "safeform/campaign/campaign.hpp"
#include "safeform/core/error.hpp"

namespace safeform::app {

int run_campaign_cli(const CampaignCliOptions& options) {
  if (options.seed < 0) throw Error(fmt::format("--seed must be >= 0 (got {})", options.seed));
  campaign::CampaignOptions c;
  c.runs = options.runs;
  c.seed = static_cast<std::uint64_t>(options.seed);
  c.classes = options.classes;
  if (!options.controllers.empty()) c.controllers = options.controllers;
  if (!options.perception.empty()) c.perception = perception_option(options.perception);
  c.jobs = options.jobs;
  c.out_dir = options.out_dir;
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
  const std::string table = campaign::summary_table(runs);
  const int contact = campaign::runs_with_contact(runs);
  const auto failures = std::count_if(
      runs.begin(), runs.end(),
      [](const campaign::CampaignRun& run) { return campaign::is_safety_failure(run); });
  const std::string report = fmt::format(
      "safeform campaign: {} runs ({} scenes from seed {}), {} with a contact or an error, {} "
      "below the safety bar (any contact but with movers faster than the robots)\n\n{}",
      runs.size(), c.runs, c.seed, contact, failures, table);
  write_file(c.out_dir / "summary.md", report);
  fmt::print("{}", report);
  fmt::print("wrote {} scenes, campaign.sqlite and summary.md to {}\n", c.runs, c.out_dir.string());
  return options.fail_on_contact && failures > 0 ? 1 : 0;
}

}  // namespace safeform::app
