#pragma once
/// @file
/// trajectory.svg: a picture of a run in the style of the paper's Fig. 3.

#include <string>

#include "safeform/sim/simulation.hpp"

namespace safeform::app {

/// An SVG drawing of the run: obstacles (moving ones at several instants, fading with time),
/// robot paths with start and end markers, formation snapshots, the goal, a legend and a 0.5 m
/// scale bar.
[[nodiscard]] std::string trajectory_svg(const sim::SimulationSpec& spec,
                                         const sim::RunRecord& record, const std::string& title);

}  // namespace safeform::app
