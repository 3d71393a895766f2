#pragma once
/// @file
/// `safeform campaign`: generated scenes of every class run in parallel, stored in SQLite.

#include <string>
#include <vector>

#include "safeform/campaign/campaign.hpp"

namespace safeform::app {

/// Options of `safeform campaign` (docs/campaign.md).
struct CampaignCliOptions {
  int runs = campaign::CampaignOptions{}.runs;  ///< scenes, round-robin over the classes
  long long seed = 1;                           ///< first seed of every class
  std::vector<std::string> classes;             ///< empty: all
  std::vector<std::string> controllers;         ///< empty: composed
  std::string perception;                ///< empty: the scenes' (lidar); else oracle or lidar
  int jobs = 0;                          ///< parallel runs; 0: one per hardware thread
  std::string out_dir = "out/campaign";  ///< scenes/, campaign.sqlite and summary.md go here
  bool fail_on_contact = false;          ///< exit 1 when a run fails campaign::is_safety_failure
};

/// Runs the campaign with progress on stderr, prints the summary per class and controller and
/// writes DIR/summary.md. @returns 0, or 1 with fail_on_contact when a run breaks the safety bar
/// (campaign::is_safety_failure).
/// @throws safeform::Error for invalid options or unwritable outputs.
int run_campaign_cli(const CampaignCliOptions& options);

}  // namespace safeform::app
