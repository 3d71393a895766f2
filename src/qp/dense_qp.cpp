#include "safeform/qp/dense_qp.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "safeform/core/error.hpp"

namespace safeform::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Constraints are encoded as one int: rows [0, m), lower bounds [m, m + n), upper [m + n, m + 2n).
struct Encoding {
  int n;
  int m;
  [[nodiscard]] int encode(const QpConstraint& c) const {
    switch (c.kind) {
      case QpConstraint::Kind::Row: return c.index;
      case QpConstraint::Kind::Lower: return m + c.index;
      case QpConstraint::Kind::Upper: return m + n + c.index;
    }
    return -1;
  }
  [[nodiscard]] QpConstraint decode(int id) const {
    if (id < m) return {QpConstraint::Kind::Row, id};
    if (id < m + n) return {QpConstraint::Kind::Lower, id - m};
    return {QpConstraint::Kind::Upper, id - m - n};
  }
};

// One solve of the Goldfarb–Idnani method over the solver's buffers. J and R are column-major with
// leading dimension n; the active set holds q ≤ n linearly independent constraints and satisfies
// Jᵀ N = [R; 0] where N holds the active normals as columns.
class GoldfarbIdnani {
 public:
  GoldfarbIdnani(const QpProblemView& p, const QpSettings& settings, QpResult& result,
                 std::vector<double>& j, std::vector<double>& r, std::vector<double>& d,
                 std::vector<double>& z, std::vector<double>& step, std::vector<double>& u,
                 std::vector<double>& work, std::vector<int>& active, std::vector<double>& row_norm)
      : p_(p),
        settings_(settings),
        result_(result),
        n_(static_cast<int>(p.linear.size())),
        m_(static_cast<int>(p.constraints.rows())),
        has_bounds_(p.lower.size() != 0),
        code_{n_, m_},
        j_(j.data()),
        r_(r.data()),
        d_(d.data()),
        z_(z.data()),
        step_(step.data()),
        u_(u.data()),
        work_(work.data()),
        active_(active.data()),
        row_norm_(row_norm.data()),
        x_(result.x.data()) {}

  QpStatus solve(std::span<const QpConstraint> warm_start) {
    if (!inputs_finite()) return QpStatus::InvalidInput;
    if (!factorize_hessian()) return QpStatus::InvalidInput;
    if (!prepare_constraints()) return QpStatus::Infeasible;
    set_unconstrained_minimiser();
    if (!warm_start.empty()) apply_warm_start(warm_start);
    const int limit = iteration_limit();
    int iterations = 0;
    while (true) {
      const int p = most_violated();
      if (p < 0) break;
      // Raise the multiplier of p from zero until p is satisfied, dropping blocking constraints.
      double u_new = 0.0;
      while (true) {
        if (++iterations > limit) {
          result_.iterations = limit;
          return QpStatus::MaxIterations;
        }
        compute_directions(p);
        double t_partial = kInf;
        int blocking = -1;
        for (int k = 0; k < q_; ++k) {
          if (step_[k] > 0.0 && u_[k] / step_[k] < t_partial) {
            t_partial = u_[k] / step_[k];
            blocking = k;
          }
        }
        const double d_norm2 = squared_norm(d_, 0, n_);
        const double d2_norm2 = squared_norm(d_, q_, n_);
        const double dependence = settings_.dependence_tolerance;
        const bool dependent = d2_norm2 <= dependence * dependence * d_norm2;
        if (dependent && blocking < 0) return QpStatus::Infeasible;
        const double t_full = dependent ? kInf : -slack(p) / d2_norm2;
        const double t = std::min(t_partial, t_full);
        for (int k = 0; k < q_; ++k) u_[k] -= t * step_[k];
        u_new += t;
        if (!dependent) {
          for (int i = 0; i < n_; ++i) x_[i] += t * z_[i];
        }
        if (t == t_full) {
          add_active(p, u_new);
          break;
        }
        drop_active(blocking);
      }
    }
    result_.iterations = iterations;
    finish();
    return QpStatus::Solved;
  }

 private:
  double& J(int row, int col) { return j_[row + col * n_]; }
  double& R(int row, int col) { return r_[row + col * n_]; }

  static double squared_norm(const double* v, int begin, int end) {
    double sum = 0.0;
    for (int i = begin; i < end; ++i) sum += v[i] * v[i];
    return sum;
  }

