#pragma once

#include <array>
#include <vector>

#include "control/controller.hpp"

/// Exact clearance (FCL) between the URDF collision geometry of the arms (cylinders), the robots'
/// base-fixed primitives and the obstacle spheres — the ground truth the sphere model is judged
/// against.

namespace cfk::sim {

/// Which pair came nearest: an arm's body against another arm's, an obstacle or a robot's fixed body
/// (in the order of sim::ContactKind, ODE's contacts).
enum class ClearancePair { kArmArm, kArmObstacle, kArmBody };

struct ClearanceReport {
  double min_distance_m = 1e9;  ///< smallest distance over all pairs; <= 0 means contact
  int contacts = 0;             ///< pairs in contact
  ClearancePair nearest = ClearancePair::kArmArm;
  int arm = -1, body = -1;                             ///< the nearest pair's arm part (-1: no pair measured)
  int other = -1;                                      ///< other arm, obstacle index, or robot whose fixed body it is
  int other_body = -1;                                 ///< other arm's body (arm-arm)
  std::array<double, 3> min_by_pair_m{1e9, 1e9, 1e9};  ///< smallest distance of each ClearancePair
};

class ExactClearance {
 public:
  /// Geometry of the set-up's robots (their types, at their bases), from the generated tables.
  explicit ExactClearance(const control::Setup& setup);
  ~ExactClearance();
  ExactClearance(const ExactClearance&) = delete;
  ExactClearance& operator=(const ExactClearance&) = delete;

  /// Distances at joints `q` (per arm, world FK through `models`) and the given obstacles.
  ClearanceReport measure(const std::vector<ArmModel>& models, const std::vector<JointVector>& q,
                          const std::vector<control::Obstacle>& obstacles) const;

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace cfk::sim
