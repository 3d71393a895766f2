#include "safeform/control/distributed_mpc.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include "safeform/control/speed_limit.hpp"
#include "safeform/core/error.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::control {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr int kSpeedRows = kSpeedFaces;  // octagon inscribed in ‖u‖ ≤ v_max, per step

/// A neighbour's plan as received: positions from `plan_time_s` + Ts on, or none.
struct ReceivedPlan {
  double plan_time_s = 0.0;
  std::span<const double> positions;  // x0, y0, x1, y1, ...
};

/// The position a neighbour assumes it will be at time `t_s`: its plan's entry for that time
/// (held at the plan's end), or `fallback` where there is no plan or the time precedes it.
Vec2 assumed_position(const ReceivedPlan& plan, double step_s, double t_s, const Vec2& fallback) {
  const auto points = static_cast<long>(plan.positions.size() / 2);
  if (points == 0) return fallback;
  const long index = std::lround((t_s - plan.plan_time_s) / step_s) - 1;
  if (index < 0) return fallback;
  const auto i = static_cast<std::size_t>(std::min(index, points - 1));
  return {plan.positions[2 * i], plan.positions[2 * i + 1]};
}

}  // namespace

void DistributedMpcParams::validate() const {
  require_parameter(horizon_steps >= 1 && horizon_steps <= kMaxHorizonSteps, "distributed_mpc",
                    "horizon_steps", fmt::format("in [1, {}]", kMaxHorizonSteps));
  require_parameter(step_s > 0.0, "distributed_mpc", "step_s", "> 0");
  require_parameter(tracking_weight > 0.0, "distributed_mpc", "tracking_weight", "> 0");
  require_parameter(formation_weight >= 0.0, "distributed_mpc", "formation_weight", ">= 0");
  require_parameter(input_weight >= 0.0, "distributed_mpc", "input_weight", ">= 0");
  require_parameter(rate_weight >= 0.0, "distributed_mpc", "rate_weight", ">= 0");
  require_parameter(terminal_weight >= 0.0, "distributed_mpc", "terminal_weight", ">= 0");
  require_parameter(robot_distance_m > 0.0, "distributed_mpc", "robot_distance_m", "> 0");
  require_parameter(obstacle_margin_m >= 0.0, "distributed_mpc", "obstacle_margin_m", ">= 0");
  require_parameter(cbf_decay > 0.0 && cbf_decay <= 1.0, "distributed_mpc", "cbf_decay",
                    "in (0, 1]");
  require_parameter(compatibility_m >= 0.0, "distributed_mpc", "compatibility_m", ">= 0");
  require_parameter(slack_weight > 0.0, "distributed_mpc", "slack_weight", "> 0");
  require_parameter(slack_linear_weight >= 0.0, "distributed_mpc", "slack_linear_weight", ">= 0");
}

DistributedMpc::DistributedMpc(int robot, TeamSpec team, DistributedMpcParams params)
    : robot_(robot),
      team_(std::move(team)),
      params_(params),
      horizon_(params.horizon_steps),
      solver_(1, 0) {
  params_.validate();
  if (robot < 0 || robot >= team_.size()) {
    throw Error(
        fmt::format("distributed_mpc: robot {} is not in a team of {}", robot, team_.size()));
  }
  if (!(team_.max_speed_mps > 0.0)) throw Error("distributed_mpc: team max_speed_mps must be > 0");
  const Eigen::Index n = 2 * horizon_ + 2;  // U, then the robot and the obstacle slacks
  hessian_ = Eigen::MatrixXd::Zero(n, n);
  linear_ = Eigen::VectorXd::Zero(n);
  lower_ = Eigen::VectorXd::Constant(n, -team_.max_speed_mps);
  upper_ = Eigen::VectorXd::Constant(n, team_.max_speed_mps);
  lower_.tail<2>().setZero();
  upper_.tail<2>().setConstant(kInfinity);
  inputs_ = Eigen::VectorXd::Zero(2 * horizon_);
  shifted_ = Eigen::VectorXd::Zero(2 * horizon_);
  plan_ = Eigen::VectorXd::Zero(2 * horizon_);
  assumed_ = Eigen::VectorXd::Zero(2 * horizon_);
  weight_.assign(static_cast<std::size_t>(horizon_ + 1), 0.0);
  target_.assign(static_cast<std::size_t>(horizon_ + 1), Vec2::Zero());
  ensure_rows(kSpeedRows * horizon_ + 64);
}

void DistributedMpc::reset() {
  has_plan_ = false;
  fallback_steps_ = 0;
  last_command_.setZero();
  warm_start_.clear();
  slack_ = 0.0;
}