  bool inputs_finite() const {
    const auto no_nan = [](const auto& v) { return !v.hasNaN(); };
    return p_.hessian.allFinite() && p_.linear.allFinite() && p_.constraints.allFinite() &&
           no_nan(p_.constraint_lower) && no_nan(p_.lower) && no_nan(p_.upper);
  }

  // H = L Lᵀ, then J = L⁻ᵀ (upper triangular). False when H is not symmetric positive definite.
  bool factorize_hessian() {
    const double scale = p_.hessian.cwiseAbs().maxCoeff();
    for (int c = 0; c < n_; ++c) {
      for (int r = c + 1; r < n_; ++r) {
        if (std::abs(p_.hessian(r, c) - p_.hessian(c, r)) > settings_.symmetry_tolerance * scale) {
          return false;
        }
      }
    }
    // Cholesky into work buffer R (lower triangle), column by column.
    for (int c = 0; c < n_; ++c) {
      double diagonal = p_.hessian(c, c);
      for (int k = 0; k < c; ++k) diagonal -= R(c, k) * R(c, k);
      if (!(diagonal > 0.0)) return false;
      const double pivot = std::sqrt(diagonal);
      R(c, c) = pivot;
      for (int r = c + 1; r < n_; ++r) {
        double value = p_.hessian(r, c);
        for (int k = 0; k < c; ++k) value -= R(r, k) * R(c, k);
        R(r, c) = value / pivot;
      }
    }
    // Solve Lᵀ J = I column by column (J upper triangular).
    for (int c = 0; c < n_; ++c) {
      for (int r = n_ - 1; r >= 0; --r) {
        if (r > c) {
          J(r, c) = 0.0;
          continue;
        }
        double value = r == c ? 1.0 : 0.0;
        for (int k = r + 1; k <= c; ++k) value -= R(k, r) * J(k, c);
        J(r, c) = value / R(r, r);
      }
    }
    return true;
  }

  // Row norms (0 marks a row that can never be active) and trivially infeasible data.
  bool prepare_constraints() {
    const double tol = settings_.feasibility_tolerance;
    for (int i = 0; i < m_; ++i) {
      const double b = p_.constraint_lower[i];
      const double norm = p_.constraints.row(i).norm();
      if (b == kInf) return false;
      if (norm == 0.0 && b > tol) return false;  // 0 ≥ b > 0
      row_norm_[i] = (norm == 0.0 || b == -kInf) ? 0.0 : norm;
    }
    if (has_bounds_) {
      for (int k = 0; k < n_; ++k) {
        if (p_.lower[k] > p_.upper[k] || p_.lower[k] == kInf || p_.upper[k] == -kInf) return false;
      }
    }
    return true;
  }

  // x = −H⁻¹ f = −J Jᵀ f with an empty active set.
  void set_unconstrained_minimiser() {
    q_ = 0;
    transpose_j_times_f(work_);
    for (int i = 0; i < n_; ++i) {
      double value = 0.0;
      for (int k = i; k < n_; ++k) value += J(i, k) * work_[k];  // J is still triangular
      x_[i] = -value;
    }
  }

  void transpose_j_times_f(double* out) {
    for (int k = 0; k < n_; ++k) {
      double value = 0.0;
      for (int i = 0; i < n_; ++i) value += J(i, k) * p_.linear[i];
      out[k] = value;
    }
  }

  [[nodiscard]] bool exists(int id) const {
    if (id < m_) return row_norm_[id] > 0.0;
    if (!has_bounds_) return false;
    if (id < m_ + n_) return p_.lower[id - m_] > -kInf;
    return p_.upper[id - m_ - n_] < kInf;
  }

  [[nodiscard]] double rhs(int id) const {
    if (id < m_) return p_.constraint_lower[id];
    if (id < m_ + n_) return p_.lower[id - m_];
    return -p_.upper[id - m_ - n_];
  }

  [[nodiscard]] double normal_norm(int id) const { return id < m_ ? row_norm_[id] : 1.0; }

  // s = nᵀx − b: negative when violated.
  [[nodiscard]] double slack(int id) const {
    if (id < m_) {
      double value = 0.0;
      for (int i = 0; i < n_; ++i) value += p_.constraints(id, i) * x_[i];
      return value - p_.constraint_lower[id];
    }
    if (id < m_ + n_) return x_[id - m_] - p_.lower[id - m_];
    return p_.upper[id - m_ - n_] - x_[id - m_ - n_];
  }

