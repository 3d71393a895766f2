#include "safeform/control/composed_nodes.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <string_view>

#include "safeform/core/error.hpp"

namespace safeform::control {

std::string_view to_string(ComposedMode mode) {
  switch (mode) {
    case ComposedMode::Stop: return "stop";
    case ComposedMode::Safety: return "safety";
    case ComposedMode::ConnectivitySeparation: return "connectivity_separation";
    case ComposedMode::SeparateAndReach: return "separate_and_reach";
    case ComposedMode::Slack: return "slack";
    case ComposedMode::Recovery: return "recovery";
    case ComposedMode::Nominal: return "nominal";
  }
  return "unknown";
}

namespace {

using behavior::input_port;
using behavior::NodeConfig;
using behavior::NodeStatus;
using behavior::output_port;
using behavior::PortList;

/// Base of the nodes: the context, which must be set to tick.
template <class Base>
class ContextNode : public Base {
 public:
  ContextNode(const std::string& name, NodeConfig config, ComposedStepContext* context)
      : Base(name, std::move(config)), context_(context) {}

 protected:
  ComposedStepContext& context() {
    if (context_ == nullptr) {
      throw Error("composed-controller node '" + this->name() +
                  "' was built without a controller context and cannot be ticked");
    }
    return *context_;
  }
  NodeStatus result(bool holds) { return holds ? NodeStatus::Success : NodeStatus::Failure; }

 private:
  ComposedStepContext* context_;
};

using Condition = ContextNode<behavior::ConditionNode>;
using Action = ContextNode<behavior::SyncActionNode>;

class IsTerminationReached final : public Condition {
 public:
  using Condition::Condition;
  static PortList provided_ports() {
    return {input_port<double>("goal_tolerance", "0.02",
                               "distance to the robot's slot goal that counts as arrived [m]")
                .within(behavior::kPositive)};
  }

 private:
  NodeStatus tick() override {
    return result(context().goal_distance_m <= require_input<double>("goal_tolerance"));
  }
};

class IsObstacleTooClose final : public Condition {
 public:
  using Condition::Condition;
  static PortList provided_ports() {
    return {input_port<double>("d_min", "0.02",
                               "obstacle barrier value h = sd − clearance below which only "
                               "safety is kept [m]")
                .within(behavior::kNonNegative),
            input_port<double>("robot_d_min", "0.01",
                               "gap ‖p_ij‖ − d_min to a teammate below which only safety is "
                               "kept [m]")
                .within(behavior::kNonNegative)};
  }

 private:
  NodeStatus tick() override {
    const ComposedStepContext& c = context();
    return result(c.obstacle_clearance_m < require_input<double>("d_min") ||
                  c.robot_clearance_m < require_input<double>("robot_d_min"));
  }
};

class IsConnectivityAtRisk final : public Condition {
 public:
  using Condition::Condition;
  static PortList provided_ports() {
    return {input_port<double>("horizon_s", "1.0", "prediction horizon τ [s]")
                .within(behavior::kPositive),
            input_port<double>("range_margin_m", "0.05",
                               "a link is at risk if the predicted distance exceeds R_c minus "
                               "this [m]")
                .within(behavior::kNonNegative),
            input_port<double>("max_silence_s", "0.5",
                               "a neighbour unheard for longer is a broken link [s]")
                .within(behavior::kNonNegative)};
  }

 private:
  // A link is at risk if its distance, extrapolated with the relative velocity over the horizon,
  // comes within the margin of R_c, or if the neighbour has gone silent.
  NodeStatus tick() override {
    const ComposedStepContext& c = context();
    const double horizon = require_input<double>("horizon_s");
    const double limit = c.communication_range_m - require_input<double>("range_margin_m");
    const double silence = require_input<double>("max_silence_s");
    const bool at_risk = std::any_of(c.links.begin(), c.links.end(), [&](const LinkState& link) {
      return link.age_s > silence ||
             (link.offset_m + horizon * link.relative_velocity_mps).norm() > limit;
    });
    return result(at_risk);
  }
};

class IsDeadlocked final : public Condition {
 public:
  using Condition::Condition;
  static PortList provided_ports() {
    return {input_port<double>("stall_time_s", "2.0",
                               "time without progress toward the goal that counts as a "
                               "deadlock [s]")
                .within(behavior::kNonNegativeOrInfinite)};
  }

