#include "safeform/control/rigid_elastic.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "safeform/core/error.hpp"

namespace safeform::control {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// h^q for the class-K function α(h) = h^q, odd powers only (q = 1 or 3).
double power(double h, int q) {
  return q == 1 ? h : h * h * h;
}

}  // namespace

void RigidElasticParams::validate() const {
  require_parameter(formation_gain > 0.0, "rigid_elastic", "formation_gain", "> 0");
  require_parameter(tolerance_gain > 0.0, "rigid_elastic", "tolerance_gain", "> 0");
  require_parameter(tolerance_weight > 0.0, "rigid_elastic", "tolerance_weight", "> 0");
  require_parameter(tolerance_decay >= 0.0, "rigid_elastic", "tolerance_decay", ">= 0");
  require_parameter(tolerance_ceiling_m > 0.0, "rigid_elastic", "tolerance_ceiling_m", "> 0");
  require_parameter(initial_tolerance_m >= 0.0 && 2.0 * initial_tolerance_m <= tolerance_ceiling_m,
                    "rigid_elastic", "initial_tolerance_m",
                    ">= 0 and at most half of tolerance_ceiling_m");
  require_parameter(rigid_tolerance_m > 0.0, "rigid_elastic", "rigid_tolerance_m", "> 0");
  require_parameter(rigid_formation_gain > 0.0, "rigid_elastic", "rigid_formation_gain", "> 0");
  require_parameter(obstacle_gain > 0.0, "rigid_elastic", "obstacle_gain", "> 0");
  require_parameter(obstacle_margin_m >= 0.0, "rigid_elastic", "obstacle_margin_m", ">= 0");
  require_parameter(active_band_m2 > 0.0, "rigid_elastic", "active_band_m2", "> 0");
  require_parameter(nominal_gain > 0.0, "rigid_elastic", "nominal_gain", "> 0");
  require_parameter(nominal_speed_mps > 0.0, "rigid_elastic", "nominal_speed_mps", "> 0");
}

RigidElastic::RigidElastic(int robot, TeamSpec team, RigidElasticParams params)
    : robot_(robot), team_(std::move(team)), params_(params), solver_(1, 0) {
  params_.validate();
  if (robot < 0 || robot >= team_.size()) {
    throw Error(fmt::format("rigid_elastic: robot {} is not in a team of {}", robot, team_.size()));
  }
  if (!(team_.max_speed_mps > 0.0)) throw Error("rigid_elastic: team max_speed_mps must be > 0");
  for (const auto& [a, b] : team_.formation_edges) {
    if (a != robot_ && b != robot_) continue;
    const int other = a == robot_ ? b : a;
    neighbors_.push_back(other);
    heard_.push_back(nullptr);
    desired_m_.push_back((team_.formation_offsets_m.at(static_cast<std::size_t>(robot_)) -
                          team_.formation_offsets_m.at(static_cast<std::size_t>(other)))
                             .norm());
  }
  const int n = 2 + (params_.elastic ? static_cast<int>(neighbors_.size()) : 0);
  hessian_ = Eigen::MatrixXd::Zero(n, n);
  linear_ = Eigen::VectorXd::Zero(n);
  lower_ = Eigen::VectorXd::Constant(n, -kInfinity);
  upper_ = Eigen::VectorXd::Constant(n, kInfinity);
  reset();
  ensure_capacity(4 * static_cast<int>(neighbors_.size()) + 64);
}

void RigidElastic::reset() {
  const double start = params_.elastic ? params_.initial_tolerance_m : params_.rigid_tolerance_m;
  tolerances_.assign(neighbors_.size(), start);
  partner_tol_.assign(neighbors_.size(), start);
  last_time_s_ = -1.0;
  stopped_ = false;
}

void RigidElastic::ensure_capacity(int rows) {
  if (rows <= rows_.rows()) return;
  const int n = static_cast<int>(linear_.size());
  rows_.resize(rows, n);
  rhs_.resize(rows);
  labels_.resize(static_cast<std::size_t>(rows));
  solver_ = qp::DenseQpSolver(n, rows);
}

