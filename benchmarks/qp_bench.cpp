// Dense QP solve time: safeform's Goldfarb–Idnani solver against ALGLIB's minqp (BLEIC and
// DENSE-IPM) on the same problems, drawn the way the controllers' QPs look.
//
//   build/release/bin/qp_bench                  # all shapes, summary table at the end
//   build/release/bin/qp_bench --benchmark_repetitions=5   # table: lowest median of 5 runs
//   build/release/bin/qp_bench --benchmark_filter=n2_m30
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <optimization.h>

#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "per_call_timer.hpp"
#include "safeform/core/random.hpp"
#include "safeform/qp/dense_qp.hpp"

namespace safeform::bench {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxSpeed = 0.2;  // [m/s], the Robotarium's limit
constexpr int kPoolSize = 256;

using Problem = qp::QpProblem;

Eigen::Vector2d random_unit(Rng& rng) {
  const double angle = rng.uniform(0.0, 2.0 * std::numbers::pi);
  return {std::cos(angle), std::sin(angle)};
}

// Barrier value: mostly far from the boundary, a third of the rows close to it.
double barrier_value(Rng& rng) {
  return rng.bernoulli(0.3) ? rng.uniform(0.0, 0.02) : rng.uniform(0.02, 0.5);
}

// min ‖u − u_nom‖² s.t. ∇h_iᵀu ≥ −γ h_i, |u|∞ ≤ v_max: a single-integrator CBF-QP.
Problem cbf_problem(Rng& rng, int rows) {
  Problem p;
  const Eigen::Vector2d u_nominal = kMaxSpeed * rng.uniform(0.5, 1.0) * random_unit(rng);
  p.hessian = 2.0 * Eigen::Matrix2d::Identity();
  p.linear = -2.0 * u_nominal;
  p.constraints.resize(rows, 2);
  p.constraint_lower.resize(rows);
  for (int i = 0; i < rows; ++i) {
    const Eigen::Vector2d gradient = random_unit(rng);
    p.constraints(i, 0) = gradient.x();
    p.constraints(i, 1) = gradient.y();
    p.constraint_lower[i] = -rng.uniform(1.0, 5.0) * barrier_value(rng);
  }
  p.lower = Eigen::Vector2d::Constant(-kMaxSpeed);
  p.upper = Eigen::Vector2d::Constant(kMaxSpeed);
  return p;
}

// Two inputs plus four slacks δ_ℓ ≥ 0 weighted κ_ℓ = 1, 10, 100, 1000. A quarter of the rows are
// hard (safety); the others belong to a relaxable level and may start violated (h < 0).
Problem slack_problem(Rng& rng, int rows) {
  Problem p;
  const int n = 6;
  const Eigen::Vector2d u_nominal = kMaxSpeed * rng.uniform(0.5, 1.0) * random_unit(rng);
  p.hessian = Eigen::MatrixXd::Zero(n, n);
  p.hessian.diagonal() << 2.0, 2.0, 1.0, 10.0, 100.0, 1000.0;
  p.linear = Eigen::VectorXd::Zero(n);
  p.linear.head(2) = -2.0 * u_nominal;
  p.constraints = qp::RowMatrix::Zero(rows, n);
  p.constraint_lower.resize(rows);
  for (int i = 0; i < rows; ++i) {
    const Eigen::Vector2d gradient = random_unit(rng);
    p.constraints(i, 0) = gradient.x();
    p.constraints(i, 1) = gradient.y();
    const bool hard = i % 4 == 0;
    const double h = hard ? barrier_value(rng) : rng.uniform(-0.05, 0.3);
    if (!hard) p.constraints(i, 2 + static_cast<int>(rng.uniform_int(0, 3))) = 1.0;
    p.constraint_lower[i] = -rng.uniform(1.0, 5.0) * h;
  }
  p.lower = Eigen::VectorXd::Zero(n);
  p.lower.head(2).setConstant(-kMaxSpeed);
  p.upper = Eigen::VectorXd::Constant(n, kInf);
  p.upper.head(2).setConstant(kMaxSpeed);
  return p;
}

// Condensed single-integrator MPC: inputs u_0..u_{T−1} (2 each), positions p_k = p_0 + dt Σ_{j<k}
// u_j. Cost Σ q‖p_k − p_goal‖² + r‖u_k‖²; rows are linearised keep-out constraints g_kᵀ p_k ≥ c_k.
Problem mpc_problem(Rng& rng, int horizon, int rows_per_step) {
  Problem p;
  const int n = 2 * horizon;
  const double dt = 0.1;
  const double q = 1.0;
  const double r = 0.1;
  Eigen::MatrixXd position_map = Eigen::MatrixXd::Zero(n, n);  // stacked p_k − p_0 = B u
  for (int k = 0; k < horizon; ++k) {
    for (int j = 0; j <= k; ++j)
      position_map.block(2 * k, 2 * j, 2, 2) = dt * Eigen::Matrix2d::Identity();
  }
  const Eigen::Vector2d goal_offset = rng.uniform(0.5, 2.0) * random_unit(rng);
  const Eigen::VectorXd target = goal_offset.replicate(horizon, 1);
  p.hessian =
      2.0 * (q * position_map.transpose() * position_map + r * Eigen::MatrixXd::Identity(n, n));
  p.linear = -2.0 * q * position_map.transpose() * target;
  const int rows = horizon * rows_per_step;
  p.constraints.resize(rows, n);
  p.constraint_lower.resize(rows);
  for (int k = 0; k < horizon; ++k) {
    for (int c = 0; c < rows_per_step; ++c) {
      const Eigen::Vector2d g = random_unit(rng);
      const int row = k * rows_per_step + c;
      p.constraints.row(row) = g.transpose() * position_map.middleRows(2 * k, 2);
      p.constraint_lower[row] = -barrier_value(rng);
    }
  }
  p.lower = Eigen::VectorXd::Constant(n, -kMaxSpeed);
  p.upper = Eigen::VectorXd::Constant(n, kMaxSpeed);
  return p;
}

struct Shape {
  std::string name;
  std::function<Problem(Rng&)> make;
};

const std::vector<Shape>& shapes() {
  static const std::vector<Shape> all{
      {"n2_m10", [](Rng& rng) { return cbf_problem(rng, 10); }},
      {"n2_m30", [](Rng& rng) { return cbf_problem(rng, 30); }},
      {"n2_m100", [](Rng& rng) { return cbf_problem(rng, 100); }},
      {"n6_m40", [](Rng& rng) { return slack_problem(rng, 40); }},
      {"n30_m150", [](Rng& rng) { return mpc_problem(rng, 15, 10); }},
  };
  return all;
}

std::vector<Problem> pool(const Shape& shape) {
  Rng rng = Rng::derive(2026, std::hash<std::string>{}(shape.name));
  std::vector<Problem> problems;
  for (int i = 0; i < kPoolSize; ++i) problems.push_back(shape.make(rng));
  return problems;
}

enum class AlglibMethod { Bleic, DenseIpm };

const char* name(AlglibMethod method) {
  return method == AlglibMethod::Bleic ? "bleic" : "dense_ipm";
}

// ALGLIB minqp with the problem converted to its arrays up front; a solve sets the terms,
// constraints and bounds, optimises and reads the result, as a control loop would each step.
class AlglibQp {
 public:
  AlglibQp(const Problem& p, AlglibMethod method) : n_(static_cast<int>(p.linear.size())) {
    const auto m = static_cast<int>(p.constraints.rows());
    hessian_.setlength(n_, n_);
    linear_.setlength(n_);
    lower_.setlength(n_);
    upper_.setlength(n_);
    scale_.setlength(n_);
    for (int i = 0; i < n_; ++i) {
      for (int j = 0; j < n_; ++j) hessian_(i, j) = p.hessian(i, j);
      linear_(i) = p.linear[i];
      lower_(i) = std::isfinite(p.lower[i]) ? p.lower[i] : alglib::fp_neginf;
      upper_(i) = std::isfinite(p.upper[i]) ? p.upper[i] : alglib::fp_posinf;
      scale_(i) = 1.0;
    }
    rows_.setlength(m, n_);
    rows_lower_.setlength(m);
    rows_upper_.setlength(m);
    for (int r = 0; r < m; ++r) {
      for (int c = 0; c < n_; ++c) rows_(r, c) = p.constraints(r, c);
      rows_lower_(r) = p.constraint_lower[r];
      rows_upper_(r) = alglib::fp_posinf;
    }
    alglib::minqpcreate(n_, state_);
    if (method == AlglibMethod::Bleic) {
      alglib::minqpsetalgobleic(state_, 0.0, 0.0, 1e-12, 0);
    } else {
      alglib::minqpsetalgodenseipm(state_, 1e-10);
    }
    alglib::minqpsetscale(state_, scale_);
  }