 private:
  NodeStatus tick() override {
    return result(context().time_without_progress_s >= require_input<double>("stall_time_s"));
  }
};

class SafeSeparationPreservesComm final : public Condition {
 public:
  using Condition::Condition;
  static PortList provided_ports() {
    return {
        input_port<double>("comm_range", "communication range R_c [m]").within(behavior::kPositive),
        input_port<double>("margin_m", "0.2",
                           "room below R_c every link must have to separate safely [m]")
            .within(behavior::kNonNegative)};
  }

 private:
  NodeStatus tick() override {
    const double limit = require_input<double>("comm_range") - require_input<double>("margin_m");
    const auto& links = context().links;
    return result(std::all_of(links.begin(), links.end(), [&](const LinkState& link) {
      return std::isfinite(link.age_s) && link.offset_m.norm() < limit;
    }));
  }
};

class IsObstacleProximityHighOrSlackExceeded final : public Condition {
 public:
  using Condition::Condition;
  static PortList provided_ports() {
    return {input_port<double>("proximity_m", "0.2",
                               "obstacle barrier value h below which an obstacle presses on the "
                               "formation [m]")
                .within(behavior::kNonNegative),
            input_port<double>("slack_max", "0.02",
                               "formation slack δ₃ of the last step above which the tube is "
                               "relaxed")
                .within(behavior::kNonNegativeOrInfinite)};
  }

 private:
  NodeStatus tick() override {
    ComposedStepContext& c = context();
    c.self_pressed = c.obstacle_clearance_m < require_input<double>("proximity_m");
    return result(c.self_pressed || c.neighbor_pressed ||
                  c.last_formation_slack > require_input<double>("slack_max"));
  }
};

/// Keeps passed_flag: set once the tolerances are above nominal and no obstacle has been within
/// `clearance_m` for `hold_time_s`; cleared when every tolerance is back at nominal.
class UpdatePassedFlag final : public Action {
 public:
  using Action::Action;
  static PortList provided_ports() {
    return {input_port<double>("clearance_m", "0.25",
                               "obstacle barrier value h above which the way is clear [m]")
                .within(behavior::kNonNegative),
            input_port<double>("hold_time_s", "1.0", "how long the way must stay clear [s]")
                .within(behavior::kNonNegative),
            output_port<bool>("passed_flag", "true once the obstacle has been passed")};
  }

 private:
  NodeStatus tick() override {
    const ComposedStepContext& c = context();
    if (c.obstacle_clearance_m < require_input<double>("clearance_m")) clear_since_s_ = c.time_s;
    const bool relaxed = c.tolerance_excess_m > 1e-9;
    passed_ =
        relaxed && (passed_ || c.time_s - clear_since_s_ >= require_input<double>("hold_time_s"));
    set_output("passed_flag", passed_);
    return NodeStatus::Success;
  }
  double clear_since_s_ = 0.0;
  bool passed_ = false;
};

class IsFlagSet final : public behavior::ConditionNode {
 public:
  IsFlagSet(const std::string& name, NodeConfig config, ComposedStepContext* /*context*/)
      : ConditionNode(name, std::move(config)) {}
  static PortList provided_ports() { return {input_port<bool>("flag", "the flag to test")}; }

 private:
  NodeStatus tick() override {
    return get_input<bool>("flag").value_or(false) ? NodeStatus::Success : NodeStatus::Failure;
  }
};

/// A mode action: writes its decision (levels from its ports) and succeeds.
class ModeAction : public Action {
 public:
  ModeAction(const std::string& name, NodeConfig config, ComposedStepContext* context,
             ModeDecision decision)
      : Action(name, std::move(config), context), preset_(decision) {}

