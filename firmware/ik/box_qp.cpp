#include "ik/box_qp.hpp"

#include <Eigen/Cholesky>

namespace cfk {
namespace {

enum class Bound : std::uint8_t { kFree, kLower, kUpper };

/// The equality-constrained subproblem's optimum: the free rows of H x = -g, the fixed variables
/// at their bounds. False when its matrix is not positive definite.
bool subproblem_optimum(const QpMatrix& H, const QpVector& g, const QpVector& lower, const QpVector& upper,
                        const Bound (&bound)[kNumJoints], QpVector& target) noexcept {
  QpMatrix M = H;
  QpVector rhs = -g;
  QpVector fixed = QpVector::Zero();
  for (int i = 0; i < kNumJoints; ++i) {
    if (bound[i] == Bound::kLower) fixed(i) = lower(i);
    if (bound[i] == Bound::kUpper) fixed(i) = upper(i);
  }
  for (int i = 0; i < kNumJoints; ++i) {
    if (bound[i] == Bound::kFree) continue;
    rhs -= H.col(i) * fixed(i);
    M.row(i).setZero();
    M.col(i).setZero();
    M(i, i) = 1.0;
  }
  for (int i = 0; i < kNumJoints; ++i) {
    if (bound[i] != Bound::kFree) rhs(i) = fixed(i);
  }
  const Eigen::LLT<QpMatrix> llt(M);
  if (llt.info() != Eigen::Success) return false;
  target = llt.solve(rhs);
  return true;
}

/// The fixed variable whose multiplier has the wrong sign, the most negative one (-1: none, x is
/// optimal).
int to_release(const QpMatrix& H, const QpVector& g, const QpVector& x, const Bound (&bound)[kNumJoints]) noexcept {
  const QpVector gradient = H * x + g;
  int release = -1;
  double most_negative = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    const double multiplier = bound[i] == Bound::kLower ? gradient(i) : bound[i] == Bound::kUpper ? -gradient(i) : 0.0;
    if (multiplier < most_negative) {
      most_negative = multiplier;
      release = i;
    }
  }
  return release;
}

}  // namespace

BoxQpStatus solve_box_qp(const QpMatrix& H, const QpVector& g, const QpVector& lower, const QpVector& upper,
                         QpVector& x, int& iterations) noexcept {
  Bound bound[kNumJoints];
  for (auto& b : bound) b = Bound::kFree;
  x.setZero();
  iterations = 0;

  for (; iterations < kMaxBoxQpIterations; ++iterations) {
    QpVector target;
    if (!subproblem_optimum(H, g, lower, upper, bound, target)) {
      x.setZero();
      return BoxQpStatus::kNotPositive;
    }
    // Walk from x toward the subproblem's optimum until the first free variable hits a bound.
    const QpVector step = target - x;
    double alpha = 1.0;
    int blocking = -1;
    Bound blocking_bound = Bound::kFree;
    for (int i = 0; i < kNumJoints; ++i) {
      if (bound[i] != Bound::kFree) continue;
      if (step(i) < 0.0 && x(i) + step(i) < lower(i)) {
        const double a = (lower(i) - x(i)) / step(i);
        if (a < alpha) {
          alpha = a;
          blocking = i;
          blocking_bound = Bound::kLower;
        }
      } else if (step(i) > 0.0 && x(i) + step(i) > upper(i)) {
        const double a = (upper(i) - x(i)) / step(i);
        if (a < alpha) {
          alpha = a;
          blocking = i;
          blocking_bound = Bound::kUpper;
        }
      }
    }
    x += alpha * step;
    if (blocking >= 0) {
      bound[blocking] = blocking_bound;
      x(blocking) = blocking_bound == Bound::kLower ? lower(blocking) : upper(blocking);
      continue;
    }
    // At the subproblem's optimum: release a fixed variable whose multiplier has the wrong sign,
    // or x is optimal.
    const int release = to_release(H, g, x, bound);
    if (release < 0) {
      ++iterations;
      return BoxQpStatus::kOptimal;
    }
    bound[release] = Bound::kFree;
  }
  return BoxQpStatus::kIterationCap;
}

}  // namespace cfk
