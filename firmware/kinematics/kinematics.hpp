#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "model/model.hpp"

namespace cfk {

/// The 6x7 geometric Jacobian: rows 0..2 linear velocity (m/s per rad/s), rows 3..5 angular
/// velocity (rad/s per rad/s), both in the robot base frame.
using Jacobian6 = Eigen::Matrix<double, 6, kNumJoints>;
/// The 3x7 Jacobian of a point's velocity in the base frame.
using Jacobian3 = Eigen::Matrix<double, 3, kNumJoints>;

/// Workspace of one arm's kinematics, filled by forward_kinematics().
struct ArmData {
  std::array<Pose, kNumJoints> body;             ///< body k (joint k's child link) in base
  std::array<Eigen::Vector3d, kNumJoints> axis;  ///< joint k's unit axis in base
  Pose tool;                                     ///< tool frame in base
};

enum class KinematicsStatus : std::uint8_t { kOk, kBadBodyIndex };

/// Forward kinematics of every body frame and the tool frame for joint angles q (rad).
/// No limits are checked: q is what it is.
void forward_kinematics(const ArmModel& model, ArmData& data, const JointVector& q) noexcept;

/// Geometric Jacobian of the tool-frame origin. Requires forward_kinematics() on `data`.
void tool_jacobian(const ArmData& data, Jacobian6& J) noexcept;

/// The velocity of every body of an arm moving at joint velocities qd: each body's angular velocity
/// and the linear velocity of its frame origin (the joint's axis point), both in the base frame,
/// propagated from the base in one pass. A point fixed to body k then moves at
/// origin[k] + angular[k] x (p - body[k].p), which equals J_p qd at a fraction of its cost.
struct ArmVelocity {
  std::array<Eigen::Vector3d, kNumJoints> origin;   ///< m/s
  std::array<Eigen::Vector3d, kNumJoints> angular;  ///< rad/s
};

/// Requires forward_kinematics() on `data`.
void body_velocities(const ArmData& data, const JointVector& qd, ArmVelocity& velocity) noexcept;

/// The velocity of the point `point_base` (base frame) fixed to body `body` (0..6).
[[nodiscard]] inline Eigen::Vector3d point_velocity(const ArmData& data, const ArmVelocity& velocity, int body,
                                                    const Eigen::Vector3d& point_base) noexcept {
  const auto ub = static_cast<unsigned>(body);
  return velocity.origin[ub] + velocity.angular[ub].cross(point_base - data.body[ub].p);
}

/// Position Jacobian of the point `point_body` (m, expressed in body `body`'s frame) that moves
/// with body `body` (0..6); columns of joints beyond `body` are zero. Requires forward_kinematics().
[[nodiscard]] KinematicsStatus point_jacobian(const ArmData& data, int body, const Eigen::Vector3d& point_body,
                                              Jacobian3& J) noexcept;

/// Position Jacobian of a point already given in the base frame that moves with body `body`.
[[nodiscard]] KinematicsStatus point_jacobian_world(const ArmData& data, int body, const Eigen::Vector3d& point_base,
                                                    Jacobian3& J) noexcept;

}  // namespace cfk
