#pragma once
/// @file
/// `safeform demo`: one robot's safety filter, computed with the geometry and QP kernels.

#include <array>

namespace safeform::app {

/// Options of `safeform demo`.
struct DemoOptions {
  std::array<double, 2> position_m{-0.30, 0.05};  ///< robot position [m]
  std::array<double, 2> goal_m{1.0, 0.0};         ///< goal position [m]
  double max_speed_mps = 0.2;                     ///< |u|∞ bound [m/s]
  double gamma_per_s = 5.0;                       ///< class-K gain of ḣ ≥ −γ h [1/s]
  double safety_margin_m = 0.08;                  ///< clearance kept from obstacles [m]
};

/// Prints signed distances, a ray fan and the CBF-QP solve for the options; returns the exit code.
int run_demo(const DemoOptions& options);

}  // namespace safeform::app
