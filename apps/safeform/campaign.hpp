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
  std::string shard;                     ///< "K/N" (campaign::Shard::parse); empty: 1/1
};

/// Options of `safeform campaign merge` (docs/campaign.md#sharding).
struct CampaignMergeOptions {
  std::vector<std::string> inputs;       ///< campaign folders to join
  std::string out_dir = "out/campaign";  ///< the merged folder
  bool fail_on_contact = false;          ///< as CampaignCliOptions::fail_on_contact
};

/// Runs the campaign with progress on stderr, prints the summary per class and controller and
/// writes DIR/summary.md. @returns 0, or 1 with fail_on_contact when a run breaks the safety bar
/// (campaign::is_safety_failure).
/// @throws safeform::Error for invalid options or unwritable outputs.
int run_campaign_cli(const CampaignCliOptions& options);

/// Merges the folders (campaign::merge_campaigns), prints the summary of the merged runs and writes
/// OUT/summary.md. @returns as run_campaign_cli.
/// @throws safeform::Error for unreadable or overlapping inputs, or unwritable outputs.
int merge_campaigns_cli(const CampaignMergeOptions& options);

}  // namespace safeform::app