  [[nodiscard]] bool is_active(int id) const {
    return std::find(active_, active_ + q_, id) != active_ + q_;
  }

  [[nodiscard]] double x_scale() const {
    double scale = 0.0;
    for (int i = 0; i < n_; ++i) scale = std::max(scale, std::abs(x_[i]));
    return scale;
  }

  [[nodiscard]] double tolerance(int id, double scale) const {
    return settings_.feasibility_tolerance * (1.0 + std::abs(rhs(id)) + normal_norm(id) * scale);
  }

  // The inactive constraint with the largest violation measured as a distance, or −1.
  [[nodiscard]] int most_violated() const {
    const double scale = x_scale();
    int worst = -1;
    double worst_distance = 0.0;
    const int count = m_ + (has_bounds_ ? 2 * n_ : 0);
    for (int id = 0; id < count; ++id) {
      if (!exists(id)) continue;
      const double s = slack(id);
      if (s >= -tolerance(id, scale) || is_active(id)) continue;
      const double distance = -s / normal_norm(id);
      if (distance > worst_distance) {
        worst_distance = distance;
        worst = id;
      }
    }
    return worst;
  }

  // d = Jᵀ n_p, z = J₂ d₂ (primal step direction), step = R⁻¹ d₁ (change of active multipliers).
  void compute_directions(int id) {
    if (id < m_) {
      for (int k = 0; k < n_; ++k) {
        double value = 0.0;
        for (int i = 0; i < n_; ++i) value += J(i, k) * p_.constraints(id, i);
        d_[k] = value;
      }
    } else {
      const bool lower = id < m_ + n_;
      const int var = lower ? id - m_ : id - m_ - n_;
      for (int k = 0; k < n_; ++k) d_[k] = lower ? J(var, k) : -J(var, k);
    }
    for (int i = 0; i < n_; ++i) {
      double value = 0.0;
      for (int k = q_; k < n_; ++k) value += J(i, k) * d_[k];
      z_[i] = value;
    }
    back_substitute(d_, step_);
  }

  // Solves R out = in over the first q entries (R upper triangular).
  void back_substitute(const double* in, double* out) {
    for (int i = q_ - 1; i >= 0; --i) {
      double value = in[i];
      for (int k = i + 1; k < q_; ++k) value -= R(i, k) * out[k];
      out[i] = value / R(i, i);
    }
  }

  // Rotates columns a and b of J by the Givens rotation (c, s).
  void rotate_j_columns(int a, int b, double c, double s) {
    for (int i = 0; i < n_; ++i) {
      const double ja = J(i, a);
      const double jb = J(i, b);
      J(i, a) = c * ja + s * jb;
      J(i, b) = -s * ja + c * jb;
    }
  }

  // Appends constraint id, whose d = Jᵀ n is in d_, with multiplier u.
  void add_active(int id, double u) {
    for (int k = n_ - 1; k > q_; --k) {
      if (d_[k] == 0.0) continue;
      const double h = std::hypot(d_[k - 1], d_[k]);
      const double c = d_[k - 1] / h;
      const double s = d_[k] / h;
      d_[k - 1] = h;
      d_[k] = 0.0;
      rotate_j_columns(k - 1, k, c, s);
    }
    for (int i = 0; i <= q_; ++i) R(i, q_) = d_[i];
    active_[q_] = id;
    u_[q_] = u;
    ++q_;
  }

  // Removes the active constraint at position l and restores R to upper-triangular form.
  void drop_active(int l) {
    for (int k = l; k + 1 < q_; ++k) {
      active_[k] = active_[k + 1];
      u_[k] = u_[k + 1];
      for (int i = 0; i <= k + 1; ++i) R(i, k) = R(i, k + 1);
    }
    --q_;
    for (int k = l; k < q_; ++k) {
      const double a = R(k, k);
      const double b = R(k + 1, k);
      if (b == 0.0) continue;
      const double h = std::hypot(a, b);
      const double c = a / h;
      const double s = b / h;
      for (int col = k; col < q_; ++col) {
        const double top = R(k, col);
        const double bottom = R(k + 1, col);
        R(k, col) = c * top + s * bottom;
        R(k + 1, col) = -s * top + c * bottom;
      }
      R(k + 1, k) = 0.0;
      rotate_j_columns(k, k + 1, c, s);
    }
  }

