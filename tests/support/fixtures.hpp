#pragma once

#include <random>
#include <string>

#include "generated/baxter_model.hpp"
#include "kinematics/kinematics.hpp"
#include "model/model.hpp"
#include "robots/robot_types.hpp"

namespace cfk::test {

/// Arm `arm` of a generated robot type as a checked model; aborts the test binary when the
/// generated table is rejected (that is a bug, not an input error).
ArmModel arm_model(RobotType type, int arm);

/// The generated Baxter arm `arm` (0 left, 1 right).
ArmModel baxter_arm(int arm);

/// The project's URDF of a robot type (codegen/models/<type>.urdf; absolute path compiled in).
std::string urdf_path(RobotType type);
const char* baxter_urdf_path();

/// Uniform random joint vector within the model's limits.
JointVector random_within_limits(const ArmModel& model, std::mt19937_64& rng);

/// Largest absolute difference of two rotations' entries and the angle of R_a^T R_b (rad).
double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace cfk::test
