#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "config.hpp"

namespace cfk {

using QpMatrix = Eigen::Matrix<double, kNumJoints, kNumJoints>;
using QpVector = Eigen::Matrix<double, kNumJoints, 1>;

/// Working-set changes one box QP may make before it gives up: each variable can enter and
/// leave the active set about twice.
inline constexpr int kMaxBoxQpIterations = 4 * kNumJoints;

enum class BoxQpStatus : std::uint8_t {
  kOptimal,       ///< KKT conditions hold
  kIterationCap,  ///< kMaxBoxQpIterations used; x is feasible and no worse than x = 0
  kNotPositive,   ///< the reduced Hessian was not positive definite; x = 0
};

/// Primal active-set solver of
///   minimise 0.5 x^T H x + g^T x   subject to  lower <= x <= upper,
/// for symmetric positive definite H and lower <= 0 <= upper (x = 0 is feasible), as each SQP
/// step of the IK needs. Each working-set iteration solves the equality-constrained problem on
/// the free variables (the fixed ones held at their bounds) with a 7x7 Cholesky factorisation.
/// `iterations` receives the working-set iterations used.
[[nodiscard]] BoxQpStatus solve_box_qp(const QpMatrix& H, const QpVector& g, const QpVector& lower,
                                       const QpVector& upper, QpVector& x, int& iterations) noexcept;

}  // namespace cfk
