#include "ik/sqp.hpp"

namespace cfk {

void SqpSolver::start(const IkProblem& problem, const JointVector& q0) noexcept {
  evaluate_iterate(problem, q0, iterates_[current_]);
  mu_ = kInitialMu;
  attraction_ = initial_attraction_;
  stall_.reset(iterates_[current_].squared_error);
}

void SqpSolver::set_seed_attraction(const JointVector& seed, double weight) noexcept {
  seed_ = seed;
  initial_attraction_ = weight;
  attraction_ = weight;
}

void SqpSolver::restart(const IkProblem& problem, Random& rng) noexcept {
  start(problem, random_configuration(problem.model, rng));
}

bool SqpSolver::iterate(const IkProblem& problem, Random& rng) noexcept {
  const IkIterate& current = iterates_[current_];
  if (current.max_component < problem.tolerance) return true;

  Jacobian6 J;
  tool_jacobian(current.data, J);
  QpMatrix H = J.transpose() * J;
  H.diagonal().array() += mu_ + attraction_;
  const QpVector g = -(J.transpose() * current.error) - attraction_ * (seed_ - current.q);
  const QpVector lower = problem.model.lower_rad - current.q;
  const QpVector upper = problem.model.upper_rad - current.q;
  QpVector dq;
  int qp_iterations = 0;
  const BoxQpStatus qp = solve_box_qp(H, g, lower, upper, dq, qp_iterations);

  // Backtracking on the step's own merit, |e|^2 + rho |q - q_seed|^2; the QP step keeps every
  // trial inside the limits.
  const double merit = current.squared_error + attraction_ * (current.q - seed_).squaredNorm();
  bool improved = false;
  if (qp != BoxQpStatus::kNotPositive) {
    double alpha = 1.0;
    IkIterate& trial = iterates_[1 - current_];
    for (int k = 0; k < kMaxLineSearch && !improved; ++k, alpha *= 0.5) {
      evaluate_iterate(problem, current.q + alpha * dq, trial);
      improved = trial.squared_error + attraction_ * (trial.q - seed_).squaredNorm() < merit;
    }
  }
  attraction_ *= 0.5;
  if (improved) {
    current_ = 1 - current_;
    mu_ = mu_ * 0.1 > kMinMu ? mu_ * 0.1 : kMinMu;
  } else {
    mu_ = mu_ * 100.0 < kMaxMu ? mu_ * 100.0 : kMaxMu;
  }
  const IkIterate& now = iterates_[current_];
  if (now.max_component < problem.tolerance) return true;
  if (stall_.stalled(now.squared_error) || mu_ >= kMaxMu) restart(problem, rng);
  return false;
}

}  // namespace cfk