  // Makes the guessed constraints active as equalities, drops those with a negative multiplier,
  // and moves x to the minimiser on the remaining set: the dual method's invariant then holds.
  void apply_warm_start(std::span<const QpConstraint> warm_start) {
    for (const QpConstraint& c : warm_start) {
      if (q_ == n_) break;
      const int bound = c.kind == QpConstraint::Kind::Row ? m_ : n_;
      if (c.index < 0 || c.index >= bound) continue;
      const int id = code_.encode(c);
      if (!exists(id) || is_active(id)) continue;
      compute_directions(id);
      const double d2 = squared_norm(d_, q_, n_);
      const double dependence = settings_.dependence_tolerance;
      if (d2 <= dependence * dependence * squared_norm(d_, 0, n_)) continue;
      add_active(id, 0.0);
    }
    // With y = R⁻ᵀ b_W and c = Jᵀ f: u = R⁻¹ (y + c₁) and x = J₁ y − J₂ c₂.
    double* y = step_;
    double* c = z_;
    while (true) {
      for (int i = 0; i < q_; ++i) {
        double value = rhs(active_[i]);
        for (int k = 0; k < i; ++k) value -= R(k, i) * y[k];
        y[i] = value / R(i, i);
      }
      transpose_j_times_f(c);
      for (int i = 0; i < q_; ++i) work_[i] = y[i] + c[i];
      back_substitute(work_, u_);
      int most_negative = -1;
      for (int k = 0; k < q_; ++k) {
        if (u_[k] < 0.0 && (most_negative < 0 || u_[k] < u_[most_negative])) most_negative = k;
      }
      if (most_negative < 0) break;
      drop_active(most_negative);
    }
    for (int i = 0; i < n_; ++i) {
      double value = 0.0;
      for (int k = 0; k < q_; ++k) value += J(i, k) * y[k];
      for (int k = q_; k < n_; ++k) value -= J(i, k) * c[k];
      x_[i] = value;
    }
  }

  [[nodiscard]] int iteration_limit() const {
    if (settings_.max_iterations > 0) return settings_.max_iterations;
    int bounds = 0;
    for (int id = m_; id < m_ + (has_bounds_ ? 2 * n_ : 0); ++id) bounds += exists(id) ? 1 : 0;
    return 5 * (n_ + m_ + bounds) + 20;
  }

  // Multipliers, active set, objective and the KKT residual of the solution.
  void finish() {
    std::fill(result_.row_multipliers.begin(), result_.row_multipliers.end(), 0.0);
    std::fill(result_.bound_multipliers.begin(), result_.bound_multipliers.end(), 0.0);
    result_.active_set.clear();
    // Stationarity residual g = Hx + f − Σ u_k n_k, built in work_.
    for (int i = 0; i < n_; ++i) {
      double value = p_.linear[i];
      for (int k = 0; k < n_; ++k) value += p_.hessian(i, k) * x_[k];
      work_[i] = value;
    }
    result_.objective = 0.0;
    for (int i = 0; i < n_; ++i) result_.objective += x_[i] * (0.5 * (work_[i] + p_.linear[i]));
    double residual = 0.0;
    for (int k = 0; k < q_; ++k) {
      const int id = active_[k];
      const double u = u_[k];
      result_.active_set.push_back(code_.decode(id));
      residual = std::max({residual, -u, std::abs(u * slack(id))});
      if (id < m_) {
        result_.row_multipliers[id] = u;
        for (int i = 0; i < n_; ++i) work_[i] -= u * p_.constraints(id, i);
      } else if (id < m_ + n_) {
        result_.bound_multipliers[id - m_] += u;
        work_[id - m_] -= u;
      } else {
        result_.bound_multipliers[id - m_ - n_] -= u;
        work_[id - m_ - n_] += u;
      }
    }
    for (int i = 0; i < n_; ++i) residual = std::max(residual, std::abs(work_[i]));
    const int count = m_ + (has_bounds_ ? 2 * n_ : 0);
    for (int id = 0; id < count; ++id) {
      if (exists(id)) residual = std::max(residual, -slack(id));
    }
    result_.kkt_residual = residual;
  }

