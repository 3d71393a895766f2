#include "demo.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <string_view>
#include <vector>

#include "safeform/core/error.hpp"
#include "safeform/geometry/raycast.hpp"
#include "safeform/geometry/signed_distance.hpp"
#include "safeform/qp/dense_qp.hpp"

namespace safeform::app {
namespace {

using geometry::Polygon;

std::vector<Polygon> demo_obstacles() {
  return {
      Polygon({{-0.2, -0.3}, {0.2, -0.3}, {0.2, -0.2}, {-0.1, -0.2}, {-0.1, 0.3}, {-0.2, 0.3}}),
      Polygon({{0.4, 0.1}, {0.6, 0.0}, {0.55, 0.35}}),
  };
}

}  // namespace

int run_demo(const DemoOptions& options) {
  const auto require_finite = [](std::string_view option, double value) {
    if (!std::isfinite(value)) {
      throw Error(fmt::format("{} must be finite (got {})", option, value));
    }
  };
  for (const double v : options.position_m) require_finite("--position", v);
  for (const double v : options.goal_m) require_finite("--goal", v);
  require_finite("--max-speed", options.max_speed_mps);
  require_finite("--gamma", options.gamma_per_s);
  require_finite("--safety-margin", options.safety_margin_m);
  const std::vector<Polygon> obstacles = demo_obstacles();
  const Vec2 p(options.position_m[0], options.position_m[1]);
  const Vec2 goal(options.goal_m[0], options.goal_m[1]);
  fmt::print("safeform kernel demo: robot at ({:.3f}, {:.3f}) m, goal ({:.3f}, {:.3f}) m\n\n",
             p.x(), p.y(), goal.x(), goal.y());

  // One CBF row per obstacle: h = sd − d_safe, ∇hᵀu ≥ −γ h (eqs. 7–8 of the paper).
  const int n = 2;
  const auto m = static_cast<int>(obstacles.size());
  qp::RowMatrix a(m, n);
  Eigen::VectorXd b(m);
  fmt::print("signed distances:\n");
  for (int i = 0; i < m; ++i) {
    const geometry::SignedDistance sd = geometry::signed_distance(obstacles[i], p);
    const double h = sd.distance_m - options.safety_margin_m;
    a(i, 0) = sd.gradient.x();
    a(i, 1) = sd.gradient.y();
    b[i] = -options.gamma_per_s * h;
    fmt::print(
        "  obstacle {} ({} vertices): sd = {:+.4f} m, closest ({:.3f}, {:.3f}), "
        "gradient ({:+.3f}, {:+.3f}), h = {:+.4f} m\n",
        i, obstacles[i].size(), sd.distance_m, sd.closest_point_m.x(), sd.closest_point_m.y(),
        sd.gradient.x(), sd.gradient.y(), h);
  }

  fmt::print("\nray fan (8 beams, 1.5 m range):\n");
  for (int k = 0; k < 8; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / 8.0;
    const auto hit =
        geometry::cast_ray(p, Vec2(std::cos(angle), std::sin(angle)), 1.5, obstacles, {});
    if (hit) {
      fmt::print("  {:5.1f} deg: obstacle {} at {:.4f} m\n", angle * 180.0 / std::numbers::pi,
                 hit->index, hit->distance_m);
    } else {
      fmt::print("  {:5.1f} deg: no return\n", angle * 180.0 / std::numbers::pi);
    }
  }

  // min ‖u − u_nom‖²  s.t. CBF rows, |u|∞ ≤ v_max.  H = 2I, f = −2 u_nom.
  Vec2 u_nominal = goal - p;
  if (u_nominal.norm() > options.max_speed_mps) {
    u_nominal *= options.max_speed_mps / u_nominal.norm();
  }
  const Eigen::MatrixXd hessian = 2.0 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd linear = -2.0 * Eigen::VectorXd(u_nominal);
  const Eigen::VectorXd lower = Eigen::VectorXd::Constant(n, -options.max_speed_mps);
  const Eigen::VectorXd upper = Eigen::VectorXd::Constant(n, options.max_speed_mps);
  qp::DenseQpSolver solver(n, m);
  const auto start = std::chrono::steady_clock::now();
  const qp::QpStatus status = solver.solve({hessian, linear, a, b, lower, upper});
  const auto stop = std::chrono::steady_clock::now();
  const qp::QpResult& result = solver.result();
  fmt::print(
      "\nCBF-QP (n = {}, m = {} rows + box bounds): status {}, {} iterations, KKT residual "
      "{:.1e}, {:.2f} us (one cold solve)\n",
      n, m, qp::to_string(status), result.iterations, result.kkt_residual,
      std::chrono::duration<double, std::micro>(stop - start).count());
  fmt::print("  u_nominal = ({:+.4f}, {:+.4f}) m/s\n", u_nominal.x(), u_nominal.y());
  if (!result.solved()) return 1;
  fmt::print("  u_safe    = ({:+.4f}, {:+.4f}) m/s\n", result.x[0], result.x[1]);
  for (int i = 0; i < m; ++i) {
    fmt::print("  obstacle {} row multiplier {:.4f}{}\n", i, result.row_multipliers[i],
               result.row_multipliers[i] > 0 ? " (active)" : "");
  }
  return 0;
}

}  // namespace safeform::app
