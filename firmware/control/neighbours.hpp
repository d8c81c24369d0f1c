#pragma once

#include <array>
#include <cstdint>

#include "config.hpp"
#include "control/cell_model.hpp"
#include "control/types.hpp"
#include "kinematics/kinematics.hpp"

namespace cfk::control {

/// A sphere an arm sphere may meet this cycle, as the planners see it.
struct OtherSphere {
  Sphere sphere;            ///< centre, radius (no margin), velocity
  double speed_mps = 0.0;   ///< |velocity|
  bool reciprocal = false;  ///< it avoids too (another arm of this controller, a fresh peer): the avoidance is shared
  SphereSource source = SphereSource::kObstacle;
  std::int16_t arm = -1;   ///< kArm: the arm it belongs to
  std::int16_t index = 0;  ///< kArm: its index in the arm; kStatic: the base-fixed sphere; else the input's index
};

inline constexpr int kMaxOtherSpheres =
    kMaxObstacles + kMaxPeerSpheres + kMaxRobots * kMaxStaticSpheres + kMaxArms * kMaxSpheresPerArm;

/// The spheres of one control cycle (Pinocchio's Data for the collision part): every arm's spheres
/// at its measured joints with their velocities J_m qd, the forward kinematics they came from, and
/// the one flat list, in one order (obstacles, peers, base-fixed, arms), of every sphere an arm
/// may meet. Built once per cycle; both planners read it.
struct CycleSpheres {
  std::array<ArmData, kMaxArms> kinematics{};                          ///< FK at each arm's measured (clamped) joints
  std::array<FixedVector<Sphere, kMaxSpheresPerArm>, kMaxArms> arm{};  ///< empty for an arm without valid joints
  FixedVector<OtherSphere, kMaxOtherSpheres> others{};
};

/// Fills `cycle.kinematics` and `cycle.arm` for `arm` at joints q (clamped) and velocities qd;
/// the arm's spheres are empty when `valid` is false.
void set_arm_spheres(const CellModel& model, int arm, bool valid, const JointVector& q, const JointVector& qd,
                     CycleSpheres& cycle) noexcept;

/// Fills `cycle.others` from the inputs and the arms' spheres (call after set_arm_spheres for
/// every arm). Another arm of this controller and a fresh peer avoid too (reciprocal); obstacles,
/// base-fixed spheres and stale peers do not.
void collect_others(const CellModel& model, const Inputs& inputs, CycleSpheres& cycle) noexcept;

/// One neighbour of an arm: one of its spheres and one other sphere inside the neighbour region.
struct Neighbour {
  double key_m = 0.0;        ///< clearance less what the closing speed uses up within tau: most critical first
  double clearance_m = 0.0;  ///< gap between the spheres now, margin included (negative: overlapping)
  std::int16_t sphere = 0;   ///< in the arm
  std::int16_t other = 0;    ///< in CycleSpheres::others
};

/// An arm's neighbours this cycle (RVO2-3D's computeNeighbors, for all of an arm's spheres at
/// once): every pair of one of its spheres and another sphere inside paper §VI's region R_m
/// (they could meet within tau at their speeds, the arm's grown by what one period's acceleration
/// adds), the kMaxOrcaConstraints most critical kept, sorted by key.
struct Neighbours {
  FixedVector<Neighbour, kMaxOrcaConstraints> items{};
  int in_region = 0;             ///< pairs inside R_m, kept or not
  int tested = 0;                ///< pairs tested against R_m
  double clearance_min_m = 1e9;  ///< over every pair in R_m
  int nearest_other = -1;        ///< the other sphere of that pair (in CycleSpheres::others)
};

void gather_neighbours(const CellModel& model, const CycleSpheres& cycle, int arm, double tau_s, double margin_m,
                       Neighbours& out) noexcept;

}  // namespace cfk::control
