#include "safeform/control/distributed_cbf.hpp"

#include <fmt/format.h>

#include <cmath>

#include "safeform/control/speed_limit.hpp"
#include "safeform/core/error.hpp"
#include "safeform/geometry/signed_distance.hpp"
#include "safeform/qp/planar_qp.hpp"

namespace safeform::control {
namespace {

constexpr int kSpeedRows = kSpeedFaces;  // octagon inscribed in ‖u‖ ≤ v_max

}  // namespace

void DistributedCbfParams::validate() const {
  require_parameter(pair_gain > 0.0, "distributed_cbf", "pair_gain", "> 0");
  require_parameter(pair_distance_m > 0.0, "distributed_cbf", "pair_distance_m", "> 0");
  require_parameter(obstacle_gain > 0.0, "distributed_cbf", "obstacle_gain", "> 0");
  require_parameter(obstacle_margin_m >= 0.0, "distributed_cbf", "obstacle_margin_m", ">= 0");
  require_parameter(nominal_gain > 0.0, "distributed_cbf", "nominal_gain", "> 0");
  require_parameter(nominal_speed_mps > 0.0, "distributed_cbf", "nominal_speed_mps", "> 0");
  require_parameter(reserved_rows >= 0 && reserved_rows <= kMaxReservedRows, "distributed_cbf",
                    "reserved_rows", fmt::format("in [0, {}]", kMaxReservedRows));
}

DistributedCbf::DistributedCbf(int robot, TeamSpec team, DistributedCbfParams params)
    : robot_(robot),
      team_(std::move(team)),
      params_(params),
      rows_(params.reserved_rows + kSpeedRows, 2),
      rhs_(params.reserved_rows + kSpeedRows) {
  params_.validate();
  if (robot < 0 || robot >= team_.size()) {
    throw Error(
        fmt::format("distributed_cbf: robot {} is not in a team of {}", robot, team_.size()));
  }
  if (!(team_.max_speed_mps > 0.0)) throw Error("distributed_cbf: team max_speed_mps must be > 0");
}

void DistributedCbf::ensure_rows(int rows) {
  if (rows <= rows_.rows()) return;
  rows_.resize(rows, 2);
  rhs_.resize(rows);
}

StepStatus DistributedCbf::step(const AgentInput& in, AgentOutput& out) {
  out.mode = "distributed_cbf";
  out.outbox.payload.clear();
  const Vec2& p = in.self.position_m;
  if (!p.allFinite() || (in.nominal_mps && !in.nominal_mps->allFinite())) {
    out.command_mps.setZero();
    out.qp_status = qp::QpStatus::InvalidInput;
    return StepStatus::InvalidInput;
  }
  // Nominal: the caller's, or proportional to the slot goal and saturated; never above the speed
  // limit.
  nominal_ =
      in.nominal_mps ? *in.nominal_mps : params_.nominal_gain * (team_.slot_goal(robot_) - p);
  const double nominal_cap = in.nominal_mps
                                 ? team_.max_speed_mps
                                 : std::min(params_.nominal_speed_mps, team_.max_speed_mps);
  if (const double speed = nominal_.norm(); speed > nominal_cap) nominal_ *= nominal_cap / speed;

  ensure_rows(static_cast<int>(in.sensed_robots_m.size() + in.obstacles.size()) + kSpeedRows);
  int m = 0;
  const double d2 = params_.pair_distance_m * params_.pair_distance_m;
  const double range2 = team_.communication_range_m * team_.communication_range_m;
  for (const Vec2& other : in.sensed_robots_m) {
    const Vec2 p_ij = p - other;
    if (!p_ij.allFinite() || p_ij.squaredNorm() > range2) continue;
    const double h = p_ij.squaredNorm() - d2;
    rows_(m, 0) = 2.0 * p_ij.x();
    rows_(m, 1) = 2.0 * p_ij.y();
    rhs_[m] = -0.5 * params_.pair_gain * h * h * h;
    ++m;
  }
  for (const ObstacleEstimate& obstacle : in.obstacles) {
    const geometry::SignedDistance sd = geometry::signed_distance(obstacle.polygon, p);
    const double h =
        sd.distance_m - team_.robot_radius_m - params_.obstacle_margin_m - obstacle.margin_m;
    rows_(m, 0) = sd.gradient.x();
    rows_(m, 1) = sd.gradient.y();
    rhs_[m] = -params_.obstacle_gain * h;
    ++m;
  }
  for (int k = 0; k < kSpeedRows; ++k) {
    const SpeedFace face = speed_face(k, team_.max_speed_mps);
    rows_(m, 0) = face.normal.x();
    rows_(m, 1) = face.normal.y();
    rhs_[m] = face.bound;
    ++m;
  }
  // min ‖u − u_nom‖², the nearest point to u_nom in the rows' half-planes.
  const qp::PlanarQpResult solved =
      qp::nearest_in_half_planes(nominal_, rows_.topRows(m), rhs_.head(m));
  out.qp_status = solved.status;
  out.qp_iterations = solved.projections;
  out.qp_rows = m;
  if (solved.status != qp::QpStatus::Solved) {
    out.command_mps.setZero();  // documented fallback: stop
    return StepStatus::SafeFallback;
  }
  out.command_mps = solved.x;
  return StepStatus::Ok;
}

}  // namespace safeform::control
