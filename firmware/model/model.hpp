#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "config.hpp"
#include "model/pose.hpp"
#include "model/tables.hpp"

namespace cfk {

/// A joint-space vector of one arm (rad, rad/s, ... as the name says).
using JointVector = Eigen::Matrix<double, kNumJoints, 1>;

enum class ModelStatus : std::uint8_t {
  kOk,
  kNonFinite,     ///< a table entry is NaN or infinite
  kAxisNotUnit,   ///< a joint axis is not of unit length (tolerance 1e-9)
  kBadLimits,     ///< lower >= upper, or a velocity or effort limit <= 0
  kNotARotation,  ///< a fixed transform's rotation is not orthonormal with det +1 (1e-9)
};

/// The constant kinematic model of one arm, built once from its generated table.
/// Frames: `mount` maps the arm mount into the robot base; body k is joint k's child link, whose
/// frame in its parent is `origin[k] * rotation(axis[k], q_k)`; the tool frame is `tool` in body 6.
struct ArmModel {
  Pose mount;
  std::array<Pose, kNumJoints> origin;
  std::array<Eigen::Vector3d, kNumJoints> axis;
  std::array<bool, kNumJoints> axis_is_z{};  ///< axis == (0, 0, 1): FK takes the cheap rotation
  JointVector lower_rad;
  JointVector upper_rad;
  JointVector velocity_limit_radps;
  JointVector effort_limit_nm;
  Pose tool;
};

/// Fills `out` from `table` after checking it; on failure `out` is left unspecified.
[[nodiscard]] ModelStatus make_arm_model(const ArmTable& table, ArmModel& out) noexcept;

/// Joint-limit midpoint (rad), the conventional IK seed.
[[nodiscard]] JointVector joint_midpoint(const ArmModel& model) noexcept;

/// True when lower <= q <= upper for every joint.
[[nodiscard]] bool within_limits(const ArmModel& model, const JointVector& q) noexcept;

}  // namespace cfk