  static PortList level_ports(bool connectivity, bool formation, const char* detour_after) {
    return {input_port<bool>("connectivity", connectivity ? "true" : "false",
                             "H2 (connectivity) rows active"),
            input_port<bool>("formation", formation ? "true" : "false",
                             "H3 (formation tube) rows active"),
            input_port<double>("detour_after_s", detour_after,
                               "a robot without progress for this long takes the tangential "
                               "detour (inf: never) [s]")
                .within(behavior::kNonNegativeOrInfinite)};
  }

 protected:
  NodeStatus tick() override {
    ComposedStepContext& c = context();
    const bool clf = c.decision.clf;
    const double clf_rate = c.decision.clf_rate_per_s;
    const bool follow_path = c.decision.follow_path;
    const KeepRight keep_right = c.decision.keep_right;
    c.decision = preset_;
    c.decision.keep_right = keep_right;
    c.decision.clf = clf;
    c.decision.clf_rate_per_s = clf_rate;
    c.decision.follow_path = follow_path;
    c.decision.connectivity_level = require_input<bool>("connectivity");
    c.decision.formation_level = require_input<bool>("formation");
    c.decision.detour_allowed =
        c.time_without_progress_s >= require_input<double>("detour_after_s");
    if (config().ports.contains("rate_mps")) {
      c.decision.tolerance_rate_mps = require_input<double>("rate_mps");
    }
    set_output("slack", c.last_formation_slack);
    return NodeStatus::Success;
  }

 private:
  ModeDecision preset_;
};

ModeDecision preset(ComposedMode mode, TolerancePolicy tolerance = TolerancePolicy::Hold) {
  ModeDecision d;
  d.mode = mode;
  d.tolerance = tolerance;
  d.stop = mode == ComposedMode::Stop;
  d.recovery_gain = mode == ComposedMode::Recovery;
  return d;
}

/// Registers one mode action with its Algorithm 1 level defaults and extra ports.
void register_mode(behavior::Factory& factory, ComposedStepContext* context, const std::string& id,
                   ModeDecision decision, bool connectivity, bool formation,
                   const char* detour_after, PortList extra) {
  PortList ports = ModeAction::level_ports(connectivity, formation, detour_after);
  ports.insert(ports.end(), extra.begin(), extra.end());
  factory.register_builder({id, behavior::NodeKind::Action, std::move(ports), false},
                           [context, decision](const std::string& name, NodeConfig config) {
                             return std::make_unique<ModeAction>(name, std::move(config), context,
                                                                 decision);
                           });
}

class GoalClf final : public Action {
 public:
  using Action::Action;
  static PortList provided_ports() {
    return {input_port<double>("rate_per_s", "0.5",
                               "α of the CLF row −∇Vᵀu ≥ α·V − δ_clf, V = ‖p − p_goal‖² [1/s]")
                .within(behavior::kPositive)};
  }

 private:
  NodeStatus tick() override {
    ComposedStepContext& c = context();
    c.decision.clf = true;
    c.decision.clf_rate_per_s = require_input<double>("rate_per_s");
    return NodeStatus::Success;
  }
};

class IsGoalOccluded final : public Condition {
 public:
  using Condition::Condition;
  static PortList provided_ports() { return {}; }

 private:
  NodeStatus tick() override { return result(context().goal_occluded); }
};

class FollowPath final : public Action {
 public:
  using Action::Action;
  static PortList provided_ports() { return {}; }