void DistributedMpc::ensure_rows(Eigen::Index rows) {
  if (rows <= rows_.rows()) return;
  const Eigen::Index n = 2 * horizon_ + 2;
  rows_.resize(rows, n);
  rhs_.resize(rows);
  solver_ = qp::DenseQpSolver(static_cast<int>(n), static_cast<int>(rows));
}

void DistributedMpc::rollout(const Vec2& start, const Eigen::VectorXd& inputs,
                             Eigen::VectorXd& positions) const {
  Vec2 p = start;
  for (Eigen::Index k = 0; k < horizon_; ++k) {
    p += params_.step_s * inputs.segment<2>(2 * k);
    positions.segment<2>(2 * k) = p;
  }
}

void DistributedMpc::add_position_row(Eigen::Index k, const Vec2& a, double b, Eigen::Index slack) {
  // aᵀp_k = aᵀp_0 + Ts Σ_{l<k} aᵀu_l ≥ b − s.
  const int m = row_count_++;
  rows_.row(m).setZero();
  for (Eigen::Index l = 0; l < k; ++l) rows_.block<1, 2>(m, 2 * l) = params_.step_s * a.transpose();
  if (slack >= 0) rows_(m, slack) = 1.0;
  rhs_[m] = b - a.dot(start_);
}

