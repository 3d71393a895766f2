#include "safeform/barrier/barrier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "safeform/core/error.hpp"
#include "safeform/geometry/signed_distance.hpp"

namespace safeform::barrier {

BarrierValue obstacle_barrier(const geometry::Polygon& polygon, const Vec2& velocity_mps,
                              const Vec2& position_m, double clearance_m) {
  const geometry::SignedDistance sd = geometry::signed_distance(polygon, position_m);
  return {sd.distance_m - clearance_m, sd.gradient, -sd.gradient.dot(velocity_mps)};
}

BarrierValue edge_barrier(const Vec2& a_m, const Vec2& b_m, const Vec2& velocity_mps,
                          const Vec2& position_m, double clearance_m) {
  const Vec2 edge = b_m - a_m;
  const double length2 = edge.squaredNorm();
  const double t =
      length2 > 0.0 ? std::clamp((position_m - a_m).dot(edge) / length2, 0.0, 1.0) : 0.0;
  const Vec2 away = position_m - (a_m + t * edge);
  const double distance = away.norm();
  const Vec2 gradient =
      distance > 0.0 ? Vec2(away / distance) : Vec2(-edge.y(), edge.x()).normalized();
  return {distance - clearance_m, gradient, -gradient.dot(velocity_mps)};
}

BarrierValue swept_obstacle_barrier(const geometry::Polygon& polygon, const Vec2& velocity_mps,
                                    const Vec2& acceleration_mps2, const Vec2& position_m,
                                    double clearance_m, double lookahead_s) {
  SweepScratch scratch;
  return swept_obstacle_barrier(polygon, velocity_mps, acceleration_mps2, position_m, clearance_m,
                                lookahead_s, scratch);
}

BarrierValue swept_obstacle_barrier(const geometry::Polygon& polygon, const Vec2& velocity_mps,
                                    const Vec2& acceleration_mps2, const Vec2& position_m,
                                    double clearance_m, double lookahead_s, SweepScratch& scratch) {
  const Vec2 sweep = lookahead_s * velocity_mps;
  if (!(sweep.norm() > 1e-6)) {
    return obstacle_barrier(polygon, velocity_mps, position_m, clearance_m);
  }
  std::vector<Vec2>& points = scratch.points_m;
  points.assign(polygon.vertices().begin(), polygon.vertices().end());
  for (const Vec2& v : polygon.vertices()) points.push_back(v + sweep);
  // The hull is built as a hull, without validating it again. It holds the polygon, whose area is
  // positive, so it is never degenerate; were it, the unswept barrier would stand.
  const bool swept = scratch.swept
                         ? scratch.swept->assign_hull_of(points, scratch.hull_m, scratch.sorted_m)
                         : (scratch.swept = geometry::Polygon::hull_of(points)).has_value();
  if (!swept) return obstacle_barrier(polygon, velocity_mps, position_m, clearance_m);
  BarrierValue value = obstacle_barrier(*scratch.swept, velocity_mps, position_m, clearance_m);
  value.dh_dt -= lookahead_s * std::max(0.0, value.gradient.dot(acceleration_mps2));
  return value;
}

BarrierValue pair_barrier(const Vec2& position_m, const Vec2& partner_m, double min_distance_m,
                          const Vec2& partner_velocity_mps) {
  const Vec2 p_ij = position_m - partner_m;
  return {p_ij.squaredNorm() - min_distance_m * min_distance_m, 2.0 * p_ij,
          -2.0 * p_ij.dot(partner_velocity_mps)};
}

BarrierValue formation_upper_barrier(const Vec2& position_m, const Vec2& partner_m,
                                     double desired_distance_m, double tolerance_m,
                                     double tolerance_rate_mps, const Vec2& partner_velocity_mps) {
  const Vec2 p_ij = position_m - partner_m;
  const double bound = desired_distance_m + tolerance_m;
  return {bound * bound - p_ij.squaredNorm(), -2.0 * p_ij,
          2.0 * bound * tolerance_rate_mps + 2.0 * p_ij.dot(partner_velocity_mps)};
}

BarrierValue formation_lower_barrier(const Vec2& position_m, const Vec2& partner_m,
                                     double desired_distance_m, double tolerance_m,
                                     double tolerance_rate_mps, const Vec2& partner_velocity_mps) {
  const Vec2 p_ij = position_m - partner_m;
  const double bound = desired_distance_m - tolerance_m;
  return {p_ij.squaredNorm() - bound * bound, 2.0 * p_ij,
          2.0 * bound * tolerance_rate_mps - 2.0 * p_ij.dot(partner_velocity_mps)};
}

BarrierValue connectivity_barrier(const Vec2& position_m, const Vec2& partner_m, double range_m,
                                  const Vec2& partner_velocity_mps) {
  const Vec2 p_ij = position_m - partner_m;
  return {range_m * range_m - p_ij.squaredNorm(), -2.0 * p_ij,
          2.0 * p_ij.dot(partner_velocity_mps)};
}

LyapunovValue goal_clf(const Vec2& position_m, const Vec2& goal_m) {
  const Vec2 error = position_m - goal_m;
  return {error.squaredNorm(), 2.0 * error};
}

BarrierValue scaled(const BarrierValue& value, double scale) {
  return {value.h / scale, value.gradient / scale, value.dh_dt / scale};
}

BarrierValue smooth_and(std::span<const BarrierValue> parts, double sharpness_per_m,
                        std::span<double> weights) {
  if (!(sharpness_per_m > 0.0)) throw Error("smooth_and: sharpness must be > 0");
  if (!weights.empty() && weights.size() != parts.size()) {
    throw Error("smooth_and: weights must have one entry per part");
  }
  if (parts.empty()) return {std::numeric_limits<double>::infinity(), Vec2::Zero(), 0.0};
  double h_min = parts[0].h;
  for (const BarrierValue& part : parts) h_min = std::min(h_min, part.h);
  // H = h_min − (1/k) ln Σ exp(−k (h_i − h_min)); every exponent is ≤ 0.
  double sum = 0.0;
  for (const BarrierValue& part : parts) sum += std::exp(-sharpness_per_m * (part.h - h_min));
  BarrierValue out{h_min - std::log(sum) / sharpness_per_m, Vec2::Zero(), 0.0};
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const double w = std::exp(-sharpness_per_m * (parts[i].h - h_min)) / sum;
    out.gradient += w * parts[i].gradient;
    out.dh_dt += w * parts[i].dh_dt;
    if (!weights.empty()) weights[i] = w;
  }
  return out;
}

double sigmoid_scale(double h, double steepness) {
  return 2.0 / (1.0 + std::exp(-steepness * h)) - 1.0;
}

double sigmoid_scale_derivative(double h, double steepness) {
  const double e = std::exp(-steepness * std::abs(h));  // symmetric in h; avoids overflow
  return 2.0 * steepness * e / ((1.0 + e) * (1.0 + e));
}

double smoothstep_gate(double h_tilde, double lower, double upper) {
  if (h_tilde <= lower) return 0.0;
  if (h_tilde >= upper) return 1.0;
  const double s = (h_tilde - lower) / (upper - lower);
  return s * s * (3.0 - 2.0 * s);
}

CbfRow cbf_row(const BarrierValue& value, double gain_per_s, double share) {
  return {value.gradient, share * (-gain_per_s * value.h - value.dh_dt)};
}

}  // namespace safeform::barrier
