#pragma once

#include <array>
#include <cstdint>

#include "control/cell_model.hpp"
#include "control/neighbours.hpp"
#include "control/types.hpp"

namespace cfk::control {

/// The arms' spheres as planned earlier in the same cycle: the paper planner handles one
/// controller's arms in Gauss-Seidel order, so an arm planned earlier is a known mover for the
/// later ones (its spheres at their planned velocities).
struct PlannedSpheres {
  std::array<std::array<Sphere, kMaxSpheresPerArm>, kMaxArms> arm{};
  std::array<bool, kMaxArms> planned{};
};

/// The joint step's box for one period `dt_s`: position limits, the URDF's velocity limits, and
/// the acceleration `acceleration_radps2` around the last commanded velocity `qd_last`; when the
/// arm moves too fast toward a position limit to respect both, the position limit wins. (rad, per period)
void step_bounds(const ArmModel& model, double dt_s, double acceleration_radps2, const JointVector& q,
                 const JointVector& qd_last, JointVector& lower, JointVector& upper) noexcept;

/// The published method (paper §V, Algorithm 1, eq. 10-16) for one arm: PSO over IK seeds, each
/// particle's IK solution clamped to the step box and scored by Phi = alpha * sum max(0, eps -
/// psi) + beta * E (firmware/DESIGN.md §2's sign); particle 0 seeded at the current joints and the swarm run
/// only when its step violates something (the early exit). `q` is the arm's measured joints,
/// `qd_last` the last commanded velocity, `cycle` seeds the random generator.
void plan_paper(const CellModel& model, const CycleSpheres& cycle, const PlannedSpheres& planned, const Inputs& inputs,
                int arm, const JointVector& q, const JointVector& qd_last, std::uint64_t cycle_number,
                ArmOutput& out) noexcept;

}  // namespace cfk::control
