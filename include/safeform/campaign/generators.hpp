#pragma once
/// @file
/// Scene generators of `safeform campaign` (docs/campaign.md): one per scene class, each writing a
/// scenario file (docs/scenario-format.md) that is feasible by construction. The same class and
/// seed give the same text, so any campaign run can be replayed with `safeform run`.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace safeform::campaign {

/// One scene class.
struct SceneClass {
  std::string_view name;     ///< e.g. "clutter"; also the scene file prefix
  std::string_view summary;  ///< one line for help texts and docs
  /// Its movers may be faster than the robots (1–2× v_max): contacts are allowed there if each
  /// is explained, rather than none at all.
  bool fast_movers = false;
};

/// Every scene class, in the campaign's round-robin order.
[[nodiscard]] std::span<const SceneClass> scene_classes();

/// The class named `name`. @throws safeform::Error naming the known classes.
[[nodiscard]] const SceneClass& scene_class(std::string_view name);

/// The scene file name (without folder) of (class, seed): "<class>_<seed>.yaml".
[[nodiscard]] std::string scene_file_name(std::string_view class_name, std::uint64_t seed);

/// The scenario text of the scene of `class_name` drawn with `seed` (its `seed:` key is `seed`
/// too). It loads with scenario::parse_scenario.
/// @throws safeform::Error for an unknown class.
[[nodiscard]] std::string generate_scene(std::string_view class_name, std::uint64_t seed);

}  // namespace safeform::campaign
