#include "ik/ik_problem.hpp"

namespace cfk {

JointVector clamp_to_limits(const ArmModel& model, const JointVector& q) noexcept {
  return q.cwiseMax(model.lower_rad).cwiseMin(model.upper_rad);
}

void evaluate_iterate(const IkProblem& problem, const JointVector& q, IkIterate& out) noexcept {
  out.q = clamp_to_limits(problem.model, q);
  forward_kinematics(problem.model, out.data, out.q);
  out.error = pose_error(problem.target, out.data.tool);
  out.squared_error = out.error.squaredNorm();
  out.max_component = pose_error_max_component(problem.target, out.error);
}

JointVector random_configuration(const ArmModel& model, Random& rng) noexcept {
  JointVector q;
  for (int i = 0; i < kNumJoints; ++i) q(i) = rng.uniform(model.lower_rad(i), model.upper_rad(i));
  return q;
}

}  // namespace cfk
