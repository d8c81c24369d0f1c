#include "control/input_checks.hpp"

#include <cmath>

namespace cfk::control {
namespace {

/// A target this much beyond the arm's reach (m) is refused as out of the workspace.
constexpr double kReachMargin_m = 0.01;

}  // namespace

const char* to_string(InputFault fault) noexcept {
  switch (fault) {
    case InputFault::kNone:
      return "none";
    case InputFault::kNonFiniteJoints:
      return "non_finite_joints";
    case InputFault::kBadTarget:
      return "bad_target";
    case InputFault::kTargetOutOfReach:
      return "target_out_of_reach";
    case InputFault::kTargetInStaticBody:
      return "target_in_static_body";
    case InputFault::kObstacleNonFinite:
      return "obstacle_non_finite";
    case InputFault::kObstacleRadius:
      return "obstacle_radius";
    case InputFault::kObstacleSpeed:
      return "obstacle_speed";
    case InputFault::kBadPeerSphere:
      return "bad_peer_sphere";
    case InputFault::kNonFiniteOutput:
      return "non_finite_output";
  }
  return "?";
}

InputFault sphere_fault(const Eigen::Vector3d& center, double radius, const Eigen::Vector3d& velocity) noexcept {
  if (!center.allFinite() || !velocity.allFinite() || !std::isfinite(radius)) return InputFault::kObstacleNonFinite;
  if (!(radius > 0.0 && radius <= kMaxObstacleRadius_m)) return InputFault::kObstacleRadius;
  if (velocity.norm() > kMaxObstacleSpeed_mps) return InputFault::kObstacleSpeed;
  return InputFault::kNone;
}

InputFault world_fault(const Inputs& inputs) noexcept {
  for (const Obstacle& ob : inputs.obstacles) {
    const InputFault f = sphere_fault(ob.center_m, ob.radius_m, ob.velocity_mps);
    if (f != InputFault::kNone) return f;
  }
  for (const PeerSphere& ps : inputs.peer_spheres) {
    if (sphere_fault(ps.center_m, ps.radius_m, ps.velocity_mps) != InputFault::kNone) return InputFault::kBadPeerSphere;
  }
  return InputFault::kNone;
}

InputFault target_fault(const CellModel& model, int arm, const ik::Target& target) noexcept {
  if (!ik::valid_target(target)) return InputFault::kBadTarget;
  if ((target.position_m - model.shoulder(arm)).norm() > model.reach(arm) + kReachMargin_m)
    return InputFault::kTargetOutOfReach;
  for (const WorldSphere& w : model.statics()) {
    if ((target.position_m - w.center_m).norm() < w.radius_m) return InputFault::kTargetInStaticBody;
  }
  return InputFault::kNone;
}

}  // namespace cfk::control
