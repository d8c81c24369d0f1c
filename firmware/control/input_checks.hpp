#pragma once

#include <Eigen/Core>

#include "control/cell_model.hpp"
#include "control/types.hpp"

/// The control cycle's input checks: every kind of bad input has its own InputFault.

namespace cfk::control {

/// A short name of the fault ("target_out_of_reach"), for summaries and messages.
[[nodiscard]] const char* to_string(InputFault fault) noexcept;

/// Whether the fault is about the arm's own target (the arm holds and still yields), not about
/// the world or the joints.
[[nodiscard]] constexpr bool is_target_fault(InputFault f) noexcept {
  return f == InputFault::kBadTarget || f == InputFault::kTargetOutOfReach || f == InputFault::kTargetInStaticBody;
}

/// A measured sphere (obstacle or peer) that cannot be a body: non-finite, absurd radius or speed.
[[nodiscard]] InputFault sphere_fault(const Eigen::Vector3d& center, double radius,
                                      const Eigen::Vector3d& velocity) noexcept;

/// The first fault of the cycle's obstacles and peer spheres (counts, then each sphere); kNone
/// when all of them can be bodies. Such a fault concerns every arm: none can trust the world.
[[nodiscard]] InputFault world_fault(const Inputs& inputs) noexcept;

/// Why `target` cannot be `arm`'s (bad pose, beyond the reach, inside a base-fixed body), or kNone.
[[nodiscard]] InputFault target_fault(const CellModel& model, int arm, const ik::Target& target) noexcept;

}  // namespace cfk::control
