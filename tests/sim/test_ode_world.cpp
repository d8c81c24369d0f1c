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
    sp.qd_ff_radps = (sp.q_to - sp.q_from) / 0.01;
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

TEST(OdeWorld, TheServoFollowsTheCommandedVelocityNotTheCountsOfItsSetpoints) {
  // A joint commanded at 0.004 rad/s at 100 Hz: its setpoints, in the protocol's 1e-4 rad counts,
  // step by 0, 1, 0, 0, 1 ... counts (0 or 0.01 rad/s as a slope). The servo, proportional towards
  // those setpoints, still follows their steps in part, but never backwards.
  const Scenario sc = parse_scenario(kScenario, "ode.json");
  OdeWorld w(sc, 0.001);
  const JointVector q0 = w.q(0);
  constexpr double kSpeed_radps = 0.004, kPeriod_s = 0.01, kCount_rad = 1e-4;
  auto counts = [&](int k) { return std::nearbyint((q0(3) + kSpeed_radps * kPeriod_s * k) / kCount_rad) * kCount_rad; };
  double t = 0.0, lo = 1e9, hi = -1e9;
  for (int k = 0; k < 100; ++k) {
    drive::Setpoint sp;
    sp.q_from = q0;
    sp.q_to = q0;
    sp.q_from(3) = counts(k);
    sp.q_to(3) = counts(k + 1);
    sp.qd_ff_radps(3) = kSpeed_radps;
    sp.moving = true;
    const double before = w.q(0)(3);
    w.set_setpoint(0, sp);
    w.advance(t, kPeriod_s);
    t += kPeriod_s;
    if (k < 20) continue;  // settled
    const double v = (w.q(0)(3) - before) / kPeriod_s;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  // Measured 2026-12-21: 0.00006-0.0078 rad/s; with the counts' slope as feed-forward -0.00095-0.011
  // (backwards in some periods, a count's 0.01 rad/s and the servo's overshoot in others).
  EXPECT_GT(lo, 0.0) << "the elbow's speed in a period, lowest: never backwards";
  EXPECT_LT(hi, 0.009) << "the elbow's speed in a period, highest: below a count a period";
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