 private:
  // Fails when the robot's map has no path to its slot goal, so a Fallback can go on without.
  NodeStatus tick() override {
    ComposedStepContext& c = context();
    c.decision.follow_path = c.path_available;
    return result(c.path_available);
  }
};

// KeepRight's largest turn: up to a right angle [rad].
constexpr behavior::NumberRange kTurnRange{0.0, 0.5 * std::numbers::pi, false, false};

class KeepRightAction final : public Action {
 public:
  using Action::Action;
  static PortList provided_ports() {
    const KeepRight defaults;
    const auto text = [](double v) { return fmt::format("{}", v); };
    return {input_port<double>("range_m", text(defaults.range_m),
                               "how far teammates on a collision course count [m]")
                .within(behavior::kPositive),
            input_port<double>("gain_rad", text(defaults.gain_rad),
                               "turn per unit of summed collision weight [rad]")
                .within(behavior::kNonNegative),
            input_port<double>("max_turn_rad", text(defaults.max_turn_rad), "largest turn [rad]")
                .within(kTurnRange),
            input_port<double>("horizon_s", text(defaults.horizon_s),
                               "the turned CLF target's distance over v_max [s]")
                .within(behavior::kPositive),
            input_port<double>("lookahead_s", text(defaults.lookahead_s),
                               "how soon a predicted closest approach counts [s]")
                .within(behavior::kPositive),
            input_port<double>("miss_distance_m", text(defaults.miss_distance_m),
                               "how close a predicted closest approach counts [m]")
                .within(behavior::kPositive)};
  }

 private:
  NodeStatus tick() override {
    KeepRight k;
    k.active = true;
    k.range_m = require_input<double>("range_m");
    k.gain_rad = require_input<double>("gain_rad");
    k.max_turn_rad = require_input<double>("max_turn_rad");
    k.horizon_s = require_input<double>("horizon_s");
    k.lookahead_s = require_input<double>("lookahead_s");
    k.miss_distance_m = require_input<double>("miss_distance_m");
    context().decision.keep_right = k;
    return NodeStatus::Success;
  }
};

}  // namespace

void register_composed_nodes(behavior::Factory& factory, ComposedStepContext* context) {
  factory.register_node_type<IsTerminationReached>("IsTerminationReached", context);
  factory.register_node_type<IsObstacleTooClose>("IsObstacleTooClose", context);
  factory.register_node_type<IsConnectivityAtRisk>("IsConnectivityAtRisk", context);
  factory.register_node_type<IsDeadlocked>("IsDeadlocked", context);
  factory.register_node_type<SafeSeparationPreservesComm>("SafeSeparationPreservesComm", context);
  factory.register_node_type<IsObstacleProximityHighOrSlackExceeded>(
      "IsObstacleProximityHighOrSlackExceeded", context);
  factory.register_node_type<UpdatePassedFlag>("UpdatePassedFlag", context);
  factory.register_node_type<IsFlagSet>("IsFlagSet", context);
  factory.register_node_type<GoalClf>("GoalCLF", context);
  factory.register_node_type<IsGoalOccluded>("IsGoalOccluded", context);
  factory.register_node_type<FollowPath>("FollowPath", context);
  factory.register_node_type<KeepRightAction>("KeepRight", context);

  const PortList slack_out = {output_port<double>("slack", "formation slack δ₃ of the last step")};
  const PortList rate = {
      input_port<double>("rate_mps", "0.05", "|dε_ij/dt| [m/s]").within(behavior::kNonNegative)};
  PortList rate_and_slack = rate;
  rate_and_slack.push_back(slack_out.front());
  // Level defaults follow Algorithm 1, except that SlackMode keeps H3 with the raised ε_ij
  // (docs/composed.md). Stalled robots detour in the safety and separation modes.
  register_mode(factory, context, "StopMission", preset(ComposedMode::Stop), true, true, "inf", {});
  register_mode(factory, context, "SafetyQP", preset(ComposedMode::Safety), false, false, "2.0",
                {});
  register_mode(factory, context, "ConnectivityAwareSeparation",
                preset(ComposedMode::ConnectivitySeparation), true, false, "2.0", {});
  register_mode(factory, context, "SeparateAndReach", preset(ComposedMode::SeparateAndReach), false,
                false, "2.0", {});
  register_mode(factory, context, "SlackModeQP",
                preset(ComposedMode::Slack, TolerancePolicy::Raise), true, true, "inf",
                rate_and_slack);
  register_mode(factory, context, "RecoveryModeQP",
                preset(ComposedMode::Recovery, TolerancePolicy::Lower), true, true, "inf", rate);
  register_mode(factory, context, "NominalModeQP", preset(ComposedMode::Nominal), true, true, "inf",
                slack_out);
}

}  // namespace safeform::control
