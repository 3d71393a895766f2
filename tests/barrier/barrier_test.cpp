// Barrier primitives against central finite differences, composition bounds, and the gates.
#include "safeform/barrier/barrier.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include "safeform/core/error.hpp"
#include "safeform/core/random.hpp"
#include "safeform/geometry/polygon.hpp"
#include "support/random_problems.hpp"

namespace safeform::barrier {
namespace {

constexpr double kStep = 1e-6;

// h(p, t) evaluated with everything that moves (obstacle, partner, ε) advanced to time t.
using Field = std::function<BarrierValue(const Vec2& p, double t)>;

void expect_matches_finite_differences(const Field& field, const Vec2& p, double tolerance) {
  const BarrierValue at = field(p, 0.0);
  const double dx = (field(p + Vec2(kStep, 0), 0).h - field(p - Vec2(kStep, 0), 0).h) / (2 * kStep);
  const double dy = (field(p + Vec2(0, kStep), 0).h - field(p - Vec2(0, kStep), 0).h) / (2 * kStep);
  const double dt = (field(p, kStep).h - field(p, -kStep).h) / (2 * kStep);
  EXPECT_NEAR(at.gradient.x(), dx, tolerance);
  EXPECT_NEAR(at.gradient.y(), dy, tolerance);
  EXPECT_NEAR(at.dh_dt, dt, tolerance);
}

TEST(Barrier, ObstacleMatchesFiniteDifferencesOnRandomPolygons) {
  Rng rng(11);
  int checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::optional<geometry::Polygon> drawn;
    while (!drawn) {
      try {
        drawn.emplace(test::random_star_polygon(rng, static_cast<int>(rng.uniform_int(3, 9)),
                                                Vec2(0, 0), 1.0));
      } catch (const Error&) {
        // A degenerate ring (two nearly equal angles); draw again.
      }
    }
    const geometry::Polygon& polygon = *drawn;
    const Vec2 velocity(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
    const Vec2 p(rng.uniform(-2, 2), rng.uniform(-2, 2));
    const double clearance = rng.uniform(0.0, 0.2);
    const Field field = [&](const Vec2& q, double t) {
      const geometry::Polygon moved = polygon.transformed(Pose2{velocity * t, 0.0});
      return obstacle_barrier(moved, velocity, q, clearance);
    };
    // Skip points near the medial axis or a vertex, where sd is not differentiable.
    const BarrierValue base = field(p, 0.0);
    const Vec2 fd((field(p + Vec2(1e-4, 0), 0).h - field(p - Vec2(1e-4, 0), 0).h) / 2e-4,
                  (field(p + Vec2(0, 1e-4), 0).h - field(p - Vec2(0, 1e-4), 0).h) / 2e-4);
    if ((fd - base.gradient).norm() > 1e-3 || std::abs(base.h + clearance) < 1e-3) continue;
    expect_matches_finite_differences(field, p, 1e-6);
    EXPECT_NEAR(base.dh_dt, -base.gradient.dot(velocity), 1e-12);  // eq. 10
    ++checked;
  }
  EXPECT_GT(checked, 200);
}

TEST(Barrier, EdgeMatchesFiniteDifferencesAndTheSegmentDistance) {
  Rng rng(13);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec2 a(rng.uniform(-1, 1), rng.uniform(-1, 1));
    const Vec2 b(rng.uniform(-1, 1), rng.uniform(-1, 1));
    const Vec2 velocity(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
    const Vec2 p(rng.uniform(-2, 2), rng.uniform(-2, 2));
    const double clearance = rng.uniform(0.0, 0.2);
    const Field field = [&](const Vec2& q, double t) {
      return edge_barrier(a + velocity * t, b + velocity * t, velocity, q, clearance);
    };
    // The distance by brute force along the segment.
    double nearest = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= 20000; ++k)
      nearest = std::min(nearest, (p - (a + (b - a) * (k / 20000.0))).norm());
    EXPECT_NEAR(field(p, 0.0).h, nearest - clearance, 1e-4);
    expect_matches_finite_differences(field, p, 1e-6);
  }
}

TEST(Barrier, SweptObstacleMatchesFiniteDifferencesAndContainsTheSweep) {
  const geometry::Polygon square({{-0.1, -0.1}, {0.1, -0.1}, {0.1, 0.1}, {-0.1, 0.1}});
  const Vec2 velocity(0.0, 0.3);
  const double lookahead = 1.0;
  const Field field = [&](const Vec2& q, double t) {
    return swept_obstacle_barrier(square.transformed(Pose2{velocity * t, 0.0}), velocity,
                                  Vec2::Zero(), q, 0.05, lookahead);
  };
  for (const Vec2& p : {Vec2(0.5, 0.1), Vec2(0.4, 0.9), Vec2(-0.3, -0.5), Vec2(0.05, 0.7)}) {
    expect_matches_finite_differences(field, p, 1e-6);
  }
  // A point the obstacle reaches within the look-ahead is already unsafe (inside the sweep);
  // the plain barrier still calls it clear.
  const Vec2 ahead(0.0, 0.35);
  EXPECT_LT(swept_obstacle_barrier(square, velocity, Vec2::Zero(), ahead, 0.05, lookahead).h, 0.0);
  EXPECT_GT(obstacle_barrier(square, velocity, ahead, 0.05).h, 0.0);
  // Behind the obstacle and beside the sweep it agrees with the plain barrier.
  const Vec2 beside(0.5, 0.0);
  EXPECT_NEAR(swept_obstacle_barrier(square, velocity, Vec2::Zero(), beside, 0.05, lookahead).h,
              obstacle_barrier(square, velocity, beside, 0.05).h, 1e-12);
  // No look-ahead or no motion: exactly the plain barrier.
  EXPECT_EQ(swept_obstacle_barrier(square, velocity, Vec2::Zero(), ahead, 0.05, 0.0).h,
            obstacle_barrier(square, velocity, ahead, 0.05).h);
  EXPECT_EQ(swept_obstacle_barrier(square, Vec2::Zero(), Vec2::Zero(), ahead, 0.05, 1.0).h,
            obstacle_barrier(square, Vec2::Zero(), ahead, 0.05).h);
}

// One scratch reused for obstacles of different shapes and sizes gives the value a fresh
// computation gives.
TEST(Barrier, SweptObstacleWithScratchEqualsAFreshOne) {
  SweepScratch scratch;
  for (int k = 0; k < 12; ++k) {
    const double r = 0.05 + 0.03 * k;
    std::vector<Vec2> outline;
    for (int v = 0; v < 3 + k % 5; ++v) {
      const double angle = 2.0 * std::numbers::pi * v / (3 + k % 5);
      outline.emplace_back(r * std::cos(angle), r * std::sin(angle));
    }
    const geometry::Polygon shape(outline);
    const Vec2 velocity(0.1 * std::cos(k), 0.2 * std::sin(k));
    const Vec2 q(0.4, -0.3 + 0.05 * k);
    const BarrierValue fresh =
        swept_obstacle_barrier(shape, velocity, Vec2(0.0, 0.05), q, 0.05, 1.0);
    const BarrierValue reused =
        swept_obstacle_barrier(shape, velocity, Vec2(0.0, 0.05), q, 0.05, 1.0, scratch);
    EXPECT_EQ(fresh.h, reused.h);
    EXPECT_EQ(fresh.gradient, reused.gradient);
    EXPECT_EQ(fresh.dh_dt, reused.dh_dt);
  }
}

TEST(Barrier, SweptObstacleTimeDerivativeBoundsTheAcceleratingSweep) {
  // The obstacle accelerates: P(t) = P + v t + a t²/2, v(t) = v + a t. Ahead of it (leading face)
  // the bound is exact; beside or behind it the true ∂h/∂t is larger (the bound is conservative).
  const geometry::Polygon square({{-0.1, -0.1}, {0.1, -0.1}, {0.1, 0.1}, {-0.1, 0.1}});
  const Vec2 v0(0.0, 0.2);
  const Vec2 a(0.0, 0.1);
  const double lookahead = 1.0;
  const auto h_at = [&](const Vec2& q, double t) {
    const Vec2 offset = v0 * t + 0.5 * a * t * t;
    return swept_obstacle_barrier(square.transformed(Pose2{offset, 0.0}), v0 + a * t, a, q, 0.05,
                                  lookahead);
  };
  for (const Vec2& q : {Vec2(0.0, 0.8), Vec2(0.05, 0.6), Vec2(0.5, 0.0), Vec2(0.0, -0.5)}) {
    const double fd = (h_at(q, kStep).h - h_at(q, -kStep).h) / (2 * kStep);
    const BarrierValue value = h_at(q, 0.0);
    EXPECT_GE(fd, value.dh_dt - 1e-6);
    if (q.y() > 0.5) {
      EXPECT_NEAR(fd, value.dh_dt, 1e-6);  // closest point on the leading face
    }
  }
}

TEST(Barrier, PairFormationAndConnectivityMatchFiniteDifferences) {
  Rng rng(12);
  for (int trial = 0; trial < 500; ++trial) {
    const Vec2 p(rng.uniform(-1, 1), rng.uniform(-1, 1));
    const Vec2 partner(rng.uniform(-1, 1), rng.uniform(-1, 1));
    const Vec2 v_j(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3));
    const double d = rng.uniform(0.1, 0.8);
    const double eps = rng.uniform(0.01, 0.09);
    const double eps_rate = rng.uniform(-0.2, 0.2);
    const Field pair = [&](const Vec2& q, double t) {
      return pair_barrier(q, partner + v_j * t, d, v_j);
    };
    const Field upper = [&](const Vec2& q, double t) {
      return formation_upper_barrier(q, partner + v_j * t, d, eps + eps_rate * t, eps_rate, v_j);
    };
    const Field lower = [&](const Vec2& q, double t) {
      return formation_lower_barrier(q, partner + v_j * t, d, eps + eps_rate * t, eps_rate, v_j);
    };
    const Field link = [&](const Vec2& q, double t) {
      return connectivity_barrier(q, partner + v_j * t, d, v_j);
    };
    for (const Field* field : {&pair, &upper, &lower, &link}) {
      expect_matches_finite_differences(*field, p, 1e-6);
    }
  }
}

