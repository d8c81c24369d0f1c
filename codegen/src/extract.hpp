#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "config.hpp"
#include "model/tables.hpp"

/// Reads a URDF with urdfdom and reduces it to what the firmware tables hold: per arm the fixed
/// mount, seven revolute joints with their origins (fixed joints in between folded in), the moving
/// bodies with lumped mass properties and collision primitives, and the tool transform; plus the
/// primitives fixed to the base. Host-only code: it may allocate and throw.

namespace cfk::codegen {

/// A problem with the input, reported to the user as is.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ArmSpec {
  std::string name;       ///< e.g. "left"
  std::string base_link;  ///< e.g. "base"
  std::string tip_link;   ///< e.g. "left_gripper"
  /// The arm's neutral posture (rad, within the limits); empty: the limits' midpoint.
  std::vector<double> neutral_rad;
};

struct Primitive {
  PrimitiveKind kind;
  Eigen::Isometry3d pose;  ///< in the owning body's frame (base frame for static primitives)
  std::array<double, 3> size_m;
};

struct Inertial {
  double mass_kg = 0.0;
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_kgm2 = Eigen::Matrix3d::Zero();  ///< about the COM, body axes
};

struct Joint {
  std::string name;
  Eigen::Isometry3d origin;  ///< previous body (or mount) -> joint frame at q = 0
  Eigen::Vector3d axis;
  double lower_rad, upper_rad, velocity_radps, effort_nm;
};

struct Body {
  std::string link;
  Inertial inertial;
  std::vector<Primitive> primitives;
};

struct Arm {
  ArmSpec spec;
  Eigen::Isometry3d mount;  ///< base -> first revolute joint's parent link
  std::array<Joint, kNumJoints> joints;
  std::array<Body, kNumJoints> bodies;
  Eigen::Isometry3d tool;  ///< body 6 -> tip link
  std::array<double, kNumJoints> neutral_rad;
};

struct Robot {
  std::string name;
  std::vector<Arm> arms;
  std::vector<Primitive> static_primitives;
  std::vector<std::string> warnings;  ///< things skipped (e.g. mesh collisions), for the user
};

/// Parses `urdf_path` and extracts `arms` (1..kMaxArmsPerRobot). Throws InputError with a
/// message that names the file, link or joint at fault.
Robot extract_robot(const std::string& urdf_path, const std::string& robot_name, const std::vector<ArmSpec>& arms);
/// The same on URDF text; `urdf_path` only names it in messages.
Robot extract_robot_text(const std::string& text, const std::string& urdf_path, const std::string& robot_name,
                         const std::vector<ArmSpec>& arms);

}  // namespace cfk::codegen
