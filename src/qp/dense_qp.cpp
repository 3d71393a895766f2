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

// Sum of a_ij·0 over rows of N entries: NaN exactly when an entry is NaN or ±inf.
template <int N>
double row_wise_poison(const double* __restrict a, Eigen::Index stride, int m) {
  double poison = 0.0;
  for (int row = 0; row < m; ++row) {
    for (int col = 0; col < N; ++col) poison += a[row * stride + col] * 0.0;
  }
  return poison;
}

// One solve of the Goldfarb–Idnani method over the solver's buffers. J and R are column-major with
// leading dimension n; the active set holds q ≤ n linearly independent constraints and satisfies
// Jᵀ N = [R; 0] where N holds the active normals as columns.
class GoldfarbIdnani {
 public:
  GoldfarbIdnani(const QpProblemView& p, const QpSettings& settings, QpResult& result,
                 std::vector<double>& j, std::vector<double>& r, std::vector<double>& d,
                 std::vector<double>& z, std::vector<double>& step, std::vector<double>& u,
                 std::vector<double>& work, std::vector<int>& active,
                 std::vector<std::uint8_t>& active_flag, std::vector<double>& row_norm1,
                 std::vector<double>& row_norm2, std::vector<double>& columns,
                 std::vector<double>& violation)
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
        active_flag_(active_flag.data()),
        row_norm1_(row_norm1.data()),
        row_norm2_(row_norm2.data()),
        columns_(columns.data()),
        violation_(violation.data()),
        x_(result.x.data()) {}

