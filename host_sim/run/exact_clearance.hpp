#pragma once

#include <vector>

#include "control/controller.hpp"

/// Exact clearance (FCL) between the URDF collision geometry of the arms (cylinders), the robots'
/// base-fixed primitives and the obstacle spheres — the ground truth the sphere model is judged
/// against.

namespace cfk::sim {

struct ClearanceReport {
  double min_distance_m = 1e9;  ///< smallest distance over all pairs; <= 0 means contact
  int contacts = 0;             ///< pairs in contact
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
