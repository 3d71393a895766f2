// The safeform Python extension (_safeform): pybind11 bindings over the public headers only
// (docs/python.md). The package safeform/__init__.py re-exports what users call.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "safeform/core/error.hpp"
#include "safeform/geometry/polygon.hpp"
#include "safeform/geometry/signed_distance.hpp"
#include "safeform/metrics/metrics.hpp"
#include "safeform/qp/dense_qp.hpp"
#include "safeform/scenario/scenario.hpp"
#include "safeform/sim/simulation.hpp"

namespace py = pybind11;

namespace safeform::python {
namespace {

using RowArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A scenario file could not be loaded: the message is "FILE:LINE: FIELD: what is wrong".
struct ScenarioFileError : Error {
  using Error::Error;
};

/// A run's samples as arrays, and its metrics as metrics.json writes them.
struct SimulationResult {
  py::array_t<double> t_s;                      // [T]
  py::array_t<double> positions_m;              // [T, N, 2]
  py::array_t<double> headings_rad;             // [T, N]
  py::array_t<double> commands_mps;             // [T, N, 2]
  std::vector<std::vector<std::string>> modes;  // [T][N]
  std::string metrics_json;
  std::string stop_reason;
};

scenario::Scenario load(const std::string& path) {
  try {
    return scenario::load_scenario(path);
  } catch (const Error& e) {
    throw ScenarioFileError(e.what());
  }
}

scenario::Scenario parse(const std::string& text, const std::string& source) {
  try {
    return scenario::parse_scenario(text, source);
  } catch (const Error& e) {
    throw ScenarioFileError(e.what());
  }
}

// The same choices as `safeform run` makes from its options, then the run and its metrics.
SimulationResult simulate(scenario::Scenario s, const scenario::RunOverrides& overrides) {
  scenario::apply_overrides(s, overrides, "");
  s.simulation.validate();
  const sim::ControllerFactory make = scenario::controller_factory(s);
  sim::RunRecord record;
  std::string metrics_json;
  {
    const py::gil_scoped_release release;
    record = sim::run_simulation(s.simulation, make);
    metrics_json = metrics::to_json(metrics::compute_metrics(s.simulation, record, s.controller));
  }
  const auto instants = static_cast<py::ssize_t>(record.samples.size());
  const auto robots = static_cast<py::ssize_t>(s.simulation.starts.size());
  SimulationResult result;
  result.t_s = py::array_t<double>(instants);
  result.positions_m = py::array_t<double>({instants, robots, py::ssize_t{2}});
  result.headings_rad = py::array_t<double>({instants, robots});
  result.commands_mps = py::array_t<double>({instants, robots, py::ssize_t{2}});
  auto t = result.t_s.mutable_unchecked<1>();
  auto positions = result.positions_m.mutable_unchecked<3>();
  auto headings = result.headings_rad.mutable_unchecked<2>();
  auto commands = result.commands_mps.mutable_unchecked<3>();
  result.modes.resize(record.samples.size());
  for (py::ssize_t k = 0; k < instants; ++k) {
    const auto& samples = record.samples[static_cast<std::size_t>(k)];
    t(k) = record.time_s[static_cast<std::size_t>(k)];
    for (py::ssize_t i = 0; i < robots; ++i) {
      const sim::RobotSample& r = samples[static_cast<std::size_t>(i)];
      positions(k, i, 0) = r.pose.position_m.x();
      positions(k, i, 1) = r.pose.position_m.y();
      headings(k, i) = r.pose.heading_rad;
      commands(k, i, 0) = r.command_mps.x();
      commands(k, i, 1) = r.command_mps.y();
      result.modes[static_cast<std::size_t>(k)].emplace_back(r.mode.empty() ? "final" : r.mode);
    }
  }
  result.metrics_json = std::move(metrics_json);
  result.stop_reason = std::string(sim::to_string(record.stop));
  return result;
}

// Rows of an [K, 2] array as points [m].
std::vector<Vec2> points_of(const RowArray& array, const char* name) {
  if (array.ndim() != 2 || array.shape(1) != 2) {
    throw Error(std::string(name) + " must be an array of shape [K, 2]");
  }
  const auto rows = array.unchecked<2>();
  std::vector<Vec2> points;
  for (py::ssize_t k = 0; k < rows.shape(0); ++k) points.emplace_back(rows(k, 0), rows(k, 1));
  return points;
}

py::dict signed_distance(const RowArray& polygon_m, const Vec2& point_m) {
  const geometry::Polygon polygon(points_of(polygon_m, "polygon"));
  const geometry::SignedDistance d = geometry::signed_distance(polygon, point_m);
  py::dict out;
  out["distance_m"] = d.distance_m;
  out["closest_point_m"] = d.closest_point_m;
  out["gradient"] = d.gradient;
  return out;
}

// An optional vector argument: empty when None.
Eigen::VectorXd vector_or_empty(const std::optional<Eigen::VectorXd>& v) {
  return v ? *v : Eigen::VectorXd();
}

py::dict solve_qp(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& linear,
                  const std::optional<qp::RowMatrix>& constraints,
                  const std::optional<Eigen::VectorXd>& constraint_lower,
                  const std::optional<Eigen::VectorXd>& lower,
                  const std::optional<Eigen::VectorXd>& upper) {
  const auto n = linear.size();
  if (hessian.rows() != n || hessian.cols() != n) {
    throw Error("H must be n×n for f of length n = " + std::to_string(n));
  }
  if (constraints.has_value() != constraint_lower.has_value()) {
    throw Error("A and b go together: give both or neither");
  }
  const qp::RowMatrix a = constraints ? *constraints : qp::RowMatrix(0, n);
  const Eigen::VectorXd b = vector_or_empty(constraint_lower);
  if (a.cols() != n) throw Error("A must have n = " + std::to_string(n) + " columns");
  if (b.size() != a.rows()) throw Error("b must have one entry per row of A");
  const Eigen::VectorXd lo = vector_or_empty(lower);
  const Eigen::VectorXd hi = vector_or_empty(upper);
  if ((lo.size() != 0 && lo.size() != n) || (hi.size() != 0 && hi.size() != n)) {
    throw Error("lo and hi must have length n = " + std::to_string(n) + " (or be None)");
  }
  if (n < 1) throw Error("the problem needs at least one variable");
  qp::DenseQpSolver solver(static_cast<int>(n), static_cast<int>(a.rows()));
  (void)solver.solve({hessian, linear, a, b, lo, hi});
  const qp::QpResult& r = solver.result();
  py::dict out;
  out["status"] = std::string(qp::to_string(r.status));
  out["x"] = r.x;
  out["row_multipliers"] = r.row_multipliers;
  out["bound_multipliers"] = r.bound_multipliers;
  out["iterations"] = r.iterations;
  out["kkt_residual"] = r.kkt_residual;
  out["objective"] = r.objective;
  return out;
}

}  // namespace
}  // namespace safeform::python

