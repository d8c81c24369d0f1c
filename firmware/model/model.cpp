#include "model/model.hpp"

#include <cmath>

namespace cfk {
namespace {

constexpr double kTableTolerance = 1e-9;

bool finite(const RigidTable& t) {
  for (double v : t.rotation) {
    if (!std::isfinite(v)) return false;
  }
  for (double v : t.translation_m) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

bool is_rotation(const Eigen::Matrix3d& R) {
  const double orthonormal_error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthonormal_error < kTableTolerance &&
         std::abs(R.col(0).cross(R.col(1)).dot(R.col(2)) - 1.0) < kTableTolerance;
}

ModelStatus check_transform(const RigidTable& t, Pose& out) {
  if (!finite(t)) return ModelStatus::kNonFinite;
  out = pose_from_table(t);
  return is_rotation(out.R) ? ModelStatus::kOk : ModelStatus::kNotARotation;
}

}  // namespace

ModelStatus make_arm_model(const ArmTable& table, ArmModel& out) noexcept {
  ModelStatus status = check_transform(table.mount, out.mount);
  if (status != ModelStatus::kOk) return status;
  status = check_transform(table.tool, out.tool);
  if (status != ModelStatus::kOk) return status;

  for (int k = 0; k < kNumJoints; ++k) {
    const JointTable& joint = table.joints[static_cast<unsigned>(k)];
    status = check_transform(joint.origin, out.origin[static_cast<unsigned>(k)]);
    if (status != ModelStatus::kOk) return status;

    const Eigen::Vector3d axis(joint.axis[0], joint.axis[1], joint.axis[2]);
    if (!axis.allFinite() || !std::isfinite(joint.lower_rad) || !std::isfinite(joint.upper_rad) ||
        !std::isfinite(joint.velocity_radps) || !std::isfinite(joint.effort_nm)) {
      return ModelStatus::kNonFinite;
    }
    if (std::abs(axis.norm() - 1.0) > kTableTolerance) return ModelStatus::kAxisNotUnit;
    if (!(joint.lower_rad < joint.upper_rad) || !(joint.velocity_radps > 0.0) || !(joint.effort_nm > 0.0)) {
      return ModelStatus::kBadLimits;
    }
    out.axis[static_cast<unsigned>(k)] = axis;
    out.axis_is_z[static_cast<unsigned>(k)] = axis.x() == 0.0 && axis.y() == 0.0 && axis.z() == 1.0;
    out.lower_rad(k) = joint.lower_rad;
    out.upper_rad(k) = joint.upper_rad;
    out.velocity_limit_radps(k) = joint.velocity_radps;
    out.effort_limit_nm(k) = joint.effort_nm;
  }
  return ModelStatus::kOk;
}

JointVector joint_midpoint(const ArmModel& model) noexcept { return 0.5 * (model.lower_rad + model.upper_rad); }

bool within_limits(const ArmModel& model, const JointVector& q) noexcept {
  return (q.array() >= model.lower_rad.array()).all() && (q.array() <= model.upper_rad.array()).all();
}

}  // namespace cfk
