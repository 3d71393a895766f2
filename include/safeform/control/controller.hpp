#pragma once
/// @file
/// The interface every controller implements (the registry is in registry.hpp).

#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "safeform/control/agent_io.hpp"

namespace safeform::control {

/// The most QP rows a controller may reserve up front (its `reserved_rows`; rows beyond grow on
/// demand).
inline constexpr int kMaxReservedRows = 10000;

/// One QP row of a traced step.
struct TracedRow {
  std::string label;        ///< what the row is, e.g. "safety obstacle 2"
  double h = 0.0;           ///< barrier value behind it
  double gate = 1.0;        ///< Π Φ applied to it
  double multiplier = 0.0;  ///< its KKT multiplier (> 0: active)
};

/// Internals of one controller step, for `safeform run --trace` (allocates; debugging only).
struct StepTrace {
  std::vector<std::pair<std::string, double>> values;  ///< named scalars (h, slacks, ε, ...)
  std::vector<TracedRow> rows;                         ///< the QP rows
  std::vector<ObstacleEstimate> obstacles;             ///< the obstacles the step was given
  std::vector<Vec2> path_m;  ///< the path the robot follows, start first (empty: none) [m]
};

/// One robot's controller. A step reads only its AgentInput and writes a caller-owned
/// AgentOutput; once built, steps do not allocate beyond the outbox payload, except for the
/// events a controller documents (composed: its guidance map's creation, a replan, a plan round
/// teammates).
class Controller {
 public:
  virtual ~Controller() = default;
  /// Computes this step's command. Infeasibility is a status (SafeFallback), never an exception.
  [[nodiscard]] virtual StepStatus step(const AgentInput& in, AgentOutput& out) = 0;
  /// Drops warm starts and any internal state.
  virtual void reset() = 0;
  /// Appends the last step's internals to `out` (controllers without internals add nothing).
  virtual void trace(StepTrace& out) const { (void)out; }
  /// The registry name of this controller.
  [[nodiscard]] virtual std::string_view name() const = 0;
  /// Whether step() reads AgentInput::scan_points_m. A simulator scans for a controller that does,
  /// whatever the perception; for one that does not, only where perception needs the scan.
  [[nodiscard]] virtual bool reads_scan_points() const { return false; }
  /// Whether step() accepts AgentInput::nominal_mps (a caller's nominal velocity to filter).
  [[nodiscard]] virtual bool takes_nominal() const { return false; }
  /// The formation tolerance ε of the link to robot `neighbor` as the last step left it: the band
  /// [d − ε, d + ε] this robot keeps their distance in [m]. NaN where it keeps no such band (a
  /// controller without formation tolerances, or a robot that is not its formation neighbour).
  [[nodiscard]] virtual double formation_tolerance_m(int neighbor) const {
    (void)neighbor;
    return std::numeric_limits<double>::quiet_NaN();
  }
};

}  // namespace safeform::control
