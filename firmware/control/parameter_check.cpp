#include "control/parameter_check.hpp"

#include <cmath>

namespace cfk::control {
namespace {

bool positive(double x) { return std::isfinite(x) && x > 0.0; }
bool non_negative(double x) { return std::isfinite(x) && x >= 0.0; }

struct Rule {
  ParameterFault fault;
  const char* key;
  const char* rule;
};

// The one list: each fault's key under the planner block and the rule it states.
constexpr Rule kRules[kNumParameterFaults] = {
    {ParameterFault::kNone, "", ""},
    {ParameterFault::kRate, "rate", "must be in [10, 1000] Hz (kMinRateHz, kMaxRateHz)"},
    {ParameterFault::kAccelerationLimit, "acceleration_limit", "must be positive"},
    {ParameterFault::kSpheres, "spheres", "must be 'paper' or 'tight'"},
    {ParameterFault::kTau, "tau", "must be positive"},
    {ParameterFault::kParticles, "particles", "must be in [1, kMaxParticles]"},
    {ParameterFault::kPsoIterations, "iterations", "must be in [0, kMaxPsoIterations]"},
    {ParameterFault::kAlpha, "alpha", "must be finite"},
    {ParameterFault::kBeta, "beta", "must be finite"},
    {ParameterFault::kLambda, "lambda", "must be finite"},
    {ParameterFault::kEpsilon, "epsilon", "must be finite"},
    {ParameterFault::kMargin, "margin", "must not be negative"},
    {ParameterFault::kC1, "c1", "must be finite"},
    {ParameterFault::kC2, "c2", "must be finite"},
    {ParameterFault::kSeedSpread, "seed_spread", "must not be negative"},
    {ParameterFault::kIkIterations, "ik_iterations", "must be in [2, kMaxIkIterations]"},
    {ParameterFault::kCfkTau, "cfk.tau", "must be positive"},
    {ParameterFault::kCfkOrcaRate, "cfk.orca_rate", "must be in (0, 1]"},
    {ParameterFault::kCfkMargin, "cfk.margin", "must not be negative"},
    {ParameterFault::kCfkOrientationWeight, "cfk.orientation_weight", "must not be negative"},
    {ParameterFault::kCfkSmoothness, "cfk.smoothness", "must not be negative"},
    {ParameterFault::kCfkJerkLimit, "cfk.jerk_limit", "must be positive"},
    {ParameterFault::kCfkAccelerationMargin, "cfk.acceleration_margin",
     "must not be negative and must stay below acceleration_limit"},
    {ParameterFault::kCfkDeviation, "cfk.deviation", "must be positive"},
    {ParameterFault::kCfkReferenceDamping, "cfk.reference_damping", "must be positive"},
    {ParameterFault::kCfkSlackWeight, "cfk.slack_weight", "must be positive"},
    {ParameterFault::kCfkSlackLinear, "cfk.slack_linear", "must not be negative"},
    {ParameterFault::kCfkConvergenceTime, "cfk.convergence_time", "must be positive"},
    {ParameterFault::kCfkTaskSpeed, "cfk.task_speed", "must be positive"},
    {ParameterFault::kCfkTaskRate, "cfk.task_rate", "must be positive"},
    {ParameterFault::kCfkTaskAcceleration, "cfk.task_acceleration", "must be positive"},
    {ParameterFault::kCfkTaskAngularAcceleration, "cfk.task_angular_acceleration", "must be positive"},
    {ParameterFault::kCfkStallTime, "cfk.stall_time", "must be positive"},
    {ParameterFault::kCfkEscapeRate, "cfk.escape_rate", "must not be negative"},
    {ParameterFault::kCfkEscapeTime, "cfk.escape_time", "must not be negative"},
    {ParameterFault::kCfkClearanceDistance, "cfk.clearance_distance", "must be positive"},
    {ParameterFault::kCfkClearanceRate, "cfk.clearance_rate", "must not be negative"},
    {ParameterFault::kCfkAnticipation, "cfk.anticipation",
     "must be 0 (off) or more than 1 (a multiple of the escape time)"},
    {ParameterFault::kCfkMaxTau, "cfk.max_tau", "must not be below cfk.tau"},
    {ParameterFault::kCfkEscapeAccelerationShare, "cfk.escape_acceleration_share", "must be in (0, 1]"},
    {ParameterFault::kCfkEvasionHorizon, "cfk.evasion_horizon", "must be positive"},
    {ParameterFault::kCfkEvasionGain, "cfk.evasion_gain", "must not be negative"},
    {ParameterFault::kCfkStationRate, "cfk.station_rate", "must not be negative"},
    {ParameterFault::kCfkStationGain, "cfk.station_gain", "must be positive"},
};

constexpr bool rules_in_order() {
  for (int i = 0; i < kNumParameterFaults; ++i) {
    if (static_cast<int>(kRules[i].fault) != i) return false;
  }
  return true;
}
static_assert(rules_in_order(), "kRules lists every ParameterFault once, in the enum's order");

}  // namespace

ParameterFault check_parameters(const Parameters& p) noexcept {
  const CfkParameters& c = p.cfk;
  // The rate within the bounds (a relative 1e-9 for the period's rounding: 1 / 0.001 is 1000).
  const bool rate_ok =
      positive(p.period_s) && p.period_s * kMaxRateHz >= 1.0 - 1e-9 && p.period_s * kMinRateHz <= 1.0 + 1e-9;
  const bool ok[kNumParameterFaults] = {
      true,
      rate_ok,
      positive(p.acceleration_limit_radps2),
      p.spheres == SphereModel::kPaper || p.spheres == SphereModel::kTight,
      positive(p.tau_s),
      p.particles >= 1 && p.particles <= kMaxParticles,
      p.pso_iterations >= 0 && p.pso_iterations <= kMaxPsoIterations,
      std::isfinite(p.alpha),
      std::isfinite(p.beta),
      p.lambda.allFinite(),
      std::isfinite(p.epsilon_mps),
      non_negative(p.margin_m),
      std::isfinite(p.c1),
      std::isfinite(p.c2),
      non_negative(p.seed_spread_rad),
      p.ik_iterations >= 2 && p.ik_iterations <= kMaxIkIterations,
      positive(c.tau_s),
      positive(c.orca_rate) && c.orca_rate <= 1.0,
      non_negative(c.margin_m),
      non_negative(c.orientation_weight_m),
      non_negative(c.smoothness_weight),
      positive(c.jerk_limit_radps3),
      non_negative(c.acceleration_margin_radps2) && c.acceleration_margin_radps2 < p.acceleration_limit_radps2,
      positive(c.deviation_weight),
      positive(c.reference_damping),
      positive(c.slack_weight),
      non_negative(c.slack_linear),
      positive(c.convergence_time_s),
      positive(c.task_speed_mps),
      positive(c.task_rate_radps),
      positive(c.task_acceleration_mps2),
      positive(c.task_angular_acceleration_radps2),
      positive(c.stall_time_s),
      non_negative(c.escape_rate_radps),
      non_negative(c.escape_time_s),
      positive(c.clearance_distance_m),
      non_negative(c.clearance_rate_radps),
      std::isfinite(c.anticipation) && (c.anticipation == 0.0 || c.anticipation > 1.0),
      std::isfinite(c.max_tau_s) && c.max_tau_s >= c.tau_s,
      positive(c.escape_acceleration_share) && c.escape_acceleration_share <= 1.0,
      positive(c.evasion_horizon_s),
      non_negative(c.evasion_gain_m),
      non_negative(c.station_rate_radps),
      positive(c.station_gain),
  };
  for (int i = 1; i < kNumParameterFaults; ++i) {
    if (!ok[i]) return static_cast<ParameterFault>(i);
  }
  return ParameterFault::kNone;
}

const char* parameter_key(ParameterFault fault) noexcept {
  const auto i = static_cast<int>(fault);
  return i >= 0 && i < kNumParameterFaults ? kRules[i].key : "";
}

const char* parameter_rule(ParameterFault fault) noexcept {
  const auto i = static_cast<int>(fault);
  return i >= 0 && i < kNumParameterFaults ? kRules[i].rule : "";
}

}  // namespace cfk::control