  // Returns false when ALGLIB reports a failure.
  bool solve() {
    alglib::minqpsetquadraticterm(state_, hessian_, false);
    alglib::minqpsetlinearterm(state_, linear_);
    alglib::minqpsetbc(state_, lower_, upper_);
    alglib::minqpsetlc2dense(state_, rows_, rows_lower_, rows_upper_);
    alglib::minqpoptimize(state_);
    alglib::minqpresults(state_, x_, report_);
    return report_.terminationtype > 0;
  }

  [[nodiscard]] double x(int i) const { return x_(i); }

 private:
  int n_;
  alglib::real_2d_array hessian_, rows_;
  alglib::real_1d_array linear_, lower_, upper_, scale_, rows_lower_, rows_upper_, x_;
  alglib::minqpstate state_;
  alglib::minqpreport report_;
};

struct Summary {
  double median_us = 0.0;
  double max_us = 0.0;
};
std::map<std::string, Summary>& summaries() {
  static std::map<std::string, Summary> table;
  return table;
}

// Keeps, per benchmark, the lowest median over repetitions (--benchmark_repetitions) and the
// highest worst case: the median least disturbed by other load on the machine, and every outlier.
void record(const std::string& key, PerCallTimer& timer, benchmark::State& state) {
  timer.publish(state);
  const Summary current{timer.median_ns() * 1e-3, timer.max_ns() * 1e-3};
  auto [it, inserted] = summaries().try_emplace(key, current);
  if (!inserted) {
    it->second.median_us = std::min(it->second.median_us, current.median_us);
    it->second.max_us = std::max(it->second.max_us, current.max_us);
  }
}

void bm_safeform(benchmark::State& state, const Shape& shape) {
  const std::vector<Problem> problems = pool(shape);
  qp::DenseQpSolver solver(static_cast<int>(problems[0].linear.size()),
                           static_cast<int>(problems[0].constraints.rows()));
  PerCallTimer timer;
  std::size_t next = 0;
  double active = 0.0;
  for (auto _ : state) {
    const Problem& p = problems[next++ % problems.size()];
    timer.time([&] { benchmark::DoNotOptimize(solver.solve(p.view())); });
    if (!solver.result().solved()) {
      state.SkipWithError("safeform failed to solve a benchmark problem");
      return;
    }
    active += static_cast<double>(solver.result().active_set.size());
  }
  state.counters["active"] = active / static_cast<double>(state.iterations());
  record(shape.name + "/safeform", timer, state);
}

void bm_alglib(benchmark::State& state, const Shape& shape, AlglibMethod method) {
  const std::vector<Problem> problems = pool(shape);
  std::vector<AlglibQp> solvers;
  for (const Problem& p : problems) solvers.emplace_back(p, method);
  // Before timing, compare answers on every problem. safeform's x is the reference; ALGLIB is
  // wrong or inaccurate where it differs, unless it found a feasible point with a lower objective,
  // which would mean safeform is wrong: that stops the benchmark.
  qp::DenseQpSolver reference(static_cast<int>(problems[0].linear.size()),
                              static_cast<int>(problems[0].constraints.rows()));
  double worst_difference = 0.0;
  int failures = 0;
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const Problem& p = problems[i];
    if (reference.solve(p.view()) != qp::QpStatus::Solved) {
      state.SkipWithError("safeform failed on a benchmark problem");
      return;
    }
    if (!solvers[i].solve()) {
      ++failures;
      continue;
    }
    const auto n = p.linear.size();
    Eigen::VectorXd x(n);
    for (Eigen::Index k = 0; k < n; ++k) x[k] = solvers[i].x(static_cast<int>(k));
    const Eigen::Map<const Eigen::VectorXd> ours(reference.result().x.data(), n);
    worst_difference = std::max(worst_difference, (x - ours).cwiseAbs().maxCoeff());
    const double violation = std::max({(p.constraint_lower - p.constraints * x).maxCoeff(),
                                       (p.lower - x).maxCoeff(), (x - p.upper).maxCoeff(), 0.0});
    const double objective = 0.5 * x.dot(p.hessian * x) + p.linear.dot(x);
    const double ours_objective = reference.result().objective;
    if (violation <= 1e-9 && objective < ours_objective - 1e-9 * (1.0 + std::abs(ours_objective))) {
      state.SkipWithError("ALGLIB found a better feasible point than safeform");
      return;
    }
  }
  state.counters["alglib_failures"] = failures;
  state.counters["max_abs_dx"] = worst_difference;
  PerCallTimer timer;
  std::size_t next = 0;
  for (auto _ : state) {
    AlglibQp& solver = solvers[next++ % solvers.size()];
    timer.time([&] { benchmark::DoNotOptimize(solver.solve()); });
  }
  record(shape.name + "/alglib_" + name(method), timer, state);
}

