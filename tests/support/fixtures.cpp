#include "support/fixtures.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace cfk::test {

ArmModel arm_model(RobotType type, int arm) {
  const RobotTable& robot = *robot_model(type).robot;
  ArmModel model;
  if (arm < 0 || arm >= robot.num_arms ||
      make_arm_model(robot.arms[static_cast<unsigned>(arm)], model) != ModelStatus::kOk) {
    std::fprintf(stderr, "generated %s arm %d missing or rejected by make_arm_model\n", robot.name, arm);
    std::abort();
  }
  return model;
}

ArmModel baxter_arm(int arm) { return arm_model(RobotType::kBaxter, arm); }

std::string urdf_path(RobotType type) {
  return std::string(CFK_SOURCE_DIR "/codegen/models/") + to_string(type) + ".urdf";
}

const char* baxter_urdf_path() { return CFK_SOURCE_DIR "/codegen/models/baxter.urdf"; }

JointVector random_within_limits(const ArmModel& model, std::mt19937_64& rng) {
  JointVector q;
  for (int i = 0; i < kNumJoints; ++i) {
    std::uniform_real_distribution<double> u(model.lower_rad(i), model.upper_rad(i));
    q(i) = u(rng);
  }
  return q;
}

double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d d = a.transpose() * b;
  // atan2 of |axis*sin| and cos stays accurate near zero, unlike acos of the trace.
  const Eigen::Vector3d s(d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1));
  return std::atan2(0.5 * s.norm(), 0.5 * (d.trace() - 1.0));
}

}  // namespace cfk::test
