// The hand-over of an iiwa 14 and a Panda (host_sim/scenarios/hand_over_iiwa_panda.json), run
// kinematically with the cfk planner: while both hold at the meeting point (t 5.5-6.5 s) their tool
// points are within 5 cm of each other and point at each other, and no exact contact happens.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "kinematics/kinematics.hpp"
#include "run/episode.hpp"

namespace cfk::sim {
namespace {

TEST(HandOver, IiwaAndPandaToolsMeetWithin5Cm) {
  const Scenario sc = load_scenario(CFK_SCENARIOS_DIR "/hand_over_iiwa_panda.json");
  ASSERT_EQ(cell_layout(sc).num_arms, 2);
  std::vector<std::vector<JointVector>> joints;
  EpisodeFiles files;
  files.joints = &joints;
  const EpisodeSummary summary = run_episode(sc, files);
  EXPECT_EQ(summary.exact_contact_cycles, 0);
  EXPECT_TRUE(summary.goal_reached);
  const ArmModel iiwa = world_arm_model(sc, 0), panda = world_arm_model(sc, 1);
  const double dt = sc.parameters.period_s;
  double worst_gap = 0.0, worst_facing = 0.0;
  int held = 0;
  for (std::size_t k = 0; k < joints.size(); ++k) {
    const double t = static_cast<double>(k) * dt;
    if (t < 5.5 || t > 6.5) continue;
    ArmData a, b;
    forward_kinematics(iiwa, a, joints[k][0]);
    forward_kinematics(panda, b, joints[k][1]);
    worst_gap = std::max(worst_gap, (a.tool.p - b.tool.p).norm());
    worst_facing = std::max(worst_facing, (a.tool.R.col(2) + b.tool.R.col(2)).norm());  // antiparallel: 0
    ++held;
  }
  EXPECT_GT(held, 90);
  EXPECT_LE(worst_gap, 0.05 + 1e-3) << "tool points while both hold at the meeting point";
  // Each tool within the goal's 0.05 rad of its target: their axes within 0.1 of antiparallel.
  EXPECT_LT(worst_facing, 0.1) << "the tools point at each other";
  std::printf("hand-over: tool points %.1f mm apart at most while held, facing within %.3f; min clearance %.1f mm\n",
              1000.0 * worst_gap, worst_facing, 1000.0 * summary.min_clearance_m);
}

}  // namespace
}  // namespace cfk::sim
