#pragma once

#include "ik/box_qp.hpp"
#include "ik/ik_problem.hpp"

namespace cfk {

/// The SQP half of the racing solver: Gauss-Newton steps on 0.5 |e(q)|^2 whose quadratic model
/// is minimised inside the joint limits by the project's box QP, with a backtracking line search.
/// Each step solves
///   minimise 0.5 dq^T (J^T J + mu I + rho I) dq - (J^T e + rho (q_seed - q))^T dq
///   subject to q_lower - q <= dq <= q_upper - q,
/// where rho = 0 except in Distance mode, in which it pulls the iterate toward the seed (the
/// objective of paper eq. 3) and halves every iteration so the pose still converges.
class SqpSolver {
 public:
  /// Backtracking steps per iteration: alpha = 1, 1/2, 1/4 (so at most 3 FK evaluations).
  static constexpr int kMaxLineSearch = 3;

  void start(const IkProblem& problem, const JointVector& q0) noexcept;
  /// Distance mode: pull toward `seed` with initial weight `weight` (0 turns it off).
  void set_seed_attraction(const JointVector& seed, double weight) noexcept;
  /// One iteration (one Jacobian, one box QP, up to kMaxLineSearch FK evaluations).
  /// True when the current iterate meets the tolerance.
  bool iterate(const IkProblem& problem, Random& rng) noexcept;
  void restart(const IkProblem& problem, Random& rng) noexcept;

  [[nodiscard]] const IkIterate& current() const noexcept { return iterates_[current_]; }

 private:
  static constexpr double kInitialMu = 1e-6;
  static constexpr double kMinMu = 1e-12;
  static constexpr double kMaxMu = 1e2;

  IkIterate iterates_[2];
  int current_ = 0;
  double mu_ = kInitialMu;
  JointVector seed_{JointVector::Zero()};
  double attraction_ = 0.0;
  double initial_attraction_ = 0.0;
  StallDetector stall_;
};

}  // namespace cfk