TEST(Barrier, PrimitiveValuesAtHandPoints) {
  const Vec2 p(0.3, 0.4);  // ‖p − 0‖ = 0.5
  EXPECT_NEAR(pair_barrier(p, Vec2::Zero(), 0.1).h, 0.25 - 0.01, 1e-15);
  EXPECT_NEAR(formation_upper_barrier(p, Vec2::Zero(), 0.4, 0.05, 0.0).h, 0.45 * 0.45 - 0.25,
              1e-15);
  EXPECT_NEAR(formation_lower_barrier(p, Vec2::Zero(), 0.4, 0.05, 0.0).h, 0.25 - 0.35 * 0.35,
              1e-15);
  EXPECT_NEAR(connectivity_barrier(p, Vec2::Zero(), 1.0).h, 0.75, 1e-15);
  const LyapunovValue clf = goal_clf(p, Vec2(1.0, 0.4));
  EXPECT_NEAR(clf.v, 0.49, 1e-15);
  EXPECT_NEAR(clf.gradient.x(), -1.4, 1e-15);
  const geometry::Polygon square({{1, -1}, {2, -1}, {2, 1}, {1, 1}});
  const BarrierValue obstacle = obstacle_barrier(square, Vec2(-0.2, 0), Vec2(0.5, 0), 0.1);
  EXPECT_NEAR(obstacle.h, 0.4, 1e-15);
  EXPECT_NEAR(obstacle.gradient.x(), -1.0, 1e-15);
  EXPECT_NEAR(obstacle.dh_dt, -0.2, 1e-15);  // approaching at 0.2 m/s
  // Eq. 11: ∇hᵀu ≥ ∇hᵀv_obs − γh → (−1) u_x ≥ 0.2 − 2·0.4.
  const CbfRow row = cbf_row(obstacle, 2.0);
  EXPECT_NEAR(row.b, 0.2 - 0.8, 1e-15);
  EXPECT_NEAR(cbf_row(obstacle, 2.0, 0.5).b, 0.5 * (0.2 - 0.8), 1e-15);
}