void print_ratio_table() {
  fmt::print(
      "\nPer-solve time, median (lowest over repetitions) / worst [us]\n"
      "(ratio = fastest ALGLIB median / safeform median)\n");
  fmt::print("{:<10} {:>22} {:>22} {:>22} {:>8}\n", "shape", "safeform", "ALGLIB BLEIC",
             "ALGLIB DENSE-IPM", "ratio");
  for (const Shape& shape : shapes()) {
    const auto& t = summaries();
    const auto get = [&](const std::string& suffix) {
      const auto it = t.find(shape.name + "/" + suffix);
      return it == t.end() ? Summary{} : it->second;
    };
    const Summary ours = get("safeform");
    const Summary bleic = get("alglib_bleic");
    const Summary ipm = get("alglib_dense_ipm");
    if (ours.median_us == 0.0) continue;
    double fastest = kInf;
    for (const Summary& s : {bleic, ipm}) {
      if (s.median_us > 0.0) fastest = std::min(fastest, s.median_us);
    }
    const auto cell = [](const Summary& s) {
      return s.median_us > 0.0 ? fmt::format("{:.3f} / {:.1f}", s.median_us, s.max_us)
                               : std::string("-");
    };
    fmt::print("{:<10} {:>22} {:>22} {:>22} {:>7.0f}x\n", shape.name, cell(ours), cell(bleic),
               cell(ipm), std::isfinite(fastest) ? fastest / ours.median_us : 0.0);
  }
}

}  // namespace
}  // namespace safeform::bench

int main(int argc, char** argv) {
  using safeform::bench::AlglibMethod;
  for (const safeform::bench::Shape& shape : safeform::bench::shapes()) {
    benchmark::RegisterBenchmark(("qp/" + shape.name + "/safeform").c_str(),
                                 safeform::bench::bm_safeform, shape);
    for (AlglibMethod method : {AlglibMethod::Bleic, AlglibMethod::DenseIpm}) {
      benchmark::RegisterBenchmark(
          ("qp/" + shape.name + "/alglib_" + safeform::bench::name(method)).c_str(),
          safeform::bench::bm_alglib, shape, method);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  safeform::bench::print_ratio_table();
  return 0;
}
