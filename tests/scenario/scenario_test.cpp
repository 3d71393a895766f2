#include "safeform/scenario/scenario.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "safeform/core/error.hpp"
#include "safeform/core/text_file.hpp"
#include "safeform/metrics/metrics.hpp"

namespace safeform::scenario {
namespace {

using ::testing::HasSubstr;

const std::string kValid = R"(name: tiny
dt_s: 0.1
steps: 50
goal_m: [1.0, 0.0]
robots:
  radius_m: 0.05
  max_speed_mps: 0.2
  starts: [[0, 0], [0.3, 0, 1.57]]
formation:
  offsets_m: [[-0.15, 0], [0.15, 0]]
  edges: [[0, 1]]
obstacles:
  - vertices_m: [[0.5, 0.5], [0.7, 0.5], [0.7, 0.7]]
    motion: {type: waypoints, waypoints_m: [[0, 0], [0.2, 0]], speed_mps: 0.1}
controllers:
  distributed_cbf: {pair_gain: 50, reserved_rows: 8}
  composed: {compose_rows: true, tree_file: trees/x.xml, robot_gain: 3}
)";

std::string error_of(const std::string& text) {
  try {
    (void)parse_scenario(text, "test.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(Scenario, ParsesAValidFile) {
  const Scenario s = parse_scenario(kValid, "test.yaml");
  EXPECT_EQ(s.simulation.name, "tiny");
  EXPECT_EQ(s.simulation.steps, 50);
  ASSERT_EQ(s.simulation.starts.size(), 2U);
  EXPECT_DOUBLE_EQ(s.simulation.starts[1].heading_rad, 1.57);
  EXPECT_EQ(s.simulation.team.formation_edges.size(), 1U);
  ASSERT_EQ(s.simulation.obstacles.size(), 1U);
  EXPECT_FALSE(s.simulation.obstacles[0].is_static());
  EXPECT_DOUBLE_EQ(s.controllers.distributed_cbf.pair_gain, 50.0);
  EXPECT_EQ(s.controllers.distributed_cbf.reserved_rows, 8);
  EXPECT_EQ(s.controller, "composed");  // the default
  EXPECT_TRUE(s.controllers.composed.compose_rows);
  EXPECT_DOUBLE_EQ(s.controllers.composed.robot_gain, 3.0);
  EXPECT_EQ(s.controllers.composed.tree_file, "trees/x.xml");  // relative to test.yaml's folder
}

TEST(Scenario, EachProblemNamesFileLineAndField) {
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nspeed: 3")),
              HasSubstr("test.yaml:4: speed: unknown key"));
  EXPECT_THAT(error_of(replace(kValid, "dt_s: 0.1", "dt_s: fast")),
              HasSubstr("test.yaml:2: dt_s: expected a number"));
  EXPECT_THAT(error_of(replace(kValid, "dt_s: 0.1", "dt_s: -0.1")),
              HasSubstr("test.yaml:2: dt_s: must be > 0"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 0")),
              HasSubstr("test.yaml:3: steps: must be in [1, 1000000] (got 0)"));
  EXPECT_THAT(
      error_of(replace(kValid, "edges: [[0, 1]]", "edges: [[0, 2]]")),
      HasSubstr("test.yaml:11: formation.edges[0]: edge [0, 2] names a robot outside 0..1"));
  EXPECT_THAT(error_of(replace(kValid, "[[0.5, 0.5], [0.7, 0.5], [0.7, 0.7]]",
                               "[[0, 0], [1, 1], [1, 0], [0, 1]]")),
              HasSubstr("test.yaml:13: obstacles[0].vertices_m: polygon is self-intersecting"));
  EXPECT_THAT(error_of(replace(kValid, "[0.3, 0, 1.57]", "[0.05, 0, 1.57]")),
              HasSubstr("test.yaml:8: robots.starts[1]: robot 1 starts 0.050 m from robot 0"));
  EXPECT_THAT(error_of(replace(kValid, "[[0, 0], [0.3, 0, 1.57]]", "[[0, 0], [0.6, 0.55]]")),
              HasSubstr("robots.starts[1]: robot 1 starts"));
  EXPECT_THAT(
      error_of(replace(kValid, "{pair_gain: 50, reserved_rows: 8}", "{pair_gain: -1}")),
      HasSubstr("controllers.distributed_cbf: distributed_cbf parameter pair_gain must be > 0"));
  EXPECT_THAT(error_of(replace(kValid, "{pair_gain: 50, reserved_rows: 8}", "{gain: 1}")),
              HasSubstr("controllers.distributed_cbf.gain: unknown key"));
  EXPECT_THAT(error_of(replace(kValid, "compose_rows: true", "compose_rows: maybe")),
              HasSubstr("controllers.composed.compose_rows: expected true or false"));
  EXPECT_THAT(error_of(replace(kValid, "robot_gain: 3", "robot_gain: -3")),
              HasSubstr("composed parameter robot_gain must be > 0"));
  EXPECT_THAT(error_of(replace(kValid, "type: waypoints", "type: teleport")),
              HasSubstr("obstacles[0].motion.type: unknown motion type 'teleport'"));
  EXPECT_THAT(error_of(replace(kValid, "  radius_m: 0.05\n", "")),
              HasSubstr("test.yaml:6: robots: missing required key 'radius_m'"));
  EXPECT_THAT(
      error_of(replace(kValid, "offsets_m: [[-0.15, 0], [0.15, 0]]", "offsets_m: [[0, 0]]")),
      HasSubstr("formation.offsets_m: 1 offsets for 2 robots"));
  EXPECT_THAT(error_of("name: [unclosed"), HasSubstr("test.yaml:1: YAML syntax error"));
  EXPECT_THAT(
      error_of(replace(kValid, "robot_gain: 3", "robot_gain: 3, robot_distance_m: 0.15")
                   .replace(kValid.find("  max_speed_mps: 0.2\n"), 0, "  dynamics: unicycle\n")),
      HasSubstr("test.yaml:18: controllers.composed.robot_distance_m: composed's "
                "robot_distance_m (0.15 m) must be at least 2(radius + "
                "projection_distance_m) = 0.2 m with unicycles"));
  EXPECT_THAT(
      error_of(replace(kValid, "steps: 50", "steps: 50\nfaults: [{robot: 2, halt_at_s: 1}]")),
      HasSubstr("test.yaml:4: faults[0].robot: robot 2 is not in 0..1"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\ncommunication: {beacons: 3}")),
              HasSubstr("communication.beacons: expected true or false"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\ncontroller: magic")),
              HasSubstr("controller: unknown controller 'magic' (valid: composed, distributed_cbf, "
                        "distributed_mpc, rigid_elastic)"));
}

// Hostile inputs of issue 15: each a clear FILE:LINE: FIELD error, never a wrap, a silent first
// value, an internal error or a path outside the output folder.
TEST(Scenario, HostileInputsAreClearErrors) {
  // Integers are range-checked before they are converted: 2^32 + 1 steps once ran 1 step.
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 4294967297")),
              HasSubstr("test.yaml:3: steps: must be in [1, 1000000] (got 4294967297)"));
  EXPECT_THAT(
      error_of(replace(kValid, "steps: 50", "steps: 50\ncommunication: {delay_steps: 4294967297}")),
      HasSubstr("test.yaml:4: communication.delay_steps: must be in [0, 1000000]"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nseed: 99999999999999999999")),
              HasSubstr("test.yaml:4: seed: expected an integer in"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nseed: -1")),
              HasSubstr("test.yaml:4: seed: must be in [0, 9223372036854775807] (got -1)"));
  // What a run may record.
  const std::string six =
      replace(replace(kValid, "starts: [[0, 0], [0.3, 0, 1.57]]",
                      "starts: [[0, 0], [0.3, 0], [0.6, 0], [0.9, 0], [1.2, 0], [1.5, 0]]"),
              "offsets_m: [[-0.15, 0], [0.15, 0]]",
              "offsets_m: [[0, 0], [0.3, 0], [0.6, 0], [0.9, 0], [1.2, 0], [1.5, 0]]");
  EXPECT_EQ(error_of(six), "");
  EXPECT_THAT(error_of(replace(six, "steps: 50", "steps: 1000000")),
              HasSubstr("test.yaml:3: steps: 6 robots × 1000001 steps record 6000006 robot-steps, "
                        "more than the 5000000"));
  // Sizes that ended in std::bad_alloc once the run started are refused by name.
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nlidar: {beams: 1000000000}")),
              HasSubstr("test.yaml:4: lidar: lidar parameter beams must be in [1, 10000]"));
  EXPECT_THAT(error_of(replace(kValid, "{pair_gain: 50, reserved_rows: 8}",
                               "{pair_gain: 50, reserved_rows: 100000000}")),
              HasSubstr("distributed_cbf parameter reserved_rows must be in [0, 10000]"));
  EXPECT_THAT(error_of(replace(kValid, "robot_gain: 3", "robot_gain: 3, reserved_rows: 100000000")),
              HasSubstr("composed parameter reserved_rows must be in [0, 10000]"));
  EXPECT_THAT(error_of(replace(kValid, "  composed:",
                               "  distributed_mpc: {horizon_steps: 1000000}\n"
                               "  composed:")),
              HasSubstr("distributed_mpc parameter horizon_steps must be in [1, 200]"));
  // Positions are bounded: a start or a goal at 1e308 passed validate once and failed later.
  EXPECT_THAT(error_of(replace(kValid, "goal_m: [1.0, 0.0]", "goal_m: [1e308, 0.0]")),
              HasSubstr("test.yaml:4: goal_m[0]: must be within ±1e+06 (got 1e+308)"));
  EXPECT_THAT(error_of(replace(kValid, "[0.3, 0, 1.57]", "[1e308, 0, 1.57]")),
              HasSubstr("test.yaml:8: robots.starts[1][0]: must be within ±1e+06"));
  // Slots that cannot both be held, and a robot's place at the goal inside a static wall.
  EXPECT_THAT(error_of(replace(kValid, "[[-0.15, 0], [0.15, 0]]", "[[0.1, 0], [0.1, 0]]")),
              HasSubstr("test.yaml:10: formation.offsets_m[1]: robot 1's slot is 0.000 m from "
                        "robot 0's"));
  EXPECT_THAT(error_of(replace(kValid, "obstacles:\n",
                               "obstacles:\n  - vertices_m: [[0.9, -0.1], [1.3, -0.1], [1.3, 0.1], "
                               "[0.9, 0.1]]\n")),
              HasSubstr("test.yaml:4: goal_m: robot 1's place at the goal, (1.150, 0.000), lies "
                        "inside static obstacle 0"));
  // A start closer to an obstacle than its radius (0.05 m) is refused, next to a side or
  // diagonally off a corner of its bounding box; one just clear of it loads.
  const auto square_at = [](double x0, double y0) {
    return fmt::format(
        "obstacles:\n  - vertices_m: [[{0}, {1}], [{2}, {1}], [{2}, {3}], [{0}, {3}]]\n", x0, y0,
        x0 + 0.1, y0 + 0.1);
  };
  EXPECT_THAT(error_of(replace(kValid, "obstacles:\n", square_at(0.04, -0.05))),
              HasSubstr("robots.starts[0]: robot 0 starts 0.040 m from obstacle 0, closer than its "
                        "radius 0.05 m"));
  EXPECT_THAT(error_of(replace(kValid, "obstacles:\n", square_at(0.03, 0.03))),
              HasSubstr("robot 0 starts 0.042 m from obstacle 0"));
  EXPECT_NO_THROW((void)parse_scenario(replace(kValid, "obstacles:\n", square_at(0.04, 0.04)),
                                       "test.yaml"));  // 0.057 m off the corner
  // A NUL byte is named as such, with its line (yaml-cpp calls it an unknown escape).
  EXPECT_THAT(error_of(replace(kValid, "name: tiny", std::string("name: ti\0ny", 11))),
              HasSubstr("test.yaml:1: a NUL byte (0x00): not a text file"));
  // A duplicate key is an error, not its first value.
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nsteps: 60")),
              HasSubstr("test.yaml:4: steps: duplicate key"));
  // Keys are names; a scalar where a mapping belongs is named, not an internal error.
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\n[a, b]: 1")),
              HasSubstr("test.yaml:4: (top level): a key must be a plain name"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\n{a: 1}: 1")),
              HasSubstr("test.yaml:4: (top level): a key must be a plain name"));
  EXPECT_THAT(error_of(replace(kValid,
                               "motion: {type: waypoints, waypoints_m: [[0, 0], [0.2, 0]], "
                               "speed_mps: 0.1}",
                               "motion: fixed")),
              HasSubstr("test.yaml:14: obstacles[0].motion: expected a mapping"));
  // The name names the output folder: a plain file name.
  for (const std::string bad : {"../escape", "/tmp/abs", "a/b", ".hidden", "sp ace", "\"\""}) {
    EXPECT_THAT(error_of(replace(kValid, "name: tiny", "name: " + bad)),
                HasSubstr("test.yaml:1: name: must be a plain file name"))
        << bad;
  }
  EXPECT_THAT(error_of(replace(kValid, "name: tiny", "name: \"caf\\xe9\"")),
              HasSubstr("test.yaml:1: name: must be a plain file name"));
  EXPECT_THAT(error_of(replace(kValid, "name: tiny", "name: " + std::string(101, 'a'))),
              HasSubstr("test.yaml:1: name: must be a plain file name"));
  EXPECT_EQ(error_of(replace(kValid, "name: tiny", "name: Tiny-1.2_b")), "");
  // Nesting past the YAML reader's depth is named, with its line.
  EXPECT_THAT(error_of("name: " + std::string(600, '[') + std::string(600, ']')),
              HasSubstr("test.yaml:1: YAML nested 500 levels deep, deeper than the YAML reader "
                        "goes"));
}

TEST(Scenario, EveryShippedScenarioLoadsAndRunsToCompletion) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(SAFEFORM_SCENARIO_DIR)) {
    if (entry.path().extension() != ".yaml") continue;
    ++count;
    const Scenario s = load_scenario(entry.path());
    const sim::RunRecord record = sim::run_simulation(s.simulation, controller_factory(s));
    EXPECT_EQ(record.samples.size(), static_cast<std::size_t>(s.simulation.steps) + 1)
        << entry.path() << " stopped early: " << sim::to_string(record.stop);
  }
  EXPECT_GE(count, 6);
}

// A run's overrides change only what they name, and a value out of range is an error naming the
// option with the caller's prefix.
TEST(Scenario, OverridesChangeWhatTheyNameAndRejectValuesOutOfRange) {
  const Scenario loaded =
      load_scenario(std::filesystem::path(SAFEFORM_SCENARIO_DIR) / "table1_o2_n8.yaml");
  Scenario s = loaded;
  apply_overrides(s,
                  {.controller = "distributed_cbf",
                   .perception = "oracle",
                   .seed = 9,
                   .steps = 40,
                   .threads = 2},
                  "--");
  EXPECT_EQ(s.controller, "distributed_cbf");
  EXPECT_EQ(s.simulation.perception, sim::Perception::Oracle);
  EXPECT_EQ(s.simulation.seed, 9U);
  EXPECT_EQ(s.simulation.steps, 40);
  EXPECT_EQ(s.simulation.threads, 2);
  Scenario unchanged = loaded;
  apply_overrides(unchanged, {}, "--");
  EXPECT_EQ(unchanged.simulation.steps, loaded.simulation.steps);
  EXPECT_EQ(unchanged.simulation.seed, loaded.simulation.seed);
  const auto error = [&](const RunOverrides& overrides) {
    Scenario copy = loaded;
    try {
      apply_overrides(copy, overrides, "--");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error({.steps = 0}), HasSubstr("--steps must be in [1, 1000000] (got 0)"));
  EXPECT_THAT(error({.steps = kMaxSteps}), HasSubstr("--steps 1000000: 8 robots"));
  EXPECT_THAT(error({.seed = -1}), HasSubstr("--seed must be >= 0 (got -1)"));
  EXPECT_THAT(error({.perception = "sonar"}), HasSubstr("--perception: unknown mode 'sonar'"));
  EXPECT_THAT(error({.threads = kMaxThreads + 1}), HasSubstr("--threads must be in [0, 1024]"));
}

// The scale scenes (scenarios/scale/, not in the loop above: a whole run of N = 1000 with lidar
// takes minutes) load, and a short stretch of each runs without a contact, on two threads.
TEST(Scenario, ShippedScaleScenesLoadAndRun) {
  for (const auto& [file, steps] : {std::pair{"scale_n100.yaml", 30}, {"scale_n1000.yaml", 3}}) {
    Scenario s = load_scenario(std::filesystem::path(SAFEFORM_SCENARIO_DIR) / "scale" / file);
    EXPECT_EQ(s.simulation.perception, sim::Perception::Lidar) << file;
    EXPECT_GE(s.simulation.obstacles.size(), 4U) << file;
    s.simulation.steps = steps;
    s.simulation.threads = 2;
    const sim::RunRecord record = sim::run_simulation(s.simulation, controller_factory(s));
    const metrics::RunMetrics m = metrics::compute_metrics(s.simulation, record, "composed");
    EXPECT_EQ(m.steps, steps) << file;
    EXPECT_EQ(m.collisions, 0) << file;
  }
}

// The composed controller's invariants on every shipped scenario, with lidar perception (issue 5:
// what the robots see) and with the true polygons (the ablation).
void expect_composed_invariants(sim::Perception perception) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(SAFEFORM_SCENARIO_DIR)) {
    if (entry.path().extension() != ".yaml") continue;
    ++count;
    Scenario s = load_scenario(entry.path());
    s.simulation.perception = perception;
    const sim::RunRecord record =
        sim::run_simulation(s.simulation, controller_factory(s, "composed"));
    const metrics::RunMetrics m = metrics::compute_metrics(s.simulation, record, "composed");
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(m.collisions, 0) << name;
    EXPECT_GE(m.min_robot_obstacle_distance_m, 0.0) << name;
    EXPECT_GT(m.min_robot_robot_distance_m, 0.0) << name;
    EXPECT_TRUE(m.time_to_goal_s.has_value()) << name << ": goal not reached";
    EXPECT_FALSE(m.deadlock) << name;
    // With the true polygons the formation ends within the paper's Table I final errors
    // (0.149–0.191 m for N = 4 and 8). With lidar, teammates that are not formation neighbours
    // are obstacles (their returns are not known to be robots), which the formation dodges; its
    // final error is reported in docs/results.md, not bounded here.
    if (perception == sim::Perception::Oracle) {
      EXPECT_LE(m.final_formation_error_m, 0.15) << name;
    }
  }
  EXPECT_GE(count, 8);
}

TEST(Scenario, ComposedReachesTheGoalSafelyOnEveryShippedScenarioWithLidar) {
  expect_composed_invariants(sim::Perception::Lidar);
}

TEST(Scenario, ComposedReachesTheGoalSafelyOnEveryShippedScenarioWithTheTruePolygons) {
  expect_composed_invariants(sim::Perception::Oracle);
}

// Every registered controller runs a short stretch of a shipped scenario in both perception modes:
// finite commands, a status for every step, and the raw scan points reach the controllers.
TEST(Scenario, EveryControllerRunsAShortScenario) {
  for (const std::string& controller : control::controller_names()) {
    for (const sim::Perception perception : {sim::Perception::Oracle, sim::Perception::Lidar}) {
      Scenario s =
          load_scenario(std::filesystem::path(SAFEFORM_SCENARIO_DIR) / "table1_o2_n4.yaml");
      s.simulation.steps = 60;
      s.simulation.perception = perception;
      s.controller = controller;
      const sim::RunRecord record = sim::run_simulation(s.simulation, controller_factory(s));
      ASSERT_EQ(record.samples.size(), 61U) << controller;
      for (std::size_t k = 0; k + 1 < record.samples.size(); ++k) {
        for (const sim::RobotSample& r : record.samples[k]) {
          ASSERT_TRUE(r.command_mps.allFinite()) << controller;
          ASSERT_LE(r.velocity_mps.norm(), s.simulation.team.max_speed_mps * (1.0 + 1e-9))
              << controller;
          ASSERT_NE(r.status, control::StepStatus::InvalidInput) << controller;
        }
      }
      const metrics::RunMetrics m = metrics::compute_metrics(s.simulation, record, controller);
      EXPECT_EQ(m.controller, controller);
      EXPECT_GT(m.avg_message_bytes, 0.0);
    }
  }
}

TEST(Scenario, PerceptionKeys) {
  const Scenario lidar = parse_scenario(
      replace(kValid, "steps: 50",
              "steps: 50\nperception: lidar\nlidar: {beams: 180, range_noise_m: 0.02}"),
      "test.yaml");
  EXPECT_EQ(lidar.simulation.perception, sim::Perception::Lidar);
  EXPECT_EQ(lidar.simulation.lidar.beams, 180);
  EXPECT_DOUBLE_EQ(lidar.simulation.lidar.range_noise_m, 0.02);
  EXPECT_EQ(parse_scenario(kValid, "test.yaml").simulation.perception, sim::Perception::Oracle);
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nperception: sonar")),
              HasSubstr("perception: unknown perception 'sonar' (allowed: oracle, lidar)"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nlidar: {beams: 0}")),
              HasSubstr("lidar: lidar parameter beams must be in [1, 10000]"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nlidar: {rays: 3}")),
              HasSubstr("lidar.rays: unknown key"));
}

TEST(Scenario, ContactKey) {
  EXPECT_EQ(parse_scenario(kValid, "test.yaml").simulation.contact, sim::ContactModel::Block);
  EXPECT_EQ(parse_scenario(replace(kValid, "steps: 50", "steps: 50\ncontact: pass"), "test.yaml")
                .simulation.contact,
            sim::ContactModel::Pass);
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\ncontact: bounce")),
              HasSubstr("contact: unknown contact model 'bounce' (allowed: block, pass)"));
}

// With its own lidar and tracker (σ = 0.01 m, 360 beams) the composed controller keeps clear of
// narrow_passage's slowly moving corridor walls, and the run is reproducible. (The Table I scenes,
// with movers faster than the robots, are not yet safe with lidar: docs/results.md.)
TEST(Scenario, GoalModeProgressSettleAndPriorMapKeys) {
  const sim::SimulationSpec defaults = parse_scenario(kValid, "test.yaml").simulation;
  EXPECT_EQ(defaults.goal_mode, sim::GoalMode::Centre);
  EXPECT_EQ(defaults.progress_m, 0.05);
  EXPECT_EQ(defaults.no_progress_s, 20.0);
  EXPECT_EQ(defaults.settle_s, 15.0);
  EXPECT_TRUE(defaults.team.prior_map.empty());
  const sim::SimulationSpec set =
      parse_scenario(
          replace(kValid, "steps: 50",
                  "steps: 50\ngoal_mode: every_slot\nprogress_m: 0.1\n"
                  "no_progress_s: 5\nsettle_s: 0\nmap:\n  - {name: wall, vertices_m: [[0, 0], "
                  "[1, 0], [1, 1]]}"),
          "test.yaml")
          .simulation;
  EXPECT_EQ(set.goal_mode, sim::GoalMode::EverySlot);
  EXPECT_EQ(set.progress_m, 0.1);
  EXPECT_EQ(set.no_progress_s, 5.0);
  EXPECT_EQ(set.settle_s, 0.0);
  ASSERT_EQ(set.team.prior_map.size(), 1U);
  EXPECT_NEAR(set.team.prior_map[0].area_m2(), 0.5, 1e-12);
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\ngoal_mode: nearest")),
              HasSubstr("test.yaml:4: goal_mode: unknown goal mode 'nearest' (allowed: centre, "
                        "every_slot)"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nno_progress_s: 0")),
              HasSubstr("no_progress_s: must be > 0"));
  EXPECT_THAT(error_of(replace(kValid, "steps: 50", "steps: 50\nsettle_s: -1")),
              HasSubstr("test.yaml:4: settle_s: must be >= 0"));
  EXPECT_THAT(
      error_of(replace(kValid, "steps: 50", "steps: 50\nmap:\n  - {vertices_m: [[0, 0], [1, 0]]}")),
      HasSubstr("map[0].vertices_m"));
}

TEST(Scenario, NarrowPassageIsSafeWithLidarPerceptionAndReproducible) {
  Scenario s = load_scenario(std::string(SAFEFORM_SCENARIO_DIR) + "/narrow_passage.yaml");
  s.simulation.perception = sim::Perception::Lidar;
  const sim::RunRecord first = sim::run_simulation(s.simulation, controller_factory(s));
  const sim::RunRecord second = sim::run_simulation(s.simulation, controller_factory(s));
  const metrics::RunMetrics m = metrics::compute_metrics(s.simulation, first, "composed");
  EXPECT_EQ(m.perception, "lidar");
  EXPECT_EQ(m.collisions, 0);
  EXPECT_GE(m.min_robot_obstacle_distance_m, 0.0);
  EXPECT_TRUE(m.time_to_goal_s.has_value());
  ASSERT_TRUE(m.max_outline_error_m.has_value());
  ASSERT_EQ(first.samples.size(), second.samples.size());
  for (std::size_t k = 0; k < first.samples.size(); ++k) {
    for (std::size_t i = 0; i < first.samples[k].size(); ++i) {
      ASSERT_EQ(first.samples[k][i].pose.position_m, second.samples[k][i].pose.position_m) << k;
    }
  }
}

TEST(Scenario, NarrowPassageHasNoRobotRobotCollision) {
  const Scenario s = load_scenario(std::string(SAFEFORM_SCENARIO_DIR) + "/narrow_passage.yaml");
  const sim::RunRecord record =
      sim::run_simulation(s.simulation, controller_factory(s, "distributed_cbf"));
  const metrics::RunMetrics m = metrics::compute_metrics(s.simulation, record, "distributed_cbf");
  EXPECT_GT(m.min_robot_robot_distance_m, 0.0);
}

TEST(Scenario, MissingFileAFolderAndAnOversizedFileAreErrors) {
  EXPECT_THAT([] { (void)load_scenario("/nonexistent.yaml"); },
              ::testing::ThrowsMessage<Error>(
                  HasSubstr("/nonexistent.yaml: cannot read the file: it does not exist")));
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "safeform_input_test";
  std::filesystem::create_directories(dir);
  EXPECT_THAT([&] { (void)load_scenario(dir); },
              ::testing::ThrowsMessage<Error>(HasSubstr("is a folder, not a file")));
  {
    std::ofstream big(dir / "big.yaml");
    big << std::string(kMaxInputFileBytes + 1, '#');
  }
  EXPECT_THAT([&] { (void)load_scenario(dir / "big.yaml"); },
              ::testing::ThrowsMessage<Error>(
                  HasSubstr("big.yaml: is 10485761 bytes, more than the 10485760")));
  std::filesystem::remove_all(dir);
}

// Sizes whose checks would take quadratic time are bounded before they are checked.
TEST(Scenario, PolygonAndTeamSizesAreLimited) {
  std::string big_polygon = "[";
  for (std::size_t k = 0; k <= kMaxPolygonVertices; ++k) {
    const double a = 6.283185307179586 * static_cast<double>(k) / (kMaxPolygonVertices + 1.0);
    big_polygon +=
        fmt::format("{}[{:.6f}, {:.6f}]", k == 0 ? "" : ", ", 5 + std::cos(a), 5 + std::sin(a));
  }
  big_polygon += "]";
  EXPECT_THAT(
      error_of(replace(kValid, "[[0.5, 0.5], [0.7, 0.5], [0.7, 0.7]]", big_polygon)),
      HasSubstr("test.yaml:13: obstacles[0].vertices_m: 2001 vertices, more than the 2000"));
  // Aliases repeat one polygon: the scenario's total is limited too.
  std::string aliased = "obstacles:\n  - vertices_m: &ring " +
                        big_polygon.substr(0, big_polygon.rfind(", [")) + "]\n";
  for (int k = 0; k < 60; ++k) aliased += "  - vertices_m: *ring\n";
  const std::string text =
      replace(kValid,
              "obstacles:\n  - vertices_m: [[0.5, 0.5], [0.7, 0.5], [0.7, 0.7]]\n"
              "    motion: {type: waypoints, waypoints_m: [[0, 0], [0.2, 0]], speed_mps: 0.1}\n",
              aliased);
  EXPECT_THAT(error_of(text), HasSubstr("more than the 100000 a scenario may have"));
}

}  // namespace
}  // namespace safeform::scenario