TEST(Barrier, SmoothAndIsBelowMinimumWithinLogBound) {
  Rng rng(13);
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 1 + static_cast<int>(rng.uniform_int(0, 9));
    std::vector<BarrierValue> parts(static_cast<std::size_t>(n));
    double h_min = 1e9;
    for (BarrierValue& part : parts) {
      part = {rng.uniform(-1, 1), Vec2(rng.uniform(-1, 1), rng.uniform(-1, 1)), rng.uniform(-1, 1)};
      h_min = std::min(h_min, part.h);
    }
    const double k = rng.uniform(1.0, 50.0);
    std::vector<double> weights(parts.size());
    const BarrierValue and_value = smooth_and(parts, k, weights);
    EXPECT_LE(and_value.h, h_min + 1e-12);
    EXPECT_GE(and_value.h, h_min - std::log(n) / k - 1e-12);
    double weight_sum = 0.0;
    for (double w : weights) weight_sum += w;
    EXPECT_NEAR(weight_sum, 1.0, 1e-12);
  }
}

TEST(Barrier, SmoothAndDerivativesMatchFiniteDifferences) {
  // Three primitives of one point; the composition's gradient and ∂/∂t against central differences.
  const geometry::Polygon square({{1, -1}, {2, -1}, {2, 1}, {1, 1}});
  const Vec2 v_obs(-0.1, 0.05);
  const Vec2 partner(0.2, 0.3);
  const Vec2 v_j(0.05, -0.02);
  const Field composed = [&](const Vec2& q, double t) {
    const std::vector<BarrierValue> parts{
        obstacle_barrier(square.transformed(Pose2{v_obs * t, 0.0}), v_obs, q, 0.1),
        scaled(pair_barrier(q, partner + v_j * t, 0.1, v_j), 0.2),
        scaled(formation_upper_barrier(q, partner + v_j * t, 0.4, 0.05 + 0.1 * t, 0.1, v_j), 0.8)};
    return smooth_and(parts, 10.0);
  };
  for (const Vec2& p : {Vec2(0.5, 0.1), Vec2(0.4, -0.2), Vec2(0.7, 0.4)}) {
    expect_matches_finite_differences(composed, p, 1e-6);
  }
}

