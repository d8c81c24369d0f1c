#include "kinematics/kinematics.hpp"

#include "math/trig.hpp"

namespace cfk {
namespace {

/// Rotation by q about the unit axis a (Rodrigues).
Eigen::Matrix3d axis_rotation(const Eigen::Vector3d& a, double q) {
  double s, c;
  sin_cos(q, s, c);
  Eigen::Matrix3d K;
  K << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return Eigen::Matrix3d::Identity() + s * K + (1.0 - c) * (K * K);
}

}  // namespace

void forward_kinematics(const ArmModel& model, ArmData& data, const JointVector& q) noexcept {
  Pose parent = model.mount;
  for (int k = 0; k < kNumJoints; ++k) {
    const auto uk = static_cast<unsigned>(k);
    const Pose joint_frame = parent * model.origin[uk];
    Pose& body = data.body[uk];
    body.p = joint_frame.p;
    if (model.axis_is_z[uk]) {
      // R * Rz(q): only the first two columns turn.
      double s, c;
      sin_cos(q(k), s, c);
      body.R.col(0) = c * joint_frame.R.col(0) + s * joint_frame.R.col(1);
      body.R.col(1) = c * joint_frame.R.col(1) - s * joint_frame.R.col(0);
      body.R.col(2) = joint_frame.R.col(2);
      data.axis[uk] = joint_frame.R.col(2);
    } else {
      body.R = joint_frame.R * axis_rotation(model.axis[uk], q(k));
      data.axis[uk] = joint_frame.R * model.axis[uk];
    }
    parent = body;
  }
  data.tool = parent * model.tool;
}

void tool_jacobian(const ArmData& data, Jacobian6& J) noexcept {
  for (int k = 0; k < kNumJoints; ++k) {
    const auto uk = static_cast<unsigned>(k);
    J.block<3, 1>(0, k) = data.axis[uk].cross(data.tool.p - data.body[uk].p);
    J.block<3, 1>(3, k) = data.axis[uk];
  }
}

void body_velocities(const ArmData& data, const JointVector& qd, ArmVelocity& velocity) noexcept {
  // Joint k's axis point is fixed to body k - 1 and does not move when joint k turns.
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  for (int k = 0; k < kNumJoints; ++k) {
    const auto uk = static_cast<unsigned>(k);
    if (k > 0) v += omega.cross(data.body[uk].p - data.body[uk - 1].p);
    omega += qd(k) * data.axis[uk];
    velocity.origin[uk] = v;
    velocity.angular[uk] = omega;
  }
}

KinematicsStatus point_jacobian_world(const ArmData& data, int body, const Eigen::Vector3d& point_base,
                                      Jacobian3& J) noexcept {
  if (body < 0 || body >= kNumJoints) return KinematicsStatus::kBadBodyIndex;
  for (int k = 0; k < kNumJoints; ++k) {
    const auto uk = static_cast<unsigned>(k);
    J.col(k) = k <= body ? Eigen::Vector3d(data.axis[uk].cross(point_base - data.body[uk].p)) : Eigen::Vector3d::Zero();
  }
  return KinematicsStatus::kOk;
}

KinematicsStatus point_jacobian(const ArmData& data, int body, const Eigen::Vector3d& point_body,
                                Jacobian3& J) noexcept {
  if (body < 0 || body >= kNumJoints) return KinematicsStatus::kBadBodyIndex;
  return point_jacobian_world(data, body, transform_point(data.body[static_cast<unsigned>(body)], point_body), J);
}

}  // namespace cfk