PYBIND11_MODULE(_safeform, m) {
  using namespace safeform;
  using namespace safeform::python;
  m.doc() = "safeform's C++ core: scenarios, runs, the QP solver and geometry (SI units).";

  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  static py::exception<ScenarioFileError> scenario_error(m, "ScenarioError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ScenarioFileError& e) {
      scenario_error(e.what());
    } catch (const Error& e) {
      error(e.what());
    }
  });

  py::class_<scenario::Scenario>(
      m, "Scenario", "A scenario: robots, formation, obstacles, sensing and controllers.")
      .def_static("load", &load, py::arg("path"),
                  "Loads a scenario file (docs/scenario-format.md). Raises ScenarioError naming "
                  "FILE:LINE: FIELD.")
      .def_static("parse", &parse, py::arg("text"), py::arg("source") = "<string>",
                  "Parses scenario YAML text; errors name `source` as the file.")
      .def_property_readonly(
          "name", [](const scenario::Scenario& s) { return s.simulation.name; }, "Its name.")
      .def_property_readonly(
          "robots", [](const scenario::Scenario& s) { return s.simulation.team.size(); },
          "Number of robots.")
      .def_property_readonly(
          "steps", [](const scenario::Scenario& s) { return s.simulation.steps; }, "Step limit.")
      .def_property_readonly(
          "dt_s", [](const scenario::Scenario& s) { return s.simulation.dt_s; },
          "Control period [s].")
      .def_property_readonly(
          "seed", [](const scenario::Scenario& s) { return s.simulation.seed; }, "Random seed.")
      .def_property_readonly(
          "controller", [](const scenario::Scenario& s) { return s.controller; },
          "The controller a run uses unless told otherwise.")
      .def_property_readonly(
          "perception",
          [](const scenario::Scenario& s) {
            return std::string(sim::to_string(s.simulation.perception));
          },
          "'oracle' or 'lidar'.")
      .def_property_readonly(
          "goal_m", [](const scenario::Scenario& s) { return s.simulation.team.goal_m; },
          "Goal of the formation centre [m].")
      .def_property_readonly(
          "formation_offsets_m",
          [](const scenario::Scenario& s) {
            const auto& offsets = s.simulation.team.formation_offsets_m;
            py::array_t<double> out({static_cast<py::ssize_t>(offsets.size()), py::ssize_t{2}});
            auto view = out.mutable_unchecked<2>();
            for (py::ssize_t i = 0; i < view.shape(0); ++i) {
              view(i, 0) = offsets[static_cast<std::size_t>(i)].x();
              view(i, 1) = offsets[static_cast<std::size_t>(i)].y();
            }
            return out;
          },
          "Each robot's slot offset from the formation centre, [N, 2] [m].")
      .def_property_readonly(
          "formation_edges",
          [](const scenario::Scenario& s) { return s.simulation.team.formation_edges; },
          "The formation graph's edges (i, j).");

  py::class_<SimulationResult>(m, "_RunArrays")
      .def_readonly("t", &SimulationResult::t_s)
      .def_readonly("positions", &SimulationResult::positions_m)
      .def_readonly("headings", &SimulationResult::headings_rad)
      .def_readonly("commands", &SimulationResult::commands_mps)
      .def_readonly("modes", &SimulationResult::modes)
      .def_readonly("metrics_json", &SimulationResult::metrics_json)
      .def_readonly("stop_reason", &SimulationResult::stop_reason);

  m.def(
      "_simulate",
      [](const scenario::Scenario& s, std::optional<std::string> controller,
         std::optional<std::string> perception, std::optional<long long> seed,
         std::optional<long long> steps, long long threads) {
        return simulate(s, {.controller = std::move(controller),
                            .perception = std::move(perception),
                            .seed = seed,
                            .steps = steps,
                            .threads = threads});
      },
      py::arg("scenario"), py::arg("controller"), py::arg("perception"), py::arg("seed"),
      py::arg("steps"), py::arg("threads"));
  m.def("_signed_distance", &signed_distance, py::arg("polygon"), py::arg("point"));
  m.def("_solve_qp", &solve_qp, py::arg("H"), py::arg("f"), py::arg("A"), py::arg("b"),
        py::arg("lo"), py::arg("hi"));
}
