#pragma once

#include <cstdio>
#include <vector>

#include "control/controller.hpp"

/// The per-cycle CSV and the 3-D geometry snapshots that tools/plot reads. One writer for
/// cfk-run (kinematic plant) and cfk-controller (over CAN), so both runs plot the same way.

namespace cfk::sim {

/// Every cycle: each arm's joints and joint velocities, the cfk planner's diagnostics (rows
/// binding, violation, sphere clearance, QP iterations), target, tool, status and the paper
/// planner's psi diagnostics, the obstacles, the exact clearance (NaN when the writer does not
/// know it) and the cycle's time.
class CycleCsv {
 public:
  /// `obstacles` columns: a row with fewer obstacles leaves the rest empty, one with more drops them.
  CycleCsv(std::FILE* file, int arms, int obstacles);
  /// `q`, `qd`: the joints and velocities the row reports (after the step for cfk-run, measured for the controller).
  void row(double t_s, const control::Controller& controller, const control::Inputs& inputs,
           const control::Outputs& outputs, const std::vector<JointVector>& q, const std::vector<JointVector>& qd,
           const std::vector<control::Obstacle>& obstacles, double min_clearance_m, double cycle_us);

 private:
  std::FILE* file_;
  int arms_;
  int obstacles_;
};

/// Snapshots of every arm's collision cylinders and spheres and of the obstacles at time t.
class GeometryCsv {
 public:
  explicit GeometryCsv(std::FILE* file);
  void snapshot(double t_s, const control::Controller& controller, const std::vector<JointVector>& q,
                const std::vector<control::Obstacle>& obstacles);

 private:
  std::FILE* file_;
};

}  // namespace cfk::sim