  QpStatus solve(std::span<const QpConstraint> warm_start) {
    if (!hessian_and_bounds_valid()) return QpStatus::InvalidInput;
    if (!factorize_hessian()) return QpStatus::InvalidInput;
    if (const QpStatus rows = prepare_rows(); rows != QpStatus::Solved) return rows;
    if (bounds_infeasible()) return QpStatus::Infeasible;
    std::fill_n(active_flag_, m_ + 2 * n_, std::uint8_t{0});
    set_unconstrained_minimiser();
    if (!warm_start.empty()) apply_warm_start(warm_start);
    const int limit = settings_.max_iterations > 0
                          ? settings_.max_iterations
                          : 5 * (n_ + m_ + (has_bounds_ ? 2 * n_ : 0)) + 20;
    int iterations = 0;
    while (true) {
      const Scan scan = scan_constraints();
      if (scan.outcome != QpStatus::Solved) return scan.outcome;
      if (scan.most_violated < 0) {
        result_.iterations = iterations;
        finish(scan.max_violation);
        return QpStatus::Solved;
      }
      const int p = scan.most_violated;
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
        const bool dependent = is_dependent();
        if (dependent && blocking < 0) return QpStatus::Infeasible;
        const double t_full = dependent ? kInf : -slack(p) / squared_norm(d_, q_, n_);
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
  }

 private:
  double& j_at(int row, int col) { return j_[row + static_cast<std::ptrdiff_t>(col) * n_]; }
  double& r_at(int row, int col) { return r_[row + static_cast<std::ptrdiff_t>(col) * n_]; }

  static double squared_norm(const double* v, int begin, int end) {
    double sum = 0.0;
    for (int i = begin; i < end; ++i) sum += v[i] * v[i];
    return sum;
  }

  // The new normal, whose d = Jᵀn is in d_, lies (numerically) in the span of the active normals.
  [[nodiscard]] bool is_dependent() const {
    const double tol = settings_.dependence_tolerance;
    return squared_norm(d_, q_, n_) <= tol * tol * squared_norm(d_, 0, n_);
  }

  // Finite H and f, and bounds without NaN. A and b are checked by copy_rows().
  [[nodiscard]] bool hessian_and_bounds_valid() const {
    return p_.hessian.allFinite() && p_.linear.allFinite() && !p_.lower.hasNaN() &&
           !p_.upper.hasNaN();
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
    // Cholesky into the R buffer (lower triangle), column by column.
    for (int c = 0; c < n_; ++c) {
      double diagonal = p_.hessian(c, c);
      for (int k = 0; k < c; ++k) diagonal -= r_at(c, k) * r_at(c, k);
      if (!(diagonal > 0.0)) return false;
      const double pivot = std::sqrt(diagonal);
      r_at(c, c) = pivot;
      for (int r = c + 1; r < n_; ++r) {
        double value = p_.hessian(r, c);
        for (int k = 0; k < c; ++k) value -= r_at(r, k) * r_at(c, k);
        r_at(r, c) = value / pivot;
      }
    }
    // Solve Lᵀ J = I column by column (J upper triangular).
    for (int c = 0; c < n_; ++c) {
      for (int r = n_ - 1; r >= 0; --r) {
        if (r > c) {
          j_at(r, c) = 0.0;
          continue;
        }
        double value = r == c ? 1.0 : 0.0;
        for (int k = r + 1; k <= c; ++k) value -= r_at(k, r) * j_at(k, c);
        j_at(r, c) = value / r_at(r, r);
      }
    }
    return true;
  }

  // Bounds that no point satisfies: crossed, or at the wrong infinity.
  [[nodiscard]] bool bounds_infeasible() const {
    if (!has_bounds_) return false;
    return (p_.lower.array() > p_.upper.array()).any() || (p_.lower.array() == kInf).any() ||
           (p_.upper.array() == -kInf).any();
  }

  // x = −H⁻¹ f = −J Jᵀ f with an empty active set.
  void set_unconstrained_minimiser() {
    q_ = 0;
    transpose_j_times_f(work_);
    for (int i = 0; i < n_; ++i) {
      double value = 0.0;
      for (int k = i; k < n_; ++k) value += j_at(i, k) * work_[k];  // J is still triangular
      x_[i] = -value;
    }
  }

  void transpose_j_times_f(double* out) {
    for (int k = 0; k < n_; ++k) {
      double value = 0.0;
      for (int i = 0; i < n_; ++i) value += j_at(i, k) * p_.linear[i];
      out[k] = value;
    }
  }

  // Per-solve row data: for more than 4 unknowns a column-major copy of A for the scans (up to 4,
  // scans read A row by row with the row length fixed at compile time), and row norms marked as
  // not yet
  // computed (the scans compute them for violated rows only). Also checks A and b: a non-finite
  // entry of A or a NaN in b is InvalidInput, b = +inf is Infeasible; Solved means the rows are
  // usable.
  [[nodiscard]] QpStatus prepare_rows() {
    // poison becomes NaN if an entry of A or b is NaN or ±inf (b = −inf aside).
    const double* a = p_.constraints.data();
    const Eigen::Index stride = p_.constraints.outerStride();
    double poison = 0.0;
    switch (n_) {
      case 1: poison = row_wise_poison<1>(a, stride, m_); break;
      case 2: poison = row_wise_poison<2>(a, stride, m_); break;
      case 3: poison = row_wise_poison<3>(a, stride, m_); break;
      case 4: poison = row_wise_poison<4>(a, stride, m_); break;
      default:
        for (int row = 0; row < m_; ++row) {
          for (int col = 0; col < n_; ++col) {
            const double value = p_.constraints(row, col);
            columns_[static_cast<std::ptrdiff_t>(col) * m_ + row] = value;
            poison += value * 0.0;
          }
        }
    }
    const double* __restrict b = p_.constraint_lower.data();
    double infinite_rhs = 0.0;  // rows with b = +inf
    for (int row = 0; row < m_; ++row) {
      poison += b[row] == -kInf ? 0.0 : b[row] * 0.0;
      infinite_rhs += b[row] == kInf ? 1.0 : 0.0;
      row_norm2_[row] = -1.0;
    }
    if (infinite_rhs > 0.0) return QpStatus::Infeasible;
    return std::isnan(poison) ? QpStatus::InvalidInput : QpStatus::Solved;
  }

  // ‖a_i‖₂², computed on first use in a solve together with ‖a_i‖₁.
  double row_norm2(int row) {
    if (row_norm2_[row] < 0.0) {
      double norm1 = 0.0;
      double norm2 = 0.0;
      for (int col = 0; col < n_; ++col) {
        const double value = p_.constraints(row, col);
        norm1 += std::abs(value);
        norm2 += value * value;
      }
      row_norm1_[row] = norm1;
      row_norm2_[row] = norm2;
    }
    return row_norm2_[row];
  }

  // A constraint that can be active: a row with a non-zero normal and b > −inf, or a finite bound.
  [[nodiscard]] bool exists(int id) {
    if (id < m_) return p_.constraint_lower[id] > -kInf && row_norm2(id) > 0.0;
    if (!has_bounds_) return false;
    if (id < m_ + n_) return p_.lower[id - m_] > -kInf;
    return p_.upper[id - m_ - n_] < kInf;
  }

  [[nodiscard]] double rhs(int id) const {
    if (id < m_) return p_.constraint_lower[id];
    if (id < m_ + n_) return p_.lower[id - m_];
    return -p_.upper[id - m_ - n_];
  }

  [[nodiscard]] double row_times_x(int row) const {
    double value = 0.0;
    for (int i = 0; i < n_; ++i) value += p_.constraints(row, i) * x_[i];
    return value;
  }

  // s = nᵀx − b: negative when violated.
  [[nodiscard]] double slack(int id) const {
    if (id < m_) return row_times_x(id) - p_.constraint_lower[id];
    if (id < m_ + n_) return x_[id - m_] - p_.lower[id - m_];
    return p_.upper[id - m_ - n_] - x_[id - m_ - n_];
  }

  struct Scan {
    QpStatus outcome = QpStatus::Solved;  // InvalidInput or Infeasible stop the solve
    int most_violated = -1;               // inactive constraint farthest from feasibility, or −1
    double max_violation = 0.0;           // worst b − nᵀx over all constraints
  };

  // The constraint a scan selects: largest violation² / ‖n‖², compared by cross-multiplying.
  struct Best {
    double violation2 = 0.0;
    double norm2 = 1.0;
    void offer(int id, double violation2_new, double norm2_new, Scan& scan) {
      if (violation2_new * norm2 > violation2 * norm2_new) {
        violation2 = violation2_new;
        norm2 = norm2_new;
        scan.most_violated = id;
      }
    }
  };

  // One pass over every constraint at the current x: the worst violation, and the inactive
  // violated constraint farthest from its half-space.
  [[nodiscard]] Scan scan_constraints() {
    Scan scan;
    Best best;
    double scale = 0.0;  // ‖x‖∞
    for (int i = 0; i < n_; ++i) scale = std::max(scale, std::abs(x_[i]));
    switch (n_) {
      case 1: scan_rows<1>(scale, best, scan); break;
      case 2: scan_rows<2>(scale, best, scan); break;
      case 3: scan_rows<3>(scale, best, scan); break;
      case 4: scan_rows<4>(scale, best, scan); break;
      default: scan_rows<0>(scale, best, scan);
    }
    if (scan.outcome != QpStatus::Solved || !has_bounds_) return scan;
    const double tol = settings_.feasibility_tolerance;
    const auto consider = [&](int id, double violation, double bound) {
      scan.max_violation = std::max(scan.max_violation, violation);
      if (violation > tol * (1.0 + std::abs(bound) + scale) && active_flag_[id] == 0) {
        best.offer(id, violation * violation, 1.0, scan);
      }
    };
    for (int k = 0; k < n_; ++k) {
      if (x_[k] < p_.lower[k]) consider(m_ + k, p_.lower[k] - x_[k], p_.lower[k]);
      if (x_[k] > p_.upper[k]) consider(m_ + n_ + k, x_[k] - p_.upper[k], p_.upper[k]);
    }
    return scan;
  }

  // The rows' part of a scan. N > 0: rows of N entries, evaluated straight from A; N = 0: any n,
  // b − A x first computed over the column-major copy of A (vectorises over rows).
  template <int N>
  void scan_rows(double scale, Best& best, Scan& scan) {
    const double* __restrict b = p_.constraint_lower.data();
    const double* __restrict a = p_.constraints.data();
    const Eigen::Index stride = p_.constraints.outerStride();
    double* __restrict violations = violation_;
    if constexpr (N == 0) {
      for (int row = 0; row < m_; ++row) violations[row] = b[row];
      for (int col = 0; col < n_; ++col) {
        const double x_col = x_[col];
        const double* __restrict column = columns_ + static_cast<std::ptrdiff_t>(col) * m_;
        for (int row = 0; row < m_; ++row) violations[row] -= column[row] * x_col;
      }
    }
    const double tol = settings_.feasibility_tolerance;
    for (int row = 0; row < m_; ++row) {
      double violation = 0.0;
      if constexpr (N == 0) {
        violation = violations[row];
      } else {
        violation = b[row];
        for (int col = 0; col < N; ++col) violation -= a[row * stride + col] * x_[col];
      }
      if (!(violation > 0.0)) continue;  // satisfied, or disabled by b = −inf
      const double norm2 = row_norm2(row);
      if (norm2 == 0.0) {  // 0 ≥ b with b > 0
        if (b[row] > tol) {
          scan.outcome = QpStatus::Infeasible;
          return;
        }
        continue;
      }
      scan.max_violation = std::max(scan.max_violation, violation);
      if (violation > tol * (1.0 + std::abs(b[row]) + row_norm1_[row] * scale) &&
          active_flag_[row] == 0) {
        best.offer(row, violation * violation, norm2, scan);
      }
    }
  }

  // d = Jᵀ n_p, z = J₂ d₂ (primal step direction), step = R⁻¹ d₁ (change of active multipliers).
  void compute_directions(int id) {
    if (id < m_) {
      for (int k = 0; k < n_; ++k) {
        double value = 0.0;
        for (int i = 0; i < n_; ++i) value += j_at(i, k) * p_.constraints(id, i);
        d_[k] = value;
      }
    } else {
      const bool lower = id < m_ + n_;
      const int var = lower ? id - m_ : id - m_ - n_;
      for (int k = 0; k < n_; ++k) d_[k] = lower ? j_at(var, k) : -j_at(var, k);
    }
    for (int i = 0; i < n_; ++i) {
      double value = 0.0;
      for (int k = q_; k < n_; ++k) value += j_at(i, k) * d_[k];
      z_[i] = value;
    }
    back_substitute(d_, step_);
  }

  // Solves R out = in over the first q entries (R upper triangular).
  void back_substitute(const double* in, double* out) {
    for (int i = q_ - 1; i >= 0; --i) {
      double value = in[i];
      for (int k = i + 1; k < q_; ++k) value -= r_at(i, k) * out[k];
      out[i] = value / r_at(i, i);
    }
  }

  // Rotates columns a and b of J by the Givens rotation (c, s).
  void rotate_j_columns(int a, int b, double c, double s) {
    for (int i = 0; i < n_; ++i) {
      const double ja = j_at(i, a);
      const double jb = j_at(i, b);
      j_at(i, a) = c * ja + s * jb;
      j_at(i, b) = -s * ja + c * jb;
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
    for (int i = 0; i <= q_; ++i) r_at(i, q_) = d_[i];
    active_[q_] = id;
    active_flag_[id] = 1;
    u_[q_] = u;
    ++q_;
  }

  // Removes the active constraint at position l and restores R to upper-triangular form.
  void drop_active(int l) {
    active_flag_[active_[l]] = 0;
    for (int k = l; k + 1 < q_; ++k) {
      active_[k] = active_[k + 1];
      u_[k] = u_[k + 1];
      for (int i = 0; i <= k + 1; ++i) r_at(i, k) = r_at(i, k + 1);
    }
    --q_;
    for (int k = l; k < q_; ++k) {
      const double a = r_at(k, k);
      const double b = r_at(k + 1, k);
      if (b == 0.0) continue;
      const double h = std::hypot(a, b);
      const double c = a / h;
      const double s = b / h;
      for (int col = k; col < q_; ++col) {
        const double top = r_at(k, col);
        const double bottom = r_at(k + 1, col);
        r_at(k, col) = c * top + s * bottom;
        r_at(k + 1, col) = -s * top + c * bottom;
      }
      r_at(k + 1, k) = 0.0;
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
      if (!exists(id) || active_flag_[id] != 0) continue;
      compute_directions(id);
      if (!is_dependent()) add_active(id, 0.0);
    }
    // With y = R⁻ᵀ b_W and c = Jᵀ f: u = R⁻¹ (y + c₁) and x = J₁ y − J₂ c₂.
    double* y = step_;
    double* c = z_;
    while (true) {
      for (int i = 0; i < q_; ++i) {
        double value = rhs(active_[i]);
        for (int k = 0; k < i; ++k) value -= r_at(k, i) * y[k];
        y[i] = value / r_at(i, i);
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
      for (int k = 0; k < q_; ++k) value += j_at(i, k) * y[k];
      for (int k = q_; k < n_; ++k) value -= j_at(i, k) * c[k];
      x_[i] = value;
    }
  }

  // Multipliers, active set, objective and the KKT residual of the solution; the primal residual
  // comes from the final constraint scan.
  void finish(double max_violation) {
    // run() has zeroed the multipliers and cleared the active set.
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
    result_.kkt_residual = std::max(residual, max_violation);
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
  std::uint8_t* active_flag_;
  double* row_norm1_;
  double* row_norm2_;
  double* columns_;
  double* violation_;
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
  active_flag_.resize(m + 2 * n);
  for (auto* v : {&row_norm1_, &row_norm2_, &violation_}) v->resize(m);
  columns_.resize(m * n);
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
                        active_flag_, row_norm1_, row_norm2_, columns_, violation_);
  result_.status = method.solve(warm_start);
  return result_.status;
}

}  // namespace safeform::qp
