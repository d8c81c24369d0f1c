#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "scenario/scenario.hpp"

/// Families of seeded episodes (README "Scenario families"): one robot at the origin (a Baxter
/// unless told another type), every arm reaching from the neutral pose and back, and obstacles of one kind. `crossing`
/// is the randomised suite the cfk planner was tuned on (1-3 spheres at 0.15-0.35 m/s); the others are what a cell
/// meets and nothing was tuned on: objects thrown at 1.5-2.5 m/s at a gripper, forearm or elbow, head-on along a tool
/// path, objects that pass one arm and go on to the other (or to a held one), an arm working close to the torso when
/// something arrives, a person-sized body walking in at 1.6 m/s. Every aimed object is aimed at where the arm is
/// *without* avoidance (the baseline's joints at that instant), within 3 cm; no path runs into what no joint can move
/// (the base-fixed bodies and the shoulders' first-axis spheres, 5 cm to spare), so no episode is lost before it
/// starts.

namespace cfk::sim {

enum class Family : std::uint8_t { kCrossing, kThrown, kHeadOn, kPassOn, kNearTorso, kPerson };
inline constexpr int kNumFamilies = 6;

/// "crossing", "thrown", "head_on", "pass_on", "near_torso", "person".
[[nodiscard]] const char* to_string(Family f);
/// The family of that name; false when there is none.
[[nodiscard]] bool parse_family(const std::string& name, Family& out);

/// Whether a robot of `type` can have the family's episodes (pass_on needs two arms).
[[nodiscard]] bool family_applies(Family family, RobotType type);

/// The episodes of one family from one seed, in order: episode k is the same in every run of the
/// same seed (crossing with seed S is the suite's seed S, episode for episode).
class FamilySource {
 public:
  /// Throws ScenarioError from next() when the family does not apply to the type.
  FamilySource(Family family, std::uint64_t seed, RobotType type = RobotType::kBaxter);
  /// The next episode; `what` (optional) says in a line what its obstacles are aimed at.
  Scenario next(std::string* what = nullptr);
  [[nodiscard]] Family family() const { return family_; }

 private:
  Family family_;
  RobotType type_;
  std::mt19937_64 rng_;
  int index_ = 0;
};

/// Whether some obstacle still overlaps an arm at its final target at the end of the episode (the
/// sphere model, no margin): then no planner can reach that goal without contact, and the episode
/// says nothing about the planner's liveness.
[[nodiscard]] bool goal_blocked(const Scenario& s);

/// Every arm's joints at every cycle without avoidance and without obstacles (the 'none'
/// planner on an ideal plant): [cycle][arm], cycle 0 the initial joints, duration / period + 1
/// cycles. Where an arm that does not avoid would be: what the families aim at.
[[nodiscard]] std::vector<std::vector<JointVector>> baseline_joints(const Scenario& s);

}  // namespace cfk::sim
