#pragma once

#include <array>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "linux/record/motion.hpp"
#include "scenario/scenario.hpp"

namespace cfk::sim {

/// Optional per-cycle outputs of an episode (nullptr: none).
struct EpisodeFiles {
  std::FILE* csv = nullptr;       ///< every cycle: joints, targets, tool, status, psi, obstacles, clearance
  std::FILE* geometry = nullptr;  ///< every 0.5 s: cylinders, spheres, obstacles (3-D snapshots)
  /// Called with every cycle's controller inputs just before the step (recording workloads).
  std::function<void(int cycle, const control::Inputs& inputs)> on_inputs;
  /// Every arm's joints at every cycle, [cycle][arm], cycle 0 the initial joints (the
  /// avoidability oracle starts from the run).
  std::vector<std::vector<JointVector>>* joints = nullptr;
};

/// One arm over an episode.
struct ArmReport {
  std::string name;           ///< "robot 0 left", "robot 1 arm": its robot and its table name
  bool tasked = false;        ///< its task has waypoints
  bool goal_reached = false;  ///< tasked: within 1 cm and 0.05 rad of the final target at the end
  double goal_error_m = 0.0;
  double tool_excursion_m = 0.0;   ///< largest distance of the tool from where it started
  double tool_offset_end_m = 0.0;  ///< distance of the tool from where it started, at the end
  int refused_cycles = 0;          ///< cycles its target was refused (control::is_target_fault)
  double first_refusal_s = -1.0;
  control::InputFault first_refusal = control::InputFault::kNone;
};

/// What an episode shows (cfk-run prints it as JSON).
struct EpisodeSummary {
  std::string scenario, planner;
  int cycles = 0;
  int collisions = 0;            ///< cycles with overlapping model spheres (arms, obstacles)
  int exact_contact_cycles = 0;  ///< cycles with an FCL distance <= 0 (URDF geometry)
  double min_clearance_m = 0.0;
  double max_tracking_error_m = 0.0;  ///< once an arm has tracked unobstructed for 1 s
  bool goal_reached = false;          ///< every tasked arm within 1 cm and 0.05 rad of its final target
  double cycle_mean_us = 0.0, cycle_p99_us = 0.0, cycle_max_us = 0.0;
  control::ArmStatusCounts arm_cycles{};
  record::MotionSummary motion;  ///< of the arms with a task (every arm when none has one)
  std::vector<ArmReport> arms;
  [[nodiscard]] nlohmann::json to_json() const;
  [[nodiscard]] std::string json() const { return to_json().dump(); }
};

/// One line per arm whose target was refused: which arm, from when, how often, why
/// ("arm 1 (robot 0 right): target refused from t = 0.00 s, 1200 of 1200 cycles: target_out_of_reach; it held and
/// yielded").
std::vector<std::string> refusal_messages(const EpisodeSummary& summary);

/// Steps the controller against an ideal kinematic plant (q <- q_cmd each period) through the
/// scenario. Throws ScenarioError when the controller refuses the scenario.
EpisodeSummary run_episode(const Scenario& scenario, const EpisodeFiles& files = EpisodeFiles{});

}  // namespace cfk::sim
