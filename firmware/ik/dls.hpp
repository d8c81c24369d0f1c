#pragma once

#include "ik/ik_problem.hpp"

namespace cfk {

/// Damped-least-squares (Levenberg-Marquardt) IK with joint-limit clamping and random restarts:
/// the Newton-like half of the racing solver (TRAC-IK's KDL-RR, made robust near singularities).
///   dq = J^T (J J^T + lambda^2 I)^-1 e,   q <- clamp(q + dq)
/// A step that lowers |e| is taken and lambda^2 shrinks; one that does not is refused and
/// lambda^2 grows, so the damping rises by itself where J loses rank.
class DlsSolver {
 public:
  /// Starts from q0 (one FK evaluation).
  void start(const IkProblem& problem, const JointVector& q0) noexcept;
  /// One iteration (one FK evaluation). True when the current iterate meets the tolerance.
  bool iterate(const IkProblem& problem, Random& rng) noexcept;
  /// Jumps to a random configuration (one FK evaluation).
  void restart(const IkProblem& problem, Random& rng) noexcept;

  [[nodiscard]] const IkIterate& current() const noexcept { return iterates_[current_]; }
  [[nodiscard]] const Jacobian6& jacobian() noexcept;

 private:
  static constexpr double kInitialDamping2 = 1e-3;
  static constexpr double kMinDamping2 = 1e-12;
  static constexpr double kMaxDamping2 = 1e3;

  IkIterate iterates_[2];  // the current iterate and the trial; a taken step flips `current_`
  int current_ = 0;
  Jacobian6 J_;
  bool jacobian_valid_ = false;
  double damping2_ = kInitialDamping2;
  StallDetector stall_;
};

}  // namespace cfk
