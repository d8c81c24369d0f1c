#include "ik/ik.hpp"

#include <cmath>

#include <Eigen/Cholesky>

#include "ik/dls.hpp"
#include "ik/sqp.hpp"

namespace cfk::ik {
namespace {

// Distance mode: the SQP's initial pull toward the seed (see SqpSolver).
constexpr double kSeedAttraction = 1e-2;

/// Higher is better for every mode's selection.
double score(Mode mode, const ArmModel& model, const JointVector& q, const JointVector& seed) {
  if (mode == Mode::kManipulability) return manipulability(model, q);
  return -(q - seed).squaredNorm();
}

}  // namespace

bool valid_target(const Target& t) noexcept {
  return t.position_m.allFinite() && t.orientation.coeffs().allFinite() &&
         std::abs(t.orientation.norm() - 1.0) <= kQuaternionTolerance;
}

double manipulability(const ArmModel& model, const JointVector& q) noexcept {
  ArmData data;
  forward_kinematics(model, data, q);
  Jacobian6 J;
  tool_jacobian(data, J);
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(J * J.transpose());
  double root_det = 1.0;  // sqrt(det(J J^T)) = product of the Cholesky diagonal
  for (int i = 0; i < 6; ++i) root_det *= llt.matrixLLT()(i, i);
  if (llt.info() != Eigen::Success) root_det = 0.0;
  double penalty = 1.0;
  for (int i = 0; i < kNumJoints; ++i) {
    const double range = model.upper_rad(i) - model.lower_rad(i);
    penalty *= (q(i) - model.lower_rad(i)) * (model.upper_rad(i) - q(i)) / (range * range);
  }
  const double factor = 1.0 - std::exp(-penalty);
  return (factor > 0.0 ? factor : 0.0) * root_det;
}

Result solve(const ArmModel& model, const Target& target, const JointVector& seed, const Options& options) noexcept {
  Result result;
  if (!valid_target(target) || !seed.allFinite() || !std::isfinite(options.tolerance) || !(options.tolerance > 0.0)) {
    result.q = seed.allFinite() ? clamp_to_limits(model, seed) : joint_midpoint(model);
    result.status = Status::kInvalidInput;
    return result;
  }
  const int budget = options.max_iterations < 2                  ? 2
                     : options.max_iterations > kMaxIkIterations ? kMaxIkIterations
                                                                 : options.max_iterations;
  const IkProblem problem{model, Pose{target.orientation.toRotationMatrix(), target.position_m}, options.tolerance};
  const JointVector start = clamp_to_limits(model, seed);

  Random dls_rng(options.random_seed);
  Random sqp_rng(options.random_seed ^ 0x5DEECE66Dull);
  DlsSolver dls;
  SqpSolver sqp;
  dls.start(problem, start);
  if (options.mode == Mode::kDistance) sqp.set_seed_attraction(start, kSeedAttraction);
  sqp.start(problem, start);

  result.q = dls.current().q;
  result.error = dls.current().max_component;
  double best_squared_error = dls.current().squared_error;
  double best_score = 0.0;

  for (int it = 0; it < budget; ++it) {
    const bool dls_turn = (it % 2) == 0;
    const bool converged = dls_turn ? dls.iterate(problem, dls_rng) : sqp.iterate(problem, sqp_rng);
    const IkIterate& now = dls_turn ? dls.current() : sqp.current();
    result.iterations = it + 1;

    if (converged) {
      const double s = score(options.mode, model, now.q, start);
      if (result.solutions == 0 || s > best_score) {
        best_score = s;
        result.q = now.q;
        result.error = now.max_component;
        result.solved_by = dls_turn ? Solver::kDls : Solver::kSqp;
      }
      ++result.solutions;
      result.status = Status::kSolved;
      if (options.mode == Mode::kSpeed) return result;
      // Keep looking from elsewhere for a better solution, as TRAC-IK does until its timeout.
      if (dls_turn) {
        dls.restart(problem, dls_rng);
      } else {
        sqp.restart(problem, sqp_rng);
      }
    } else if (result.solutions == 0 && now.squared_error < best_squared_error) {
      best_squared_error = now.squared_error;
      result.q = now.q;
      result.error = now.max_component;
    }
  }
  if (result.solutions == 0) result.status = Status::kNotConverged;
  return result;
}

}  // namespace cfk::ik
