#pragma once
/// @file
/// Control-barrier primitives of the paper's §IV (eqs. 7–21) for a single-integrator robot
/// ṗ_i = u_i, their smooth Boolean composition, and the gating functions of the hierarchical QP.
///
/// Every primitive h(p_i, t) returns its value, its gradient with respect to the robot's own
/// position p_i, and ∂h/∂t, which carries obstacle motion and changing tolerances ε_ij(t). The CBF
/// condition on a primitive is  ∇hᵀu + ∂h/∂t ≥ −γ·h  (cbf_row builds it as a row aᵀu ≥ b).

#include <optional>
#include <span>
#include <vector>

#include "safeform/core/types.hpp"
#include "safeform/geometry/polygon.hpp"

namespace safeform::barrier {

/// A barrier value with its derivatives. The safe set is h ≥ 0.
struct BarrierValue {
  double h = 0.0;                ///< barrier value (units of the primitive: m or m²)
  Vec2 gradient = Vec2::Zero();  ///< ∂h/∂p_i, with respect to the robot's own position
  double dh_dt = 0.0;            ///< ∂h/∂t at fixed p_i (obstacle motion, ε̇ terms)
};

/// A goal Lyapunov function value V ≥ 0 with its gradient.
struct LyapunovValue {
  double v = 0.0;                ///< V (m²)
  Vec2 gradient = Vec2::Zero();  ///< ∂V/∂p_i (m)
};

/// One linear QP row aᵀu ≥ b in the robot's velocity u.
struct CbfRow {
  Vec2 a = Vec2::Zero();  ///< coefficient of u
  double b = 0.0;         ///< right-hand side
};

/// Obstacle barrier (eqs. 7 and 9): h = sd(p_i, P(t)) − clearance_m, where the polygon P(t) moves
/// rigidly with velocity `velocity_mps` (zero for a static obstacle, eq. 7). Then
/// ∂h/∂t = −∇hᵀv_obs, so cbf_row gives eq. 11: ∇hᵀu ≥ ∇hᵀv_obs − γ·h (eq. 8 when v_obs = 0).
[[nodiscard]] BarrierValue obstacle_barrier(const geometry::Polygon& polygon,
                                            const Vec2& velocity_mps, const Vec2& position_m,
                                            double clearance_m);

/// Edge barrier: h = dist(p_i, [a, b]) − clearance_m for one edge of a polygon moving rigidly
/// with `velocity_mps`, with ∂h/∂t = −∇hᵀv_obs. A robot outside a non-convex polygon is kept
/// outside by one such row per nearby edge: the polygon's signed distance has one gradient, so a
/// single row cannot hold both walls of a concave notch. @pre p_i is not on the segment.
[[nodiscard]] BarrierValue edge_barrier(const Vec2& a_m, const Vec2& b_m, const Vec2& velocity_mps,
                                        const Vec2& position_m, double clearance_m);

/// Swept obstacle barrier: the obstacle barrier of the region the polygon sweeps over the next
/// `lookahead_s` seconds at constant velocity, conv(P ∪ P + T·v_obs), so that a robot keeps out of
/// a moving obstacle's path, not only clear of where it is now (an obstacle faster than the robot
/// cannot otherwise be escaped once it is close). Its trailing face moves with v_obs and its
/// leading face with v_obs + T·a_obs, so ∂h/∂t is bounded below by
/// −∇hᵀv_obs − T·max(0, ∇hᵀa_obs), which is what dh_dt returns (exact when a_obs = 0: a robust
/// time-varying CBF). lookahead_s = 0, or a still obstacle, gives obstacle_barrier. The hull fills
/// a non-convex moving polygon's concavities (conservative).
[[nodiscard]] BarrierValue swept_obstacle_barrier(const geometry::Polygon& polygon,
                                                  const Vec2& velocity_mps,
                                                  const Vec2& acceleration_mps2,
                                                  const Vec2& position_m, double clearance_m,
                                                  double lookahead_s);

/// What swept_obstacle_barrier keeps between calls, so that a controller that holds one makes
/// no allocation once it has seen its largest obstacle.
struct SweepScratch {
  std::vector<Vec2> points_m;              // the polygon and its swept copy
  std::vector<Vec2> hull_m;                // convex_hull's output
  std::vector<Vec2> sorted_m;              // convex_hull's sorted points
  std::optional<geometry::Polygon> swept;  // the last swept region
};

/// swept_obstacle_barrier with its buffers in `scratch`; the same value.
[[nodiscard]] BarrierValue swept_obstacle_barrier(const geometry::Polygon& polygon,
                                                  const Vec2& velocity_mps,
                                                  const Vec2& acceleration_mps2,
                                                  const Vec2& position_m, double clearance_m,
                                                  double lookahead_s, SweepScratch& scratch);

/// Inter-robot barrier (eq. 12): h = ‖p_i − p_j‖² − d_min² (m²). `partner_velocity_mps` is the
/// velocity assumed for robot j; it enters ∂h/∂t = −2(p_i − p_j)ᵀv_j (zero under split
/// responsibility, where each robot takes its half of the condition instead).
[[nodiscard]] BarrierValue pair_barrier(const Vec2& position_m, const Vec2& partner_m,
                                        double min_distance_m,
                                        const Vec2& partner_velocity_mps = Vec2::Zero());

/// Formation-tube upper barrier (eq. 15): h = (d_ij + ε)² − ‖p_i − p_j‖², with
/// ∂h/∂t = 2(d_ij + ε)·ε̇ − 2(p_i − p_j)ᵀ(−v_j).
[[nodiscard]] BarrierValue formation_upper_barrier(const Vec2& position_m, const Vec2& partner_m,
                                                   double desired_distance_m, double tolerance_m,
                                                   double tolerance_rate_mps,
                                                   const Vec2& partner_velocity_mps = Vec2::Zero());

/// Formation-tube lower barrier (eq. 16): h = ‖p_i − p_j‖² − (d_ij − ε)², with
/// ∂h/∂t = 2(d_ij − ε)·ε̇ − 2(p_i − p_j)ᵀv_j.
[[nodiscard]] BarrierValue formation_lower_barrier(const Vec2& position_m, const Vec2& partner_m,
                                                   double desired_distance_m, double tolerance_m,
                                                   double tolerance_rate_mps,
                                                   const Vec2& partner_velocity_mps = Vec2::Zero());

/// Connectivity barrier: h = R² − ‖p_i − p_j‖², keeping the pair within range R [m].
[[nodiscard]] BarrierValue connectivity_barrier(const Vec2& position_m, const Vec2& partner_m,
                                                double range_m,
                                                const Vec2& partner_velocity_mps = Vec2::Zero());

/// Goal CLF (eq. 19): V = ‖p_i − p_goal‖².
[[nodiscard]] LyapunovValue goal_clf(const Vec2& position_m, const Vec2& goal_m);

/// The barrier divided by a positive constant `scale` (same safe set): used to bring squared-
/// distance primitives (m²) to metres before they are composed with distance primitives.
[[nodiscard]] BarrierValue scaled(const BarrierValue& value, double scale);

/// Smooth Boolean AND by log-sum-exp (baselines.md §4): H = −(1/k)·ln Σ exp(−k·h_i), with
/// ∇H = Σ w_i ∇h_i and ∂H/∂t = Σ w_i ∂h_i/∂t, w = softmax(−k·h). min h − ln(n)/k ≤ H ≤ min h, so
/// H ≥ 0 implies every h_i ≥ 0. Evaluated stably (the minimum is factored out). If `weights` is
/// not empty it receives the n weights (it must have n entries). An empty input returns h = +∞.
/// @throws safeform::Error if sharpness_per_m ≤ 0 or weights has the wrong size.
[[nodiscard]] BarrierValue smooth_and(std::span<const BarrierValue> parts, double sharpness_per_m,
                                      std::span<double> weights = {});

/// Sigmoid scaling of eq. 21: H̃ = 2/(1 + e^(−w·H)) − 1 ∈ (−1, 1), with the same sign as H.
[[nodiscard]] double sigmoid_scale(double h, double steepness);

/// Derivative dH̃/dH of sigmoid_scale.
[[nodiscard]] double sigmoid_scale_derivative(double h, double steepness);

/// Smoothstep indicator Φ(H̃) of §IV-E: 0 below a, 1 above b, 3s² − 2s³ with s = (H̃−a)/(b−a)
/// between. Requires a < 0 < b (checked by the caller's parameter validation).
[[nodiscard]] double smoothstep_gate(double h_tilde, double lower, double upper);

/// The CBF row of a primitive: ∇hᵀu ≥ share·(−γ·h − ∂h/∂t). share = 1 for a constraint the robot
/// owns alone; share = ½ for the split responsibility of a pair (each robot guarantees half of the
/// required rate, so the two together satisfy ḣ ≥ −γ·h).
[[nodiscard]] CbfRow cbf_row(const BarrierValue& value, double gain_per_s, double share = 1.0);

}  // namespace safeform::barrier
