// A single-integrator robot driving at a wall, filtered by one control barrier function:
//   min ‖u − u_nom‖²  s.t.  ∇hᵀu ≥ −γ h,  |u|∞ ≤ v_max,  h = sd(p, wall) − d_safe.
// Integrates 100 steps and prints how close it came. Built against the installed package.
#include <algorithm>
#include <cstdio>
#include <safeform/geometry/signed_distance.hpp>
#include <safeform/qp/dense_qp.hpp>

int main() {
  using safeform::Vec2;
  const safeform::geometry::Polygon wall({{0.5, -1.0}, {0.7, -1.0}, {0.7, 1.0}, {0.5, 1.0}});
  const double dt_s = 0.1;
  const double gamma_per_s = 2.0;
  const double safety_margin_m = 0.1;
  const double max_speed_mps = 0.2;

  safeform::qp::DenseQpSolver solver(2, 1);
  const Eigen::MatrixXd hessian = 2.0 * Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd lower = Eigen::VectorXd::Constant(2, -max_speed_mps);
  const Eigen::VectorXd upper = Eigen::VectorXd::Constant(2, max_speed_mps);
  safeform::qp::RowMatrix row(1, 2);
  Eigen::VectorXd rhs(1);

  Vec2 p(-0.5, 0.0);
  const Vec2 u_nominal(max_speed_mps, 0.0);  // straight at the wall
  double closest_m = 1e9;
  for (int step = 0; step < 100; ++step) {
    const auto sd = safeform::geometry::signed_distance(wall, p);
    row(0, 0) = sd.gradient.x();
    row(0, 1) = sd.gradient.y();
    rhs[0] = -gamma_per_s * (sd.distance_m - safety_margin_m);
    const Eigen::VectorXd linear = -2.0 * Eigen::VectorXd(u_nominal);
    if (solver.solve({hessian, linear, row, rhs, lower, upper}) != safeform::qp::QpStatus::Solved) {
      std::printf("step %d: %s\n", step, safeform::qp::to_string(solver.result().status).data());
      return 1;
    }
    p += dt_s * Vec2(solver.result().x[0], solver.result().x[1]);
    closest_m = std::min(closest_m, sd.distance_m);
  }
  std::printf("final x = %.4f m, closest distance to the wall %.4f m (margin %.2f m)\n", p.x(),
              closest_m, safety_margin_m);
  return closest_m >= safety_margin_m - 1e-9 ? 0 : 1;
}
