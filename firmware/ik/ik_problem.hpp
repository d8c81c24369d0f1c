#pragma once

#include "ik/pose_error.hpp"
#include "kinematics/kinematics.hpp"
#include "math/random.hpp"
#include "model/model.hpp"

namespace cfk {

/// What both IK solvers work on: the arm, the target tool pose (base frame) and the stopping
/// tolerance on each of x, y, z, roll, pitch, yaw (m, rad).
struct IkProblem {
  const ArmModel& model;
  Pose target;
  double tolerance;
};

/// One evaluated iterate: joints, their FK, the pose error and its two measures.
struct IkIterate {
  JointVector q;
  ArmData data;
  Twist error;
  double squared_error;  ///< |error|^2, the merit both solvers decrease
  double max_component;  ///< TRAC-IK's measure, compared with the tolerance
};

/// Evaluates q (clamped to the joint limits first) into `out`.
void evaluate_iterate(const IkProblem& problem, const JointVector& q, IkIterate& out) noexcept;

/// q clamped to the model's joint limits.
[[nodiscard]] JointVector clamp_to_limits(const ArmModel& model, const JointVector& q) noexcept;

/// Uniform random joints within the limits (the restarts of both solvers).
[[nodiscard]] JointVector random_configuration(const ArmModel& model, Random& rng) noexcept;

/// Per-iteration stall detector shared by both solvers: a restart is due when the error has not
/// halved within kStallWindow iterations.
class StallDetector {
 public:
  static constexpr int kStallWindow = 8;
  void reset(double squared_error) noexcept {
    reference_ = squared_error;
    count_ = 0;
  }
  /// Records an iteration's error; true when a restart is due.
  [[nodiscard]] bool stalled(double squared_error) noexcept {
    if (squared_error < 0.25 * reference_) {
      reset(squared_error);
      return false;
    }
    return ++count_ >= kStallWindow;
  }

 private:
  double reference_ = 0.0;
  int count_ = 0;
};

}  // namespace cfk
