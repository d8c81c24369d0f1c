#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "config.hpp"

namespace cfk::qp {

/// Variables of the planner's QP: the joint step (kNumJoints) and one slack that measures how far
/// the collision rows must give when they cannot all hold. A problem with fewer variables leaves
/// the rest at H = I, g = 0 and no bound or row: they solve to 0 and add nothing.
inline constexpr int kVariables = kNumJoints + 1;
/// General inequality rows (the ORCA half-spaces through the sphere Jacobians).
inline constexpr int kMaxRows = kMaxOrcaConstraints;
/// Every constraint the solver can see: the rows, then a lower and an upper bound per variable.
inline constexpr int kMaxConstraints = kMaxRows + 2 * kVariables;
/// Working-set changes (a constraint added or dropped) one solve may make. Each change costs one
/// scan of the constraints and one update of the factors, so the work of a solve is bounded by
/// kMaxIterations x (kMaxConstraints + kVariables) x kVariables operations.
inline constexpr int kMaxIterations = 8 * kVariables;

using Vector = Eigen::Matrix<double, kVariables, 1>;
using Matrix = Eigen::Matrix<double, kVariables, kVariables>;

/// minimise 0.5 x^T H x + g^T x  subject to  a_i . x >= b_i (i < rows),  lower <= x <= upper,
/// H symmetric positive definite. An infinite bound is no constraint.
struct Problem {
  /// Every row starts at zero (an Eigen vector's default constructor leaves its entries as the
  /// memory held them: a caller that filled only the joints' part of a row solved garbage).
  Problem() noexcept {
    for (Vector& row : a) row.setZero();
  }
  Matrix H = Matrix::Identity();
  Vector g = Vector::Zero();
  Vector lower = Vector::Constant(-1e300);
  Vector upper = Vector::Constant(1e300);
  int rows = 0;  ///< 0..kMaxRows
  std::array<Vector, kMaxRows> a;
  std::array<double, kMaxRows> b{};
  /// Warm start: constraints (row i, lower bound of variable j = kMaxRows + j, upper bound =
  /// kMaxRows + kVariables + j) that were active in the last solve. While any of them is
  /// violated, the solver adds those first; the answer is the same optimum, reached in fewer
  /// working-set changes when the active set has not changed.
  std::array<bool, kMaxConstraints> preferred{};
};

enum class Status : std::uint8_t {
  kOptimal,       ///< KKT conditions hold (within kFeasibilityTolerance)
  kIterationCap,  ///< kMaxIterations used: x is the last iterate, dual feasible, possibly violating rows
  kInfeasible,    ///< the constraints admit no x; x is the last iterate
  kNotConvex,     ///< H is not positive definite; x = 0
  kBadProblem,    ///< rows out of range, a non-finite entry, or lower > upper; x = 0
};

/// A row or bound counts as violated when it misses by more than this, measured as a distance in
/// x (the residual over the row's norm).
inline constexpr double kFeasibilityTolerance = 1e-11;

struct Solution {
  Vector x = Vector::Zero();
  double objective = 0.0;
  Status status = Status::kBadProblem;
  int iterations = 0;  ///< working-set changes made
  int active = 0;      ///< constraints in the final working set
  /// The Lagrange multiplier of every constraint (indices as in Problem::preferred); zero for the
  /// inactive ones: H x + g = sum_i multiplier_i * normal_i at the optimum, every multiplier >= 0.
  std::array<double, kMaxConstraints> multiplier{};
  /// Which constraints are in the final working set (the next solve's warm start).
  std::array<bool, kMaxConstraints> in_working_set{};
};

/// Goldfarb & Idnani's dual active-set method (Math. Programming 27, 1983): start from the
/// unconstrained minimum, add the most violated constraint, take the primal-dual step that
/// satisfies it (dropping a working constraint whose multiplier would turn negative), until
/// nothing is violated. The factors are kept as J = L^-T Q (H = L L^T) and the upper triangular
/// R of the working set's normals, updated by Givens rotations. Fixed sizes, no heap; the same
/// bits on every target (no libm beyond sqrt).
[[nodiscard]] Solution solve(const Problem& problem) noexcept;

/// The normal and offset of constraint `index` (Problem::preferred's numbering): normal . x >= offset.
/// False for an index beyond the problem (a row past `rows`, or an infinite bound).
[[nodiscard]] bool constraint(const Problem& problem, int index, Vector& normal, double& offset) noexcept;

}  // namespace cfk::qp
