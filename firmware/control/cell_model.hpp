#pragma once

#include <array>

#include <Eigen/Core>

#include "config.hpp"
#include "control/types.hpp"
#include "model/model.hpp"
#include "model/tables.hpp"

namespace cfk::control {

/// Every robot's base-fixed spheres in the world frame.
using StaticSpheres = FixedVector<WorldSphere, kMaxRobots * kMaxStaticSpheres>;

/// One arm's spheres: the list's capacity is the model's largest sphere set.
using ArmSpheres = FixedVector<WorldSphere, kMaxSpheresPerArm>;

/// Two robots of `setup` whose base-fixed bodies (each type's sphere set's static spheres, at their
/// bases) intersect: true with the first such pair (first < second). A cell cannot have them.
[[nodiscard]] bool overlapping_robots(const Setup& setup, int& first, int& second) noexcept;

/// The constant part of the control cycle, built once from a Setup (Pinocchio's Model): the arms
/// of every robot by its type, each arm's kinematic model in the world frame, each robot's sphere
/// set, the base-fixed spheres of every robot, each arm's reach, and which arm sphere may meet
/// which base-fixed one. Nothing in it
/// changes from cycle to cycle.
class CellModel {
 public:
  /// Checks `setup` and builds the model; on failure the model is unusable (built() false).
  [[nodiscard]] SetupStatus build(const Setup& setup) noexcept;

  [[nodiscard]] bool built() const noexcept { return built_; }
  [[nodiscard]] const Setup& setup() const noexcept { return setup_; }
  [[nodiscard]] const Parameters& parameters() const noexcept { return setup_.parameters; }
  [[nodiscard]] int num_arms() const noexcept { return layout_.num_arms; }
  /// Which robot each arm belongs to, and each robot's arms.
  [[nodiscard]] const CellLayout& layout() const noexcept { return layout_; }
  [[nodiscard]] int robot_of(int arm) const noexcept { return layout_.robot_of[static_cast<unsigned>(arm)]; }
  [[nodiscard]] bool plans_arm(int arm) const noexcept { return ((setup_.planned_robots >> robot_of(arm)) & 1U) != 0U; }
  [[nodiscard]] const ArmModel& arm(int arm) const noexcept { return models_[static_cast<unsigned>(arm)]; }

  /// The arm's generated table (its robot type's).
  [[nodiscard]] const ArmTable& arm_table(int arm) const noexcept;

  /// The arm's spheres (the table's, in body frames).
  [[nodiscard]] int num_arm_spheres(int arm) const noexcept;
  [[nodiscard]] const SphereTable& arm_sphere(int arm, int sphere) const noexcept;

  /// Every robot's base-fixed spheres in the world frame (velocity zero) and the robot of each.
  [[nodiscard]] const StaticSpheres& statics() const noexcept { return statics_; }
  /// Whether sphere `sphere` of `arm` is never paired with base-fixed sphere `s`: it lies on the
  /// first joint's axis (it never moves, so it cannot start a collision, and its clearance to the
  /// torso it is mounted on is not the planner's to fix), or the pair overlaps in every
  /// configuration (the table's static_mask).
  [[nodiscard]] bool masked(int arm, int sphere, int s) const noexcept;

  /// Joint 0's origin (world) and an upper bound of the shoulder-to-tool distance (m).
  [[nodiscard]] const Eigen::Vector3d& shoulder(int arm) const noexcept {
    return shoulder_[static_cast<unsigned>(arm)];
  }
  [[nodiscard]] double reach(int arm) const noexcept { return reach_m_[static_cast<unsigned>(arm)]; }
  /// How much any sphere of the arm can change its speed in one period at the acceleration limit
  /// (m/s): reach x |(a_max dt, ..., a_max dt)|. Neighbour culling adds it to the sphere's speed.
  [[nodiscard]] double speed_margin(int arm) const noexcept { return speed_margin_mps_[static_cast<unsigned>(arm)]; }

 private:
  Setup setup_{};
  bool built_ = false;
  CellLayout layout_{};
  std::array<const SphereSetTable*, kMaxRobots> spheres_{};  ///< each robot's sphere set
  std::array<ArmModel, kMaxArms> models_{};
  std::array<Eigen::Vector3d, kMaxArms> shoulder_{};
  std::array<double, kMaxArms> reach_m_{};
  std::array<double, kMaxArms> speed_margin_mps_{};
  StaticSpheres statics_{};
  std::array<int, StaticSpheres::capacity()> static_robot_{};  ///< the robot of each of statics_
  std::array<int, kMaxRobots> static_first_{};                 ///< each robot's first in statics_
  /// Per arm and sphere: on the first joint's axis.
  std::array<std::array<bool, kMaxSpheresPerArm>, kMaxArms> on_first_axis_{};
};

/// Sphere centres of `arm` at joints q (world frame, velocities zero) into `out`; returns their
/// count (0, and `out` empty, when the model is not built or the arm does not exist).
int arm_spheres(const CellModel& model, int arm, const JointVector& q, ArmSpheres& out) noexcept;

}  // namespace cfk::control
