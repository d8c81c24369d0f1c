#pragma once

#include "control/controller.hpp"
#include "kinematics/kinematics.hpp"

/// Shared pieces of the control-cycle tests: Baxter's neutral pose, a target from joints, one
/// Baxter at the origin with a given planner.

namespace cfk::test {

inline constexpr double kPeriod_s = 0.01;

inline JointVector neutral() {
  JointVector q;
  q << 0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0;
  return q;
}

/// The tool pose of `model` at joints q, as a target.
inline ik::Target target_of(const ArmModel& model, const JointVector& q) {
  ArmData data;
  forward_kinematics(model, data, q);
  return ik::Target{data.tool.p, Eigen::Quaterniond(data.tool.R).normalized()};
}

inline control::Setup one_baxter(control::Planner planner,
                                 control::SphereModel spheres = control::SphereModel::kTight) {
  control::Setup s;
  s.num_robots = 1;
  s.robot_base[0] = Pose{};
  s.parameters.planner = planner;
  s.parameters.spheres = spheres;
  s.parameters.period_s = kPeriod_s;
  return s;
}

}  // namespace cfk::test
