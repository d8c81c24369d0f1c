#pragma once

#include <cstdint>

#include "control/types.hpp"

/// Every rule a planner parameter must meet, in one place: the controller's set-up refuses a
/// parameter set that breaks one (SetupStatus::kBadParameters), and the programs that read a
/// config or a scenario name the parameter and its rule (the key under the file's "planner" block).

namespace cfk::control {

enum class ParameterFault : std::uint8_t {
  kNone,
  // The planner block (both planners).
  kRate,
  kAccelerationLimit,
  kSpheres,
  // The paper planner's.
  kTau,
  kParticles,
  kPsoIterations,
  kAlpha,
  kBeta,
  kLambda,
  kEpsilon,
  kMargin,
  kC1,
  kC2,
  kSeedSpread,
  kIkIterations,
  // The cfk planner's (the "cfk" block).
  kCfkTau,
  kCfkOrcaRate,
  kCfkMargin,
  kCfkOrientationWeight,
  kCfkSmoothness,
  kCfkJerkLimit,
  kCfkAccelerationMargin,
  kCfkDeviation,
  kCfkReferenceDamping,
  kCfkSlackWeight,
  kCfkSlackLinear,
  kCfkConvergenceTime,
  kCfkTaskSpeed,
  kCfkTaskRate,
  kCfkTaskAcceleration,
  kCfkTaskAngularAcceleration,
  kCfkStallTime,
  kCfkEscapeRate,
  kCfkEscapeTime,
  kCfkClearanceDistance,
  kCfkClearanceRate,
  kCfkAnticipation,
  kCfkMaxTau,
  kCfkEscapeAccelerationShare,
  kCfkEvasionHorizon,
  kCfkEvasionGain,
  kCfkStationRate,
  kCfkStationGain,
};
inline constexpr int kNumParameterFaults = static_cast<int>(ParameterFault::kCfkStationGain) + 1;

/// The first rule `p` breaks (in the order above), kNone when it meets every one.
[[nodiscard]] ParameterFault check_parameters(const Parameters& p) noexcept;

/// The parameter's key under the planner block ("rate", "cfk.tau"); "" for kNone.
[[nodiscard]] const char* parameter_key(ParameterFault fault) noexcept;
/// The rule it breaks ("must be in [10, 1000] Hz"); "" for kNone.
[[nodiscard]] const char* parameter_rule(ParameterFault fault) noexcept;

}  // namespace cfk::control