StepStatus RigidElastic::step(const AgentInput& in, AgentOutput& out) {
  out.mode = params_.elastic ? "elastic" : "rigid";
  const Vec2& p = in.self.position_m;
  // A caller's nominal velocity is not taken (takes_nominal() is false).
  if (!p.allFinite() || !std::isfinite(in.time_s) || in.nominal_mps) {
    out.command_mps.setZero();
    out.outbox.payload.clear();
    out.qp_status = qp::QpStatus::InvalidInput;
    return StepStatus::InvalidInput;
  }
  const double dt = last_time_s_ < 0.0 ? 0.0 : std::max(0.0, in.time_s - last_time_s_);
  last_time_s_ = in.time_s;
  // The neighbours' positions and their halves ε_ji of our links (payload: pairs of robot, ε).
  std::vector<const NeighborMessage*>& heard = heard_;
  std::fill(heard.begin(), heard.end(), nullptr);
  for (const NeighborMessage& m : in.inbox) {
    const auto it = std::find(neighbors_.begin(), neighbors_.end(), m.sender);
    if (it == neighbors_.end()) continue;
    const auto k = static_cast<std::size_t>(it - neighbors_.begin());
    heard[k] = &m;
    for (std::size_t e = 0; e + 1 < m.payload.size(); e += 2) {
      if (static_cast<int>(m.payload[e]) == robot_) partner_tol_[k] = m.payload[e + 1];
    }
  }

  Vec2 nominal = params_.nominal_gain * (team_.slot_goal(robot_) - p);
  const double cap = std::min(params_.nominal_speed_mps, team_.max_speed_mps);
  if (const double speed = nominal.norm(); speed > cap) nominal *= cap / speed;

  const bool elastic = params_.elastic;
  const int q = elastic ? 1 : 3;
  const double gain = elastic ? params_.formation_gain : params_.rigid_formation_gain;
  // Obstacle hits: h_k = ‖p − o_k‖² − d_o², the active band above the smallest.
  const double d_o = team_.robot_radius_m + params_.obstacle_margin_m;
  h_min_m2_ = kInfinity;
  for (const Vec2& o : in.scan_points_m) h_min_m2_ = std::min(h_min_m2_, (p - o).squaredNorm());
  h_min_m2_ -= d_o * d_o;
  int active = 0;
  for (const Vec2& o : in.scan_points_m) {
    active += (p - o).squaredNorm() - d_o * d_o < h_min_m2_ + params_.active_band_m2 ? 1 : 0;
  }
  ensure_capacity(4 * static_cast<int>(neighbors_.size()) + active);
  rows_.setZero();
  int m = 0;
  for (std::size_t k = 0; k < neighbors_.size(); ++k) {
    if (heard[k] == nullptr) continue;  // no position this step: no row for this link
    const Vec2 p_ij = p - heard[k]->position_m;
    const double tolerance = tolerances_[k] + partner_tol_[k];
    const double upper_bound = desired_m_[k] + tolerance;
    const double lower_bound = desired_m_[k] - tolerance;
    const int v = 2 + static_cast<int>(k);
    rows_(m, 0) = -2.0 * p_ij.x();
    rows_(m, 1) = -2.0 * p_ij.y();
    if (elastic) rows_(m, v) = 2.0 * upper_bound;
    rhs_[m] = -gain * power(upper_bound * upper_bound - p_ij.squaredNorm(), q);
    labels_[static_cast<std::size_t>(m++)] = {RowKind::FormationUpper, neighbors_[k]};
    rows_(m, 0) = 2.0 * p_ij.x();
    rows_(m, 1) = 2.0 * p_ij.y();
    if (elastic) rows_(m, v) = 2.0 * lower_bound;
    rhs_[m] = -gain * power(p_ij.squaredNorm() - lower_bound * lower_bound, q);
    labels_[static_cast<std::size_t>(m++)] = {RowKind::FormationLower, neighbors_[k]};
  }
  if (elastic) {
    for (std::size_t k = 0; k < neighbors_.size(); ++k) {
      const int v = 2 + static_cast<int>(k);
      rows_(m, v) = -1.0;
      rhs_[m] = -params_.tolerance_gain *
                (params_.tolerance_ceiling_m - tolerances_[k] - partner_tol_[k]);
      labels_[static_cast<std::size_t>(m++)] = {RowKind::ToleranceCeiling, neighbors_[k]};
      rows_(m, v) = 1.0;
      rhs_[m] = -params_.tolerance_gain * tolerances_[k];
      labels_[static_cast<std::size_t>(m++)] = {RowKind::ToleranceFloor, neighbors_[k]};
    }
  }
  obstacle_rows_ = 0;
  const double obstacle_rhs = -params_.obstacle_gain * h_min_m2_ * h_min_m2_ * h_min_m2_;
  for (const Vec2& o : in.scan_points_m) {
    if ((p - o).squaredNorm() - d_o * d_o >= h_min_m2_ + params_.active_band_m2) continue;
    rows_(m, 0) = 2.0 * (p - o).x();
    rows_(m, 1) = 2.0 * (p - o).y();
    rhs_[m] = obstacle_rhs;
    labels_[static_cast<std::size_t>(m++)] = {RowKind::ObstaclePoint, -1};
    ++obstacle_rows_;
  }
  row_count_ = m;

  // Cost ‖u − u_nom‖² + w Σ (v + k ε)², as ½ xᵀHx + fᵀx.
  hessian_.setZero();
  hessian_(0, 0) = hessian_(1, 1) = 2.0;
  linear_.setZero();
  linear_.head<2>() = -2.0 * Eigen::Vector2d(nominal);
  if (elastic) {
    for (std::size_t k = 0; k < neighbors_.size(); ++k) {
      const int v = 2 + static_cast<int>(k);
      hessian_(v, v) = 2.0 * params_.tolerance_weight;
      linear_[v] = 2.0 * params_.tolerance_weight * params_.tolerance_decay * tolerances_[k];
    }
  }
  lower_.head<2>().setConstant(-team_.max_speed_mps);
  upper_.head<2>().setConstant(team_.max_speed_mps);
  const qp::QpStatus status =
      solver_.solve({hessian_, linear_, rows_.topRows(m), rhs_.head(m), lower_, upper_});
  out.qp_status = status;
  out.qp_iterations = solver_.result().iterations;
  out.qp_rows = m;
  stopped_ = status != qp::QpStatus::Solved;
  if (stopped_) {
    out.command_mps.setZero();  // the method's rule: stop, and hold the tolerances (v = 0)
  } else {
    const std::vector<double>& x = solver_.result().x;
    out.command_mps = Vec2(x[0], x[1]);
    if (elastic) {
      for (std::size_t k = 0; k < neighbors_.size(); ++k) tolerances_[k] += dt * x[2 + k];
    }
  }
  out.outbox.payload.clear();
  for (std::size_t k = 0; k < neighbors_.size(); ++k) {
    out.outbox.payload.push_back(static_cast<double>(neighbors_[k]));
    out.outbox.payload.push_back(tolerances_[k]);
  }
  return stopped_ ? StepStatus::SafeFallback : StepStatus::Ok;
}