TEST(Barrier, SmoothAndRejectsBadArguments) {
  const std::vector<BarrierValue> parts(2);
  EXPECT_THROW((void)smooth_and(parts, 0.0), Error);
  std::vector<double> weights(3);
  EXPECT_THROW((void)smooth_and(parts, 1.0, weights), Error);
  EXPECT_TRUE(std::isinf(smooth_and({}, 1.0).h));
}

TEST(Barrier, SigmoidKeepsSignAndMatchesItsDerivative) {
  EXPECT_DOUBLE_EQ(sigmoid_scale(0.0, 5.0), 0.0);
  EXPECT_NEAR(sigmoid_scale(1e3, 5.0), 1.0, 1e-12);
  EXPECT_NEAR(sigmoid_scale(-1e3, 5.0), -1.0, 1e-12);
  EXPECT_NEAR(sigmoid_scale(0.2, 5.0), 2.0 / (1.0 + std::exp(-1.0)) - 1.0, 1e-15);
  for (double h : {-0.7, -0.1, 0.0, 0.05, 0.3, 2.0}) {
    const double fd = (sigmoid_scale(h + kStep, 5.0) - sigmoid_scale(h - kStep, 5.0)) / (2 * kStep);
    EXPECT_NEAR(sigmoid_scale_derivative(h, 5.0), fd, 1e-8);
    EXPECT_EQ(sigmoid_scale(h, 5.0) > 0.0, h > 0.0);
  }
}

TEST(Barrier, SmoothstepGateAtItsBreakpoints) {
  const double a = -0.1;
  const double b = 0.2;
  EXPECT_EQ(smoothstep_gate(-0.5, a, b), 0.0);
  EXPECT_EQ(smoothstep_gate(a, a, b), 0.0);
  EXPECT_EQ(smoothstep_gate(b, a, b), 1.0);
  EXPECT_EQ(smoothstep_gate(0.9, a, b), 1.0);
  EXPECT_NEAR(smoothstep_gate(0.05, a, b), 0.5, 1e-15);                    // midpoint
  EXPECT_NEAR(smoothstep_gate(0.0, a, b), 3.0 / 9.0 - 2.0 / 27.0, 1e-15);  // s = 1/3
  // C¹ at both breakpoints: one-sided slopes vanish.
  EXPECT_NEAR((smoothstep_gate(a + kStep, a, b) - 0.0) / kStep, 0.0, 1e-4);
  EXPECT_NEAR((1.0 - smoothstep_gate(b - kStep, a, b)) / kStep, 0.0, 1e-4);
}

}  // namespace
}  // namespace safeform::barrier
