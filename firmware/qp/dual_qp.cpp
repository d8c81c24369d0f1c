#include "qp/dual_qp.hpp"

#include <cmath>

#include <Eigen/Cholesky>

namespace cfk::qp {
namespace {

constexpr double kInfinity = 1e300;
/// A bound at or beyond this magnitude is no bound.
constexpr double kNoBound = 1e299;
/// The entering constraint's normal counts as lying in the span of the working set's (no primal step) when the
/// part of J^T n outside the working set is below this fraction of the whole.
constexpr double kDependent = 1e-10;
/// A violated constraint whose normal depends on the working set's, with no working constraint to
/// give way, proves infeasibility, unless it misses by less than this distance: then rounding in a
/// degenerate vertex (more constraints through one point than variables) is the likelier cause, and
/// the constraint is set aside for this solve.
constexpr double kDegenerate = 1e-10;

struct Constraint {
  Vector normal;
  double offset;
};

/// The working set: normals' factorisation J^T N = [R; 0], the constraints' indices and their
/// multipliers u (all >= 0: the iterate stays dual feasible).
struct WorkingSet {
  Matrix J;
  Matrix R = Matrix::Zero();
  std::array<int, kVariables> index{};
  std::array<double, kVariables> u{};
  int size = 0;
};

/// A plane rotation (c, s) with c a + s b = h >= 0 and -s a + c b = 0.
void givens(double a, double b, double& c, double& s, double& h) noexcept {
  h = std::sqrt(a * a + b * b);
  if (h == 0.0) {
    c = 1.0;
    s = 0.0;
    return;
  }
  c = a / h;
  s = b / h;
}

/// Columns k and k + 1 of J rotated by (c, s): J <- J G.
void rotate_columns(Matrix& J, int k, double c, double s) noexcept {
  for (int i = 0; i < kVariables; ++i) {
    const double x = J(i, k), y = J(i, k + 1);
    J(i, k) = c * x + s * y;
    J(i, k + 1) = -s * x + c * y;
  }
}

/// Adds the constraint with d = J^T normal to the working set: rotations zero d below the
/// working set's size, and d's head becomes R's next column.
void add(WorkingSet& w, Vector d, int constraint_index, double u) noexcept {
  for (int j = kVariables - 1; j > w.size; --j) {
    double c, s, h;
    givens(d(j - 1), d(j), c, s, h);
    d(j - 1) = h;
    d(j) = 0.0;
    rotate_columns(w.J, j - 1, c, s);
  }
  for (int i = 0; i <= w.size; ++i) w.R(i, w.size) = d(i);
  w.index[static_cast<unsigned>(w.size)] = constraint_index;
  w.u[static_cast<unsigned>(w.size)] = u;
  ++w.size;
}

/// Drops working constraint `l`: R loses its column, rotations restore the triangle.
void drop(WorkingSet& w, int l) noexcept {
  for (int k = l; k + 1 < w.size; ++k) {
    for (int i = 0; i < kVariables; ++i) w.R(i, k) = w.R(i, k + 1);
    w.index[static_cast<unsigned>(k)] = w.index[static_cast<unsigned>(k + 1)];
    w.u[static_cast<unsigned>(k)] = w.u[static_cast<unsigned>(k + 1)];
  }
  --w.size;
  for (int i = 0; i < kVariables; ++i) w.R(i, w.size) = 0.0;
  // Columns l .. size-1 are now upper Hessenberg: one rotation per column zeroes R(k + 1, k).
  for (int k = l; k < w.size; ++k) {
    double c, s, h;
    givens(w.R(k, k), w.R(k + 1, k), c, s, h);
    for (int col = k; col < w.size; ++col) {
      const double x = w.R(k, col), y = w.R(k + 1, col);
      w.R(k, col) = c * x + s * y;
      w.R(k + 1, col) = -s * x + c * y;
    }
    w.R(k + 1, k) = 0.0;
    rotate_columns(w.J, k, c, s);
  }
}

bool finite(const Problem& p) noexcept {
  if (!p.H.allFinite() || !p.g.allFinite()) return false;
  for (int j = 0; j < kVariables; ++j) {
    if (std::isnan(p.lower(j)) || std::isnan(p.upper(j)) || p.lower(j) > p.upper(j)) return false;
  }
  for (int i = 0; i < p.rows; ++i) {
    if (!p.a[static_cast<unsigned>(i)].allFinite() || !std::isfinite(p.b[static_cast<unsigned>(i)])) return false;
  }
  return true;
}

}  // namespace

bool constraint(const Problem& p, int index, Vector& normal, double& offset) noexcept {
  if (index < 0 || index >= kMaxConstraints) return false;
  if (index < kMaxRows) {
    if (index >= p.rows) return false;
    normal = p.a[static_cast<unsigned>(index)];
    offset = p.b[static_cast<unsigned>(index)];
    return true;
  }
  const int j = (index - kMaxRows) % kVariables;
  const bool is_lower = index - kMaxRows < kVariables;
  const double bound = is_lower ? p.lower(j) : p.upper(j);
  if (!(std::abs(bound) < kNoBound)) return false;
  normal.setZero();
  normal(j) = is_lower ? 1.0 : -1.0;
  offset = is_lower ? bound : -bound;
  return true;
}

namespace {

/// The solver's state (Goldfarb and Idnani's dual method): the constraints once, with their norms
/// (violations are compared as distances in x), which are in the working set or set aside, the
/// working set's factorisation and the iterate.
struct ActiveSet {
  std::array<Constraint, kMaxConstraints> cons;
  std::array<double, kMaxConstraints> norm{};
  std::array<bool, kMaxConstraints> present{};
  std::array<bool, kMaxConstraints> working{};
  std::array<bool, kMaxConstraints> set_aside{};
  WorkingSet w;
  Vector x;
};

/// Every present constraint with its norm; a zero row reads 0 >= b: always true for b <= 0 (left
/// out), never for b > 0 (false: infeasible).
bool load_constraints(const Problem& p, ActiveSet& a) noexcept {
  for (int i = 0; i < kMaxConstraints; ++i) {
    const auto ui = static_cast<unsigned>(i);
    a.present[ui] = constraint(p, i, a.cons[ui].normal, a.cons[ui].offset);
    a.norm[ui] = a.present[ui] ? a.cons[ui].normal.norm() : 0.0;
    if (a.present[ui] && a.norm[ui] == 0.0) {
      if (a.cons[ui].offset > 0.0) return false;
      a.present[ui] = false;
    }
  }
  return true;
}

/// J = L^-T for H = L L^T, so that J J^T = H^-1 (L^-1 by forward substitution, column by column:
/// Eigen's matrix-valued triangular solve would bring its blocking allocator along). False when H
/// is not positive definite.
bool inverse_factor(const Matrix& H, Matrix& J) noexcept {
  const Eigen::LLT<Matrix> llt(H);
  if (llt.info() != Eigen::Success) return false;
  const Matrix& L = llt.matrixLLT();  // lower triangle
  for (int i = 0; i < kVariables; ++i) {
    if (!(L(i, i) > 0.0)) return false;
  }
  Matrix L_inv = Matrix::Zero();
  for (int j = 0; j < kVariables; ++j) {
    L_inv(j, j) = 1.0 / L(j, j);
    for (int i = j + 1; i < kVariables; ++i) {
      double sum = 0.0;
      for (int k = j; k < i; ++k) sum += L(i, k) * L_inv(k, j);
      L_inv(i, j) = -sum / L(i, i);
    }
  }
  J = L_inv.transpose();
  return true;
}

/// The constraint to add: the most violated, the preferred ones first while any of them is
/// violated (`warm` ends when none is); -1 when none is violated (x is optimal).
int entering(const Problem& p, const ActiveSet& a, bool& warm) noexcept {
  int add_index = -1;
  double worst = -kFeasibilityTolerance;
  for (int pass = warm ? 0 : 1; pass < 2 && add_index < 0; ++pass) {
    for (int i = 0; i < kMaxConstraints; ++i) {
      const auto ui = static_cast<unsigned>(i);
      if (!a.present[ui] || a.working[ui] || a.set_aside[ui] || (pass == 0 && !p.preferred[ui])) continue;
      const double s = (a.cons[ui].normal.dot(a.x) - a.cons[ui].offset) / a.norm[ui];
      if (s < worst) {
        worst = s;
        add_index = i;
      }
    }
    if (pass == 0 && add_index < 0) warm = false;
  }
  return add_index;
}

/// r = R^-1 d_head: how the working multipliers change per unit of the entering one's.
std::array<double, kVariables> multiplier_change(const WorkingSet& w, const Vector& d) noexcept {
  std::array<double, kVariables> r{};
  for (int k = w.size - 1; k >= 0; --k) {
    double v = d(k);
    for (int col = k + 1; col < w.size; ++col) v -= w.R(k, col) * r[static_cast<unsigned>(col)];
    r[static_cast<unsigned>(k)] = v / w.R(k, k);
  }
  return r;
}

/// Brings constraint `index` into the working set: full steps along z = J2 J2^T n (the primal
/// direction that keeps the working constraints; z . n = |J2^T n|^2) when they satisfy it,
/// partial steps that drop the first working constraint whose multiplier reaches zero otherwise.
/// A dependent normal with nothing to give way is set aside when it misses by rounding only.
/// False when it proves the problem infeasible; stops at the iteration cap.
bool enter(ActiveSet& a, int index, int& iterations) noexcept {
  WorkingSet& w = a.w;
  const auto up = static_cast<unsigned>(index);
  const Vector& n_p = a.cons[up].normal;
  double u_p = 0.0;
  while (!a.set_aside[up] && iterations < kMaxIterations) {
    const double s_p = n_p.dot(a.x) - a.cons[up].offset;
    const Vector d = w.J.transpose().lazyProduct(n_p);
    Vector z = Vector::Zero();
    double zn = 0.0;
    for (int k = w.size; k < kVariables; ++k) {
      z += d(k) * w.J.col(k);
      zn += d(k) * d(k);
    }
    const std::array<double, kVariables> r = multiplier_change(w, d);
    // Partial step: the first working multiplier to reach zero.
    double t1 = kInfinity;
    int l = -1;
    for (int k = 0; k < w.size; ++k) {
      const double rk = r[static_cast<unsigned>(k)];
      if (rk > 0.0) {
        const double ratio = w.u[static_cast<unsigned>(k)] / rk;
        if (ratio < t1) {
          t1 = ratio;
          l = k;
        }
      }
    }
    // Full step: the one that satisfies the entering constraint (s_p < 0 but for rounding).
    const bool primal = zn > kDependent * kDependent * d.squaredNorm();
    const double t2 = primal ? (s_p < 0.0 ? -s_p / zn : 0.0) : kInfinity;
    const double t = t1 < t2 ? t1 : t2;
    if (!(t < kInfinity)) {
      if (-s_p <= kDegenerate * a.norm[up] && u_p == 0.0) {
        a.set_aside[up] = true;
        return true;
      }
      return false;
    }
    for (int k = 0; k < w.size; ++k) w.u[static_cast<unsigned>(k)] -= t * r[static_cast<unsigned>(k)];
    u_p += t;
    if (primal) a.x += t * z;
    ++iterations;
    if (primal && t2 <= t1) {
      add(w, d, index, u_p);
      a.working[up] = true;
      return true;
    }
    // The working constraint l leaves (its multiplier is zero); then the step is taken again.
    a.working[static_cast<unsigned>(w.index[static_cast<unsigned>(l)])] = false;
    drop(w, l);
  }
  return true;
}

}  // namespace

Solution solve(const Problem& p) noexcept {
  Solution out;
  if (p.rows < 0 || p.rows > kMaxRows || !finite(p)) return out;
  ActiveSet a;
  if (!load_constraints(p, a)) {
    out.status = Status::kInfeasible;
    return out;
  }
  if (!inverse_factor(p.H, a.w.J)) {
    out.status = Status::kNotConvex;
    return out;
  }
  // The unconstrained minimum. Every product here is a lazyProduct (coefficient by coefficient):
  // Eigen's general matrix-vector kernel keeps a heap fallback for its scratch buffer, which an
  // unoptimised or sanitised build does not prove dead (embedded.firmware_links_no_allocator).
  a.x = -a.w.J.lazyProduct(a.w.J.transpose().lazyProduct(p.g));

  Status status = Status::kIterationCap;
  int iterations = 0;
  bool warm = true;
  while (iterations < kMaxIterations) {
    const int add_index = entering(p, a, warm);
    if (add_index < 0) {
      status = Status::kOptimal;
      break;
    }
    if (!enter(a, add_index, iterations)) {
      status = Status::kInfeasible;
      break;
    }
  }

  out.x = a.x;
  out.objective = 0.5 * a.x.dot(p.H.lazyProduct(a.x)) + p.g.dot(a.x);
  out.status = status;
  out.iterations = iterations;
  out.active = a.w.size;
  for (int k = 0; k < a.w.size; ++k) {
    const auto i = static_cast<unsigned>(a.w.index[static_cast<unsigned>(k)]);
    out.multiplier[i] = a.w.u[static_cast<unsigned>(k)];
    out.in_working_set[i] = true;
  }
  return out;
}

}  // namespace cfk::qp