double RigidElastic::formation_tolerance_m(int neighbor) const {
  for (std::size_t k = 0; k < neighbors_.size(); ++k) {
    if (neighbors_[k] == neighbor) return tolerances_[k] + partner_tol_[k];
  }
  return std::numeric_limits<double>::quiet_NaN();
}

void RigidElastic::trace(StepTrace& out) const {
  out.values.emplace_back("h_min_m2", h_min_m2_);
  out.values.emplace_back("obstacle_rows", static_cast<double>(obstacle_rows_));
  out.values.emplace_back("stopped", stopped_ ? 1.0 : 0.0);
  for (std::size_t k = 0; k < neighbors_.size(); ++k) {
    out.values.emplace_back(fmt::format("tolerance_{}_m", neighbors_[k]), tolerances_[k]);
  }
  const std::vector<double>& multipliers = solver_.result().row_multipliers;
  constexpr std::array<std::string_view, 5> kNames{"formation upper", "formation lower",
                                                   "tolerance ceiling", "tolerance floor",
                                                   "obstacle point"};
  for (int r = 0; r < row_count_; ++r) {
    const RowLabel& label = labels_[static_cast<std::size_t>(r)];
    const std::string_view kind = kNames[static_cast<std::size_t>(label.kind)];
    out.rows.push_back(
        {label.neighbor >= 0 ? fmt::format("{} {}", kind, label.neighbor) : std::string(kind), 0.0,
         1.0,
         static_cast<std::size_t>(r) < multipliers.size() && !stopped_
             ? multipliers[static_cast<std::size_t>(r)]
             : 0.0});
  }
}

}  // namespace safeform::control