StepStatus DistributedMpc::step(const AgentInput& in, AgentOutput& out) {
  out.mode = "distributed_mpc";
  const Vec2& p0 = in.self.position_m;
  // A caller's nominal velocity is not taken (takes_nominal() is false).
  if (!p0.allFinite() || !std::isfinite(in.time_s) || in.nominal_mps) {
    out.command_mps.setZero();
    out.outbox.payload.clear();
    out.qp_status = qp::QpStatus::InvalidInput;
    return StepStatus::InvalidInput;
  }
  start_ = p0;
  const Eigen::Index n = 2 * horizon_ + 2;
  const Eigen::Index robot_slack = n - 2;
  const Eigen::Index obstacle_slack = n - 1;
  const double ts = params_.step_s;
  const double v_max = team_.max_speed_mps;
  // Linearisation point: the previous plan shifted one step, from where the robot is now.
  if (has_plan_) {
    shifted_.head(2 * (horizon_ - 1)) = inputs_.tail(2 * (horizon_ - 1));
    shifted_.tail<2>() = inputs_.tail<2>();
  } else {
    shifted_.setZero();
  }
  rollout(p0, shifted_, assumed_);
  const Eigen::VectorXd& assumed = assumed_;
  const auto assumed_at = [&](Eigen::Index k) -> Vec2 {  // p̄_k, k = 0..N
    return k == 0 ? p0 : Vec2(assumed.segment<2>(2 * (k - 1)));
  };

  // Neighbours' plans (payload: plan time, then p_1..p_N).
  const auto plan_of = [](const NeighborMessage& m) {
    ReceivedPlan plan;
    if (m.payload.size() >= 3 && m.payload.size() % 2 == 1) {
      plan.plan_time_s = m.payload[0];
      plan.positions = std::span<const double>(m.payload).subspan(1);
    }
    return plan;
  };

  // Cost: Σ_k W_k ‖p_k − T_k‖² with W_k = q_k + w_f·|heard|, T_k the weighted target.
  const Vec2 slot = team_.slot_goal(robot_);
  std::vector<double>& weight = weight_;
  std::vector<Vec2>& target = target_;
  for (Eigen::Index k = 1; k <= horizon_; ++k) {
    const double q = params_.tracking_weight + (k == horizon_ ? params_.terminal_weight : 0.0);
    double w = q;
    Vec2 weighted = q * slot;
    for (const NeighborMessage& m : in.inbox) {
      if (m.sender < 0 || m.sender >= team_.size() || m.sender == robot_) continue;
      const Vec2 offset = team_.formation_offsets_m[static_cast<std::size_t>(robot_)] -
                          team_.formation_offsets_m[static_cast<std::size_t>(m.sender)];
      const Vec2 other =
          assumed_position(plan_of(m), ts, in.time_s + static_cast<double>(k) * ts, m.position_m);
      w += params_.formation_weight;
      weighted += params_.formation_weight * (other + offset);
    }
    weight[static_cast<std::size_t>(k)] = w;
    target[static_cast<std::size_t>(k)] = weighted / w;
  }
  hessian_.setZero();
  linear_.setZero();
  // ∂/∂u_l of Σ_{k>l} W_k ‖p_k − T_k‖²: H_lm = 2 Ts² Σ_{k>max(l,m)} W_k, f_l = 2 Ts Σ_{k>l} W_k
  // (p_0 − T_k) (p_k − T_k = Ts Σ_{l<k} u_l + p_0 − T_k).
  double suffix_weight = 0.0;
  Vec2 suffix_offset = Vec2::Zero();
  for (Eigen::Index l = horizon_ - 1; l >= 0; --l) {
    const auto k = static_cast<std::size_t>(l + 1);
    suffix_weight += weight[k];
    suffix_offset += weight[k] * (p0 - target[k]);
    for (Eigen::Index j = 0; j <= l; ++j) {
      const double h = 2.0 * ts * ts * suffix_weight;
      hessian_(2 * l, 2 * j) = hessian_(2 * j, 2 * l) = h;
      hessian_(2 * l + 1, 2 * j + 1) = hessian_(2 * j + 1, 2 * l + 1) = h;
    }
    linear_.segment<2>(2 * l) = 2.0 * ts * suffix_offset;
  }
  for (Eigen::Index k = 0; k < horizon_; ++k) {
    for (int c = 0; c < 2; ++c) {
      const Eigen::Index i = 2 * k + c;
      hessian_(i, i) += 2.0 * params_.input_weight + 2.0 * params_.rate_weight;
      if (k + 1 < horizon_) hessian_(i, i) += 2.0 * params_.rate_weight;
      if (k > 0) {
        hessian_(i, i - 2) -= 2.0 * params_.rate_weight;
        hessian_(i - 2, i) -= 2.0 * params_.rate_weight;
      }
    }
  }
  linear_.head<2>() -= 2.0 * params_.rate_weight * Eigen::Vector2d(last_command_);
  for (const Eigen::Index s : {robot_slack, obstacle_slack}) {
    hessian_(s, s) = 2.0 * params_.slack_weight;
    linear_[s] = params_.slack_linear_weight;
  }

  // Rows.
  row_count_ = 0;
  const auto reach_robots = static_cast<double>(horizon_) * ts * 2.0 * v_max;
  int robot_count = 0;
  for (const Vec2& other : in.sensed_robots_m) {
    robot_count +=
        other.allFinite() && (other - p0).norm() - params_.robot_distance_m <= reach_robots ? 1 : 0;
  }
  const double clearance_base = team_.robot_radius_m + params_.obstacle_margin_m;
  ensure_rows(kSpeedRows * horizon_ + 4 * horizon_ +
              horizon_ * (robot_count + static_cast<int>(in.obstacles.size())));
  for (Eigen::Index k = 0; k < horizon_; ++k) {
    for (int j = 0; j < kSpeedRows; ++j) {
      const SpeedFace face = speed_face(j, v_max);
      const int m = row_count_++;
      rows_.row(m).setZero();
      rows_(m, 2 * k) = face.normal.x();
      rows_(m, 2 * k + 1) = face.normal.y();
      rhs_[m] = face.bound;
    }
  }
  if (params_.compatibility_m > 0.0 && has_plan_) {
    for (Eigen::Index k = 1; k <= horizon_; ++k) {
      const Vec2 a = assumed_at(k);
      for (const Vec2& axis : {Vec2(Vec2::UnitX()), Vec2(Vec2::UnitY())}) {
        add_position_row(k, axis, axis.dot(a) - params_.compatibility_m, -1);
        add_position_row(k, -axis, -axis.dot(a) - params_.compatibility_m, -1);
      }
    }
  }
  for (const Vec2& other : in.sensed_robots_m) {
    if (!other.allFinite() || (other - p0).norm() - params_.robot_distance_m > reach_robots) {
      continue;
    }
    // Its plan if it is a neighbour whose message places it here, else it holds its position.
    ReceivedPlan plan;
    for (const NeighborMessage& m : in.inbox) {
      if ((m.position_m - other).norm() < team_.robot_radius_m) plan = plan_of(m);
    }
    for (Eigen::Index k = 1; k <= horizon_; ++k) {
      const Vec2 mine = assumed_at(k);
      const Vec2 theirs =
          assumed_position(plan, ts, in.time_s + static_cast<double>(k) * ts, other);
      const Vec2 gap = mine - theirs;
      const Vec2 normal = gap.norm() > 1e-9 ? Vec2(gap.normalized()) : Vec2(Vec2::UnitX());
      add_position_row(k, normal,
                       0.5 * params_.robot_distance_m + normal.dot(0.5 * (mine + theirs)),
                       robot_slack);
    }
  }
  for (const ObstacleEstimate& obstacle : in.obstacles) {
    const double clearance = clearance_base + obstacle.margin_m;
    const double reach =
        static_cast<double>(horizon_) * ts * (v_max + obstacle.velocity_mps.norm());
    if (geometry::signed_distance(obstacle.polygon, p0).distance_m - clearance > reach) continue;
    // The obstacle predicted at step k, linearised at p̄_k: sd + nᵀ(p − p̄) (exact for convex).
    const auto linearised = [&](Eigen::Index k) {
      const Vec2 shift = static_cast<double>(k) * ts * obstacle.velocity_mps;
      return geometry::signed_distance(obstacle.polygon, assumed_at(k) - shift);
    };
    if (!params_.discrete_cbf) {
      for (Eigen::Index k = 1; k <= horizon_; ++k) {
        const geometry::SignedDistance sd = linearised(k);
        add_position_row(k, sd.gradient, clearance - sd.distance_m + sd.gradient.dot(assumed_at(k)),
                         obstacle_slack);
      }
      continue;
    }
    // h_{k+1} − (1 − g) h_k ≥ −s with h_k = sd_k + n_kᵀ(p_k − p̄_k) − clearance; h_0 is known.
    const double keep = 1.0 - params_.cbf_decay;
    geometry::SignedDistance previous = linearised(0);
    for (Eigen::Index k = 1; k <= horizon_; ++k) {
      const geometry::SignedDistance sd = linearised(k);
      add_position_row(
          k, sd.gradient,
          clearance - sd.distance_m + sd.gradient.dot(assumed_at(k)) +
              keep * (previous.distance_m - clearance - previous.gradient.dot(assumed_at(k - 1))),
          obstacle_slack);
      // The −(1 − g) n_{k−1}ᵀ p_{k−1} term, p_{k−1} = p_0 + Ts Σ_{l<k−1} u_l.
      const int m = row_count_ - 1;
      for (Eigen::Index l = 0; l < k - 1; ++l) {
        rows_.block<1, 2>(m, 2 * l) -= keep * ts * previous.gradient.transpose();
      }
      rhs_[m] += keep * previous.gradient.dot(start_);
      previous = sd;
    }
  }

  // Warm start: the previous active bounds, shifted one step (rows change every step).
  std::vector<qp::QpConstraint>& warm = warm_start_;
  std::erase_if(warm, [&](qp::QpConstraint& c) {
    if (c.kind == qp::QpConstraint::Kind::Row) return true;
    if (c.index >= 2 * horizon_) return false;  // the slacks' bounds
    c.index -= 2;
    return c.index < 0;
  });
  const qp::QpStatus status = solver_.solve(
      {hessian_, linear_, rows_.topRows(row_count_), rhs_.head(row_count_), lower_, upper_}, warm);
  out.qp_status = status;
  out.qp_iterations = solver_.result().iterations;
  out.qp_rows = row_count_;
  StepStatus result = StepStatus::Ok;
  if (status == qp::QpStatus::Solved) {
    const std::vector<double>& x = solver_.result().x;
    for (int i = 0; i < 2 * horizon_; ++i) inputs_[i] = x[static_cast<std::size_t>(i)];
    slack_ = std::max(x[static_cast<std::size_t>(robot_slack)],
                      x[static_cast<std::size_t>(obstacle_slack)]);
    warm = solver_.result().active_set;
    fallback_steps_ = 0;
    has_plan_ = true;
  } else {
    // Fallbacks: the shifted previous plan while it lasts, then stop.
    result = StepStatus::SafeFallback;
    warm.clear();
    slack_ = 0.0;
    ++fallback_steps_;
    if (has_plan_ && fallback_steps_ < horizon_) {
      inputs_ = shifted_;
    } else {
      inputs_.setZero();
      has_plan_ = false;
    }
  }
  rollout(p0, inputs_, plan_);
  out.safety_slack_m = slack_;
  out.command_mps = inputs_.head<2>();
  last_command_ = out.command_mps;
  out.outbox.payload.clear();
  out.outbox.payload.push_back(in.time_s);
  for (int i = 0; i < 2 * horizon_; ++i) out.outbox.payload.push_back(plan_[i]);
  return result;
}

void DistributedMpc::trace(StepTrace& out) const {
  out.values.emplace_back("slack_m", slack_);
  out.values.emplace_back("fallback_steps", static_cast<double>(fallback_steps_));
  out.values.emplace_back("rows", static_cast<double>(row_count_));
  const std::vector<double>& multipliers = solver_.result().row_multipliers;
  for (int r = 0; r < row_count_; ++r) {
    out.rows.push_back({fmt::format("row {}", r), 0.0, 1.0,
                        static_cast<std::size_t>(r) < multipliers.size()
                            ? multipliers[static_cast<std::size_t>(r)]
                            : 0.0});
  }
}

}  // namespace safeform::control
