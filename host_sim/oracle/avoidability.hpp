#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scenario/scenario.hpp"

/// The avoidability oracle (README "The avoidability oracle"): given a scenario and a run of it in
/// which an arm was struck, does *any* joint motion within the arms' position, velocity and
/// acceleration limits avoid contact (sphere model, margin 0) with the obstacles' whole future
/// known? It is the yardstick a planner's contacts are measured against, not part of any planner.
///
/// The method: the window around the run's contacts (from `lead` before the first to `tail` after
/// the last) is a trajectory optimisation by direct transcription (oracle/collocation.hpp, IPOPT),
/// started from the run itself, from braking to a stop, and from escapes of the struck arms'
/// shoulder and elbow joints; before the window the motion is the run's (which touched nothing),
/// after it the arms hold where the window left them at rest. The pairs that matter are found by
/// constraint generation (those near in the guess, then every one the solution comes near), and a
/// trajectory counts only when its clearance, checked at ten points a period with the joints
/// interpolated and the obstacles where they are, is >= 0 and its limits hold. IPOPT is a local
/// solver: "avoidable" is a proof (the trajectory is returned); "not found" is not a proof of the
/// opposite, and says the best clearance any start reached.

namespace cfk::sim {

/// Every arm's joints at every cycle of an episode, [cycle][arm]; cycle k is at k x period.
using JointTrajectory = std::vector<std::vector<JointVector>>;

enum class Avoidability : std::uint8_t {
  kNoContact,  ///< the run touched nothing (sphere model): nothing to decide
  kAvoidable,  ///< a trajectory within the limits that touches nothing was found
  kNotFound,   ///< none was found from any start: the best clearance is reported
};
[[nodiscard]] const char* to_string(Avoidability a);

struct OracleOptions {
  std::vector<double> lead_s{1.5, 3.0};  ///< windows tried: opening this long before the run's first contact
  double tail_s = 0.5;                   ///< closing this long after its last
  double margin_m = 0.005;               ///< added to every pair in the optimisation; verified at 0
  double cap_m = 0.02;                   ///< clearance beyond this is not sought
  int rounds = 4;                        ///< constraint-generation rounds per start
  int max_iterations = 200;              ///< IPOPT iterations per solve
  int substeps = 10;                     ///< checks per period in the verification
  /// Joint acceleration limit (rad/s^2); <= 0: the scenario's planner's acceleration_limit.
  double acceleration_limit_radps2 = 0.0;
  bool verbose = false;  ///< one line per solve on stderr
};

struct OracleResult {
  Avoidability verdict = Avoidability::kNoContact;
  double run_clearance_m = 0.0;  ///< the run's smallest sphere-model gap (at its cycles)
  double first_contact_s = 0.0, last_contact_s = 0.0;
  double best_clearance_m = 0.0;  ///< the best verified trajectory's smallest gap (the run's when no contact)
  double window_start_s = 0.0, window_end_s = 0.0;
  std::string found_from;  ///< the start of the best trajectory ("run", "brake", "arm 1 joint 2 +", ...)
  int solves = 0, iterations = 0;
  double seconds = 0.0;
  /// Every arm's joints at every cycle of the episode, [cycle][arm]: the run before the window,
  /// the best trajectory inside it, held after it.
  JointTrajectory trajectory;
  [[nodiscard]] nlohmann::json to_json() const;
};

/// Decides whether the contacts of `run` ([cycle][arm], as run_episode records it) could have
/// been avoided. Throws ScenarioError when the controller refuses the scenario.
OracleResult decide_avoidability(const Scenario& scenario, const JointTrajectory& run,
                                 const OracleOptions& options = OracleOptions{});

/// Checks a trajectory ([cycle][arm], cycle k at k x period) against the arms' limits (position,
/// velocity, acceleration at `acceleration_limit`): the largest ratio of a step to its limit
/// (<= 1 within the limits; positions beyond a limit count as infinity).
[[nodiscard]] double limit_ratio(const Scenario& scenario, const JointTrajectory& q, double acceleration_limit_radps2,
                                 int from_cycle = 0);

/// The smallest sphere-model gap (m) of a trajectory from `from_cycle` to its end, checked at
/// `substeps` points per period (joints interpolated linearly, obstacles where they are).
[[nodiscard]] double trajectory_clearance(const Scenario& scenario, const JointTrajectory& q, int from_cycle,
                                          int substeps);

}  // namespace cfk::sim
