#pragma once

#include <Eigen/Core>

#include "model/pose.hpp"

namespace cfk {

/// A 6-vector (m and rad): rows 0..2 translation, rows 3..5 rotation vector.
using Twist = Eigen::Matrix<double, 6, 1>;

/// The rotation vector (axis * angle, angle in [0, pi]) of R; accurate near 0 and near pi.
[[nodiscard]] Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) noexcept;

/// The error that takes `current` to `target`, in the base frame:
/// [p_target - p_current; log(R_target R_current^T)].
[[nodiscard]] Twist pose_error(const Pose& target, const Pose& current) noexcept;

/// TRAC-IK's stopping test: every component of the error, expressed in the target frame
/// (x, y, z, roll, pitch, yaw), is below `tolerance`. Returns the largest component.
[[nodiscard]] double pose_error_max_component(const Pose& target, const Twist& error) noexcept;

}  // namespace cfk