  const QpProblemView& p_;
  const QpSettings& settings_;
  QpResult& result_;
  int n_;
  int m_;
  bool has_bounds_;
  Encoding code_;
  double* j_;
  double* r_;
  double* d_;
  double* z_;
  double* step_;
  double* u_;
  double* work_;
  int* active_;
  double* row_norm_;
  double* x_;
  int q_ = 0;
};

}  // namespace

std::string_view to_string(QpStatus status) {
  switch (status) {
    case QpStatus::NotRun: return "not_run";
    case QpStatus::Solved: return "solved";
    case QpStatus::Infeasible: return "infeasible";
    case QpStatus::MaxIterations: return "max_iterations";
    case QpStatus::InvalidInput: return "invalid_input";
  }
  return "unknown";
}

DenseQpSolver::DenseQpSolver(int max_variables, int max_rows, QpSettings settings)
    : max_variables_(max_variables), max_rows_(max_rows), settings_(settings) {
  if (max_variables < 1) throw Error("DenseQpSolver: max_variables must be >= 1");
  if (max_rows < 0) throw Error("DenseQpSolver: max_rows must be >= 0");
  if (settings.max_iterations < 0) throw Error("QpSettings.max_iterations must be >= 0");
  if (!(settings.feasibility_tolerance > 0.0)) {
    throw Error("QpSettings.feasibility_tolerance must be > 0");
  }
  if (!(settings.dependence_tolerance > 0.0 && settings.dependence_tolerance < 1.0)) {
    throw Error("QpSettings.dependence_tolerance must be in (0, 1)");
  }
  if (!(settings.symmetry_tolerance >= 0.0)) {
    throw Error("QpSettings.symmetry_tolerance must be >= 0");
  }
  const auto n = static_cast<std::size_t>(max_variables);
  const auto m = static_cast<std::size_t>(max_rows);
  j_.resize(n * n);
  r_.resize(n * n);
  for (auto* v : {&d_, &z_, &step_, &u_, &work_}) v->resize(n);
  active_.resize(n);
  row_norm_.resize(m);
  result_.x.reserve(n);
  result_.bound_multipliers.reserve(n);
  result_.row_multipliers.reserve(m);
  result_.active_set.reserve(n);
}

QpStatus DenseQpSolver::solve(const QpProblemView& problem) {
  return run(problem, {});
}

QpStatus DenseQpSolver::solve(const QpProblemView& problem,
                              std::span<const QpConstraint> warm_start) {
  return run(problem, warm_start);
}

QpStatus DenseQpSolver::run(const QpProblemView& problem,
                            std::span<const QpConstraint> warm_start) {
  const auto n = problem.linear.size();
  const auto m = problem.constraints.rows();
  if (n < 1 || n > max_variables_ || m > max_rows_) {
    throw Error(
        fmt::format("DenseQpSolver: problem with n = {}, m = {} exceeds the workspace "
                    "(n in [1, {}], m <= {})",
                    n, m, max_variables_, max_rows_));
  }
  const bool bounds_ok = (problem.lower.size() == 0 && problem.upper.size() == 0) ||
                         (problem.lower.size() == n && problem.upper.size() == n);
  if (problem.hessian.rows() != n || problem.hessian.cols() != n ||
      (m > 0 && problem.constraints.cols() != n) || problem.constraint_lower.size() != m ||
      !bounds_ok) {
    throw Error(fmt::format(
        "DenseQpSolver: inconsistent dimensions: H is {}x{}, f has {}, A is {}x{}, b has {}, "
        "lo has {}, hi has {} (bounds must both be empty or both have n entries)",
        problem.hessian.rows(), problem.hessian.cols(), n, m, problem.constraints.cols(),
        problem.constraint_lower.size(), problem.lower.size(), problem.upper.size()));
  }
  result_.x.assign(static_cast<std::size_t>(n), 0.0);
  result_.bound_multipliers.assign(static_cast<std::size_t>(n), 0.0);
  result_.row_multipliers.assign(static_cast<std::size_t>(m), 0.0);
  result_.active_set.clear();
  result_.iterations = 0;
  result_.objective = 0.0;
  result_.kkt_residual = std::numeric_limits<double>::infinity();
  GoldfarbIdnani method(problem, settings_, result_, j_, r_, d_, z_, step_, u_, work_, active_,
                        row_norm_);
  result_.status = method.solve(warm_start);
  return result_.status;
}

}  // namespace safeform::qp
