// The ODE stand-in for the arms: its bodies sit where the firmware's FK puts them, the servos
// reach their setpoints within the URDF's velocity limits, gravity is compensated, and a
// contact is reported when (and only when) geometry overlaps.
#include <gtest/gtest.h>

#include "kinematics/kinematics.hpp"
#include "ode/world.hpp"

namespace cfk::sim {
namespace {

const std::string kScenario = R"({
  "name": "ode", "duration": 2.0,
  "planner": {"type": "cfk", "rate": 100},
  "robots": [{"arms": {
    "left": {"initial_joints": [0.2, -0.5, 0.1, 0.9, -0.3, 1.1, 0.4]},
    "right": {"initial_joints": [0, -0.55, 0, 0.75, 0, 1.26, 0]}}}],
  "obstacles": [{"radius": 0.05, "trajectory": {"type": "static", "position": [3, 3, 3]}}]
})";

void expect_bodies_at_fk(const OdeWorld& w, const Scenario& sc, int arm, double tol_m) {
  const ArmModel m = world_arm_model(sc, arm);
  ArmData d;
  forward_kinematics(m, d, w.q(arm));
  for (int b = 0; b < kNumJoints; ++b) {
    const Pose p = w.body_pose(arm, b);
    EXPECT_LT((p.p - d.body[static_cast<std::size_t>(b)].p).norm(), tol_m) << "arm " << arm << " body " << b;
    EXPECT_LT((p.R - d.body[static_cast<std::size_t>(b)].R).norm(), 10 * tol_m) << "arm " << arm << " body " << b;
  }
}

TEST(OdeWorld, StartsAtTheInitialJointsWhereFkSays) {
  const Scenario sc = parse_scenario(kScenario, "ode.json");
  OdeWorld w(sc, 0.001);
  EXPECT_LT((w.q(0) - sc.robots[0].arms[0].initial_rad).norm(), 1e-12);
  expect_bodies_at_fk(w, sc, 0, 1e-9);
  expect_bodies_at_fk(w, sc, 1, 1e-9);
}

TEST(OdeWorld, ServoReachesASetpointAndGravityIsCompensated) {
  const Scenario sc = parse_scenario(kScenario, "ode.json");
  OdeWorld w(sc, 0.001);
  const JointVector q0 = w.q(0);
  JointVector goal = q0;
  goal(1) += 0.3;  // shoulder pitch: gravity's hardest joint
  goal(3) -= 0.2;
  double t = 0.0;
  const int steps = 60;  // 0.6 s; the moves take 0.3 s at the limits
  for (int k = 0; k < steps; ++k) {
    drive::Setpoint sp;
    const double a = std::min(1.0, static_cast<double>(k + 1) / 30.0), b = std::min(1.0, static_cast<double>(k) / 30.0);
    sp.q_from = q0 + b * (goal - q0);
    sp.q_to = q0 + a * (goal - q0);
    sp.moving = true;
    w.set_setpoint(0, sp);
    w.advance(t, 0.01);
    t += 0.01;
  }
  EXPECT_LT((w.q(0) - goal).cwiseAbs().maxCoeff(), 2e-3);
  expect_bodies_at_fk(w, sc, 0, 1e-4);  // ODE's joints stay assembled
  // The right arm had no setpoint change: it must not sag under gravity.
  EXPECT_LT((w.q(1) - sc.robots[0].arms[1].initial_rad).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_EQ(w.contacts().contact_steps, 0);
}

TEST(OdeWorld, ReportsAnObstacleInsideTheForearm) {
  std::string text = kScenario;
  // Place the obstacle on the right arm's lower forearm (body 5).
  const Scenario probe = parse_scenario(kScenario, "ode.json");
  const ArmModel m = world_arm_model(probe, 1);
  ArmData d;
  forward_kinematics(m, d, probe.robots[0].arms[1].initial_rad);
  const Eigen::Vector3d at = d.body[5].p;
  const std::string from = "[3, 3, 3]";
  text.replace(text.find(from), from.size(),
               "[" + std::to_string(at.x()) + ", " + std::to_string(at.y()) + ", " + std::to_string(at.z()) + "]");
  const Scenario sc = parse_scenario(text, "ode.json");
  OdeWorld w(sc, 0.001);
  w.advance(0.0, 0.01);
  EXPECT_EQ(w.contacts().contact_steps, 10);
  EXPECT_GT(w.contacts().pairs_by_kind[static_cast<int>(ContactKind::kArmObstacle)], 0);
  ASSERT_FALSE(w.contacts().first.empty());
  EXPECT_EQ(w.contacts().first[0].arm, 1);
}

}  // namespace
}  // namespace cfk::sim
