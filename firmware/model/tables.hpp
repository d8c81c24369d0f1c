#pragma once

#include <array>
#include <cstdint>

#include "config.hpp"

/// Plain constexpr aggregates that codegen fills from a URDF (see codegen/). They carry no Eigen
/// types so that the generated headers are constant data on every target; `Model` turns them into
/// the working types once at start-up.

namespace cfk {

/// A rigid transform: rotation (row-major 3x3) and translation (m).
struct RigidTable {
  std::array<double, 9> rotation;
  std::array<double, 3> translation_m;
};

/// One revolute joint: the fixed transform from the previous body's frame (or the arm mount) to
/// the joint frame at q = 0, the unit rotation axis in that frame, and the URDF limits.
struct JointTable {
  const char* name;
  RigidTable origin;
  std::array<double, 3> axis;
  double lower_rad;
  double upper_rad;
  double velocity_radps;
  double effort_nm;
};

enum class PrimitiveKind : std::uint8_t { kBox, kCylinder, kSphere };

/// A collision primitive, posed in its body's frame (or the base frame for static primitives).
/// size: box (x, y, z) edge lengths; cylinder (radius, length along local z, 0); sphere (radius,
/// 0, 0); all in m.
struct PrimitiveTable {
  PrimitiveKind kind;
  RigidTable pose;
  std::array<double, 3> size_m;
};

/// Mass properties of a body: mass (kg), centre of mass (m, body frame), inertia about the centre
/// of mass in body axes (kg m^2: ixx, ixy, ixz, iyy, iyz, izz).
struct InertiaTable {
  double mass_kg;
  std::array<double, 3> com_m;
  std::array<double, 6> inertia_kgm2;
};

/// A moving body of an arm: joint k's child link plus every link fixed to it.
struct BodyTable {
  const char* link;
  InertiaTable inertia;
  int num_primitives;
  std::array<PrimitiveTable, kMaxPrimitivesPerBody> primitives;
};

/// One arm: base link -> mount (fixed) -> 7 x (origin, revolute joint, body) -> tool (fixed).
/// `neutral_rad`: the posture the arm rests in and reaches from (within the limits; codegen's
/// --neutral, or the limits' midpoint).
struct ArmTable {
  const char* name;
  const char* base_link;
  const char* tip_link;
  RigidTable mount;
  std::array<JointTable, kNumJoints> joints;
  std::array<BodyTable, kNumJoints> bodies;
  RigidTable tool;
  std::array<double, kNumJoints> neutral_rad;
};

/// A sphere of a collision model: centre in the frame of arm body `body` (0..6), or in the robot
/// base frame for base-fixed spheres (body = -1); radius in m. `static_mask` (arm spheres only):
/// bit j set when base-fixed sphere j overlaps this sphere in every configuration (the shoulder
/// around the torso it is mounted on), so that pair is ignored.
struct SphereTable {
  int body;
  std::array<double, 3> center_m;
  double radius_m;
  std::uint32_t static_mask;
};

/// One sphere model of a robot (paper §IV): spheres that enclose every arm body's collision
/// primitives, and spheres that enclose the base-fixed ones. Entries past the robot's arms are
/// empty.
struct SphereSetTable {
  const char* name;
  std::array<int, kMaxArmsPerRobot> num_arm_spheres;
  std::array<std::array<SphereTable, kMaxSpheresPerArm>, kMaxArmsPerRobot> arm_spheres;
  int num_static_spheres;
  std::array<SphereTable, kMaxStaticSpheres> static_spheres;
};

/// A robot: its arms (`num_arms`, 1..kMaxArmsPerRobot; entries past them are empty) and the
/// collision primitives fixed to its base.
struct RobotTable {
  const char* name;
  int num_arms;
  std::array<ArmTable, kMaxArmsPerRobot> arms;
  int num_static_primitives;
  std::array<PrimitiveTable, kMaxStaticPrimitives> static_primitives;
};

}  // namespace cfk
