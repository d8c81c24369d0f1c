#pragma once

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "model/tables.hpp"

namespace cfk {

/// A rigid transform x_parent = R * x_child + p (p in m).
struct Pose {
  Eigen::Matrix3d R{Eigen::Matrix3d::Identity()};
  Eigen::Vector3d p{Eigen::Vector3d::Zero()};
};

/// Composition: (a * b) maps b's child frame into a's parent frame.
inline Pose operator*(const Pose& a, const Pose& b) { return Pose{a.R * b.R, a.R * b.p + a.p}; }

/// The point x (child frame) in the parent frame.
inline Eigen::Vector3d transform_point(const Pose& pose, const Eigen::Vector3d& x) { return pose.R * x + pose.p; }

/// A generated table's 3-vector as Eigen.
inline Eigen::Vector3d vector_from_table(const std::array<double, 3>& a) { return Eigen::Vector3d(a[0], a[1], a[2]); }

/// Converts a generated table entry.
inline Pose pose_from_table(const RigidTable& t) {
  Pose out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.R(r, c) = t.rotation[static_cast<unsigned>(3 * r + c)];
    out.p(r) = t.translation_m[static_cast<unsigned>(r)];
  }
  return out;
}

}  // namespace cfk
