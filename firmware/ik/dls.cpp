#include "ik/dls.hpp"

#include <Eigen/Cholesky>

namespace cfk {

void DlsSolver::start(const IkProblem& problem, const JointVector& q0) noexcept {
  evaluate_iterate(problem, q0, iterates_[current_]);
  jacobian_valid_ = false;
  damping2_ = kInitialDamping2;
  stall_.reset(iterates_[current_].squared_error);
}

void DlsSolver::restart(const IkProblem& problem, Random& rng) noexcept {
  start(problem, random_configuration(problem.model, rng));
}

const Jacobian6& DlsSolver::jacobian() noexcept {
  if (!jacobian_valid_) {
    tool_jacobian(iterates_[current_].data, J_);
    jacobian_valid_ = true;
  }
  return J_;
}

bool DlsSolver::iterate(const IkProblem& problem, Random& rng) noexcept {
  const IkIterate& current = iterates_[current_];
  if (current.max_component < problem.tolerance) return true;
  const Jacobian6& J = jacobian();
  Eigen::Matrix<double, 6, 6> A = J * J.transpose();
  A.diagonal().array() += damping2_;
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(A);
  const JointVector dq = J.transpose() * llt.solve(current.error);

  IkIterate& trial = iterates_[1 - current_];
  evaluate_iterate(problem, current.q + dq, trial);
  if (trial.squared_error < current.squared_error) {
    current_ = 1 - current_;
    jacobian_valid_ = false;
    damping2_ = damping2_ * 0.25 > kMinDamping2 ? damping2_ * 0.25 : kMinDamping2;
  } else {
    damping2_ = damping2_ * 8.0 < kMaxDamping2 ? damping2_ * 8.0 : kMaxDamping2;
  }
  const IkIterate& now = iterates_[current_];
  if (now.max_component < problem.tolerance) return true;
  if (stall_.stalled(now.squared_error) || damping2_ >= kMaxDamping2) restart(problem, rng);
  return false;
}

}  // namespace cfk
