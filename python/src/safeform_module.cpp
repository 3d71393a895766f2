// The safeform Python extension (_safeform): pybind11 bindings over the public headers only
// (docs/python.md). The package safeform/__init__.py re-exports what users call.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "safeform/control/controller.hpp"
#include "safeform/control/registry.hpp"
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
      result.modes[static_cast<std::size_t>(k)].emplace_back(r.mode_label());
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

// Sets the fields of one controller's parameter block named by `values` (scenario files' names
// and types), then checks the block.
template <class Params>
void set_parameters(Params& params, const std::string& controller, const py::dict& values) {
  for (const auto& [key, value] : values) {
    const auto name = py::cast<std::string>(key);
    bool found = false;
    params.visit([&](std::string_view field, auto& member) {
      if (field != name) return;
      found = true;
      using Field = std::decay_t<decltype(member)>;
      try {
        member = py::cast<Field>(value);
      } catch (const py::cast_error&) {
        throw Error(controller + " parameter " + name + ": expected " +
                    (std::is_same_v<Field, bool>       ? "a bool"
                     : std::is_integral_v<Field>       ? "an integer"
                     : std::is_floating_point_v<Field> ? "a number"
                                                       : "a string") +
                    ", got " + std::string(py::str(py::type::of(value).attr("__name__"))));
      }
    });
    if (!found) throw Error(controller + ": unknown parameter '" + name + "'");
  }
  params.validate();
}

// One controller's parameter block as a dict of its fields.
template <class Params>
py::dict parameters_of(Params params) {
  py::dict out;
  params.visit([&](std::string_view field, const auto& member) { out[py::str(field)] = member; });
  return out;
}

// An AgentInput that owns what it refers to, for callers that build one in Python.
struct OwnedAgentInput {
  int robot = 0;
  double time_s = 0.0;
  Vec2 position_m = Vec2::Zero();
  double heading_rad = 0.0;
  Vec2 velocity_mps = Vec2::Zero();
  std::vector<control::ObstacleEstimate> obstacles;
  std::vector<control::NeighborMessage> inbox;
  std::vector<control::Beacon> beacons;
  std::vector<Vec2> sensed_robots_m;
  std::vector<Vec2> scan_points_m;
  std::optional<Vec2> nominal_mps;
};

// What one controller step returned.
struct StepResult {
  Vec2 command_mps = Vec2::Zero();
  std::string status;
  std::string mode;
  control::NeighborMessage outbox;
  std::string qp_status;
  int qp_rows = 0;
  double safety_slack_m = 0.0;
};

// One robot's controller, as the simulator steps it.
class PyController {
 public:
  PyController(const std::string& name, int robot, const control::TeamSpec& team,
               const control::ControllerConfig& params)
      : robot_(robot), controller_(control::make_controller(name, robot, team, params)) {}

  StepResult step(const OwnedAgentInput& owned) {
    if (owned.robot != robot_) {
      throw Error("this controller is robot " + std::to_string(robot_) + "'s; the input is robot " +
                  std::to_string(owned.robot) + "'s");
    }
    control::AgentInput in;
    in.robot = owned.robot;
    in.time_s = owned.time_s;
    in.self = {owned.position_m, owned.heading_rad, owned.velocity_mps};
    in.obstacles = owned.obstacles;
    in.inbox = owned.inbox;
    in.beacons = owned.beacons;
    in.sensed_robots_m = owned.sensed_robots_m;
    in.scan_points_m = owned.scan_points_m;
    in.nominal_mps = owned.nominal_mps;
    const control::StepStatus status = controller_->step(in, out_);
    StepResult result;
    result.command_mps = out_.command_mps;
    result.status = std::string(control::to_string(status));
    result.mode = std::string(out_.mode);
    result.outbox = out_.outbox;
    result.qp_status = std::string(qp::to_string(out_.qp_status));
    result.qp_rows = out_.qp_rows;
    result.safety_slack_m = out_.safety_slack_m;
    return result;
  }
  void reset() { controller_->reset(); }
  [[nodiscard]] std::string name() const { return std::string(controller_->name()); }
  [[nodiscard]] int robot() const { return robot_; }
  [[nodiscard]] bool takes_nominal() const { return controller_->takes_nominal(); }

