#pragma once

#include <array>

#include "config.hpp"
#include "model/model.hpp"

namespace cfk {

/// A linear inequality on a joint step: row . dq >= offset.
struct StepConstraint {
  JointVector row;
  double offset;
};

/// Sweeps of Dykstra's alternating projections; each sweep projects once onto the box and once
/// onto every half-space, so a call's work is bounded by kSafetyFilterSweeps x (1 + constraints).
inline constexpr int kSafetyFilterSweeps = 40;

/// The joint step closest (Euclidean, rad) to `desired` that satisfies lower <= dq <= upper and
/// every constraint, by Dykstra's algorithm (which converges to that projection when the
/// intersection is non-empty; otherwise the result is a compromise that still respects the box).
/// Rows of zero length (a sphere no joint moves) are skipped. The cfk planner maps each ORCA
/// half-space through a sphere's position Jacobian into one such constraint.
[[nodiscard]] JointVector project_step(const JointVector& desired, const JointVector& lower,
                                       const JointVector& upper, const StepConstraint* constraints,
                                       int count) noexcept;

}  // namespace cfk