 private:
  int robot_;
  std::unique_ptr<control::Controller> controller_;
  control::AgentOutput out_;
};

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
      .def_static(
          "from_dict",
          [](const py::dict& fields, const std::string& source) {
            // The file format's keys and values as a dict (numpy arrays as lists), written as
            // JSON, which YAML reads; errors name `source`, a line of that text and the field.
            const py::object to_list =
                py::cpp_function([](const py::handle& value) { return value.attr("tolist")(); });
            const auto text = py::cast<std::string>(py::module_::import("json").attr("dumps")(
                fields, py::arg("indent") = 1, py::arg("default") = to_list));
            return parse(text, source);
          },
          py::arg("fields"), py::arg("source") = "<dict>",
          "A scenario built in code: a dict with the file format's keys (docs/scenario-format.md).")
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
          "The formation graph's edges (i, j).")
      .def_property_readonly(
          "team", [](const scenario::Scenario& s) { return s.simulation.team; },
          "The team every controller is built for.")
      .def_property_readonly(
          "controller_params", [](const scenario::Scenario& s) { return s.controllers; },
          "The scenario's controller parameter blocks.")
      .def_property_readonly(
          "sensing_range_m",
          [](const scenario::Scenario& s) { return s.simulation.sensing_range_m; },
          "Range within which a robot senses obstacles and teammates [m].");

  py::class_<control::TeamSpec>(m, "Team", "What every robot of a team knows: slots, graph, goal.")
      .def(py::init([](const RowArray& offsets_m, std::vector<std::pair<int, int>> edges,
                       const Vec2& goal_m, double robot_radius_m, double max_speed_mps,
                       double communication_range_m) {
             control::TeamSpec team;
             team.formation_offsets_m = points_of(offsets_m, "formation_offsets_m");
             team.formation_edges = std::move(edges);
             team.goal_m = goal_m;
             team.robot_radius_m = robot_radius_m;
             team.max_speed_mps = max_speed_mps;
             team.communication_range_m = communication_range_m;
             return team;
           }),
           py::arg("formation_offsets_m"), py::arg("formation_edges"), py::arg("goal_m"),
           py::arg("robot_radius_m") = 0.05, py::arg("max_speed_mps") = 0.2,
           py::arg("communication_range_m") = 1.0)
      .def_readonly("formation_edges", &control::TeamSpec::formation_edges)
      .def_readonly("goal_m", &control::TeamSpec::goal_m)
      .def_readonly("robot_radius_m", &control::TeamSpec::robot_radius_m)
      .def_readonly("max_speed_mps", &control::TeamSpec::max_speed_mps)
      .def_readonly("communication_range_m", &control::TeamSpec::communication_range_m)
      .def_property_readonly("size", &control::TeamSpec::size, "Number of robots.");

  py::class_<control::ControllerConfig>(m, "ControllerParams",
                                        "Every controller's parameter block (defaults, or a "
                                        "scenario's `controllers:`).")
      .def(py::init([](const py::dict& composed, const py::dict& distributed_cbf,
                       const py::dict& distributed_mpc, const py::dict& rigid_elastic) {
             control::ControllerConfig config;
             set_parameters(config.composed, "composed", composed);
             set_parameters(config.distributed_cbf, "distributed_cbf", distributed_cbf);
             set_parameters(config.distributed_mpc, "distributed_mpc", distributed_mpc);
             set_parameters(config.rigid_elastic, "rigid_elastic", rigid_elastic);
             return config;
           }),
           py::arg("composed") = py::dict(), py::arg("distributed_cbf") = py::dict(),
           py::arg("distributed_mpc") = py::dict(), py::arg("rigid_elastic") = py::dict(),
           "The defaults, with the fields each dict names changed (the names and units of "
           "docs/scenario-format.md); raises Error for an unknown name or a value out of range.")
      .def(
          "of",
          [](control::ControllerConfig config, const std::string& controller) {
            py::dict out;
            if (!config.with_block(controller,
                                   [&](const auto& block) { out = parameters_of(block); })) {
              throw Error("unknown controller '" + controller + "'");
            }
            return out;
          },
          py::arg("controller"), "One controller's block as a dict of its fields.");

  py::class_<control::ObstacleEstimate>(m, "ObstacleEstimate",
                                        "An obstacle as a robot perceives it (world frame).")
      .def(py::init([](const RowArray& polygon_m, const Vec2& velocity_mps,
                       const Vec2& acceleration_mps2, double margin_m, double confidence) {
             return control::ObstacleEstimate{geometry::Polygon(points_of(polygon_m, "polygon_m")),
                                              velocity_mps, acceleration_mps2, margin_m,
                                              confidence};
           }),
           py::arg("polygon_m"), py::arg("velocity_mps") = Vec2::Zero(),
           py::arg("acceleration_mps2") = Vec2::Zero(), py::arg("margin_m") = 0.0,
           py::arg("confidence") = 1.0)
      .def_property_readonly(
          "polygon_m", [](const control::ObstacleEstimate& e) { return e.polygon.vertices(); })
      .def_readonly("velocity_mps", &control::ObstacleEstimate::velocity_mps)
      .def_readonly("acceleration_mps2", &control::ObstacleEstimate::acceleration_mps2)
      .def_readonly("margin_m", &control::ObstacleEstimate::margin_m)
      .def_readonly("confidence", &control::ObstacleEstimate::confidence);

  py::class_<control::NeighborMessage>(m, "NeighborMessage",
                                       "What a robot sends its graph neighbours each step.")
      .def(py::init<>())
      .def_readwrite("sender", &control::NeighborMessage::sender)
      .def_readwrite("stamp_s", &control::NeighborMessage::stamp_s)
      .def_readwrite("position_m", &control::NeighborMessage::position_m)
      .def_readwrite("velocity_mps", &control::NeighborMessage::velocity_mps)
      .def_readwrite("payload", &control::NeighborMessage::payload)
      .def_readwrite("escaping", &control::NeighborMessage::escaping)
      .def_readwrite("yielding", &control::NeighborMessage::yielding)
      .def_readwrite("escape_clearance_m", &control::NeighborMessage::escape_clearance_m);

  py::class_<control::Beacon>(m, "Beacon", "What a robot sends every teammate in range each step.")
      .def(py::init<>())
      .def_static("of", &control::Beacon::of, py::arg("message"),
                  "The beacon that goes with a message (its sender, stamp, state).")
      .def_readwrite("sender", &control::Beacon::sender)
      .def_readwrite("stamp_s", &control::Beacon::stamp_s)
      .def_readwrite("position_m", &control::Beacon::position_m)
      .def_readwrite("velocity_mps", &control::Beacon::velocity_mps)
      .def_readwrite("escaping", &control::Beacon::escaping)
      .def_readwrite("yielding", &control::Beacon::yielding)
      .def_readwrite("escape_clearance_m", &control::Beacon::escape_clearance_m);

  py::class_<OwnedAgentInput>(m, "AgentInput", "Everything one controller step may read.")
      .def(py::init([](int robot, double time_s, const Vec2& position_m, double heading_rad,
                       const Vec2& velocity_mps, std::vector<control::ObstacleEstimate> obstacles,
                       std::vector<control::NeighborMessage> inbox,
                       std::vector<control::Beacon> beacons,
                       const std::optional<RowArray>& sensed_robots_m,
                       const std::optional<RowArray>& scan_points_m,
                       const std::optional<Vec2>& nominal_mps) {
             OwnedAgentInput in;
             in.robot = robot;
             in.time_s = time_s;
             in.position_m = position_m;
             in.heading_rad = heading_rad;
             in.velocity_mps = velocity_mps;
             in.obstacles = std::move(obstacles);
             in.inbox = std::move(inbox);
             in.beacons = std::move(beacons);
             if (sensed_robots_m)
               in.sensed_robots_m = points_of(*sensed_robots_m, "sensed_robots_m");
             if (scan_points_m) in.scan_points_m = points_of(*scan_points_m, "scan_points_m");
             in.nominal_mps = nominal_mps;
             return in;
           }),
           py::arg("robot"), py::arg("time_s"), py::arg("position_m"), py::arg("heading_rad") = 0.0,
           py::arg("velocity_mps") = Vec2::Zero(),
           py::arg("obstacles") = std::vector<control::ObstacleEstimate>{},
           py::arg("inbox") = std::vector<control::NeighborMessage>{},
           py::arg("beacons") = std::vector<control::Beacon>{},
           py::arg("sensed_robots_m") = std::nullopt, py::arg("scan_points_m") = std::nullopt,
           py::arg("nominal_mps") = std::nullopt);

  py::class_<StepResult>(m, "StepResult", "What one controller step returned.")
      .def_readonly("command_mps", &StepResult::command_mps, "Velocity command u_i [m/s].")
      .def_readonly("status", &StepResult::status, "'ok', 'safe_fallback' or 'invalid_input'.")
      .def_readonly("mode", &StepResult::mode, "The active behaviour.")
      .def_readonly("outbox", &StepResult::outbox,
                    "The message to send (sender, stamp, position and velocity are the caller's).")
      .def_readonly("qp_status", &StepResult::qp_status, "This step's QP outcome.")
      .def_readonly("qp_rows", &StepResult::qp_rows, "Rows in this step's QP.")
      .def_readonly("safety_slack_m", &StepResult::safety_slack_m,
                    "Largest slack put on a safety constraint [m] (0: none).");

  py::class_<PyController>(m, "Controller", "One robot's controller.")
      .def_static(
          "create",
          [](const std::string& name, int robot, const control::TeamSpec& team,
             const std::optional<control::ControllerConfig>& params) {
            return PyController(name, robot, team, params.value_or(control::ControllerConfig{}));
          },
          py::arg("name"), py::arg("robot"), py::arg("team"), py::arg("params") = std::nullopt,
          "Builds `name` ('composed', 'distributed_cbf', 'distributed_mpc', 'rigid_elastic') for "
          "robot `robot` of `team`, with `params` (defaults when None).")
      .def("step", &PyController::step, py::arg("input"),
           "One control step. Infeasibility is a status, never an exception.")
      .def("reset", &PyController::reset, "Forgets every past step.")
      .def_property_readonly("name", &PyController::name)
      .def_property_readonly("robot", &PyController::robot)
      .def_property_readonly("takes_nominal", &PyController::takes_nominal,
                             "Whether step() accepts AgentInput's nominal_mps (a velocity to "
                             "filter).");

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
