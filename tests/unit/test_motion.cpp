// Motion-quality metrics (host_sim/run/motion.*) on signals with known answers: reversals,
// acceleration and jerk (RMS and max), travel, time to goal, and the arms combined.

#include <cmath>

#include <gtest/gtest.h>

#include "linux/record/motion.hpp"

namespace cfk::record {
namespace {

constexpr double kDt = 0.01;
constexpr double kPi = 3.14159265358979323846;

/// Feeds joint 0 with q(t), qd(t) (the other joints at rest) for `samples` periods from t = 0.
template <typename Q, typename Qd>
MotionSummary run(int samples, Q q_of, Qd qd_of, double goal_from_s = 1e9) {
  MotionMeter m(kDt);
  for (int k = 0; k < samples; ++k) {
    const double t = k * kDt;
    JointVector q = JointVector::Zero(), qd = JointVector::Zero();
    q(0) = q_of(t);
    qd(0) = qd_of(t);
    m.add(t, q, qd, t >= goal_from_s);
  }
  return m.summary();
}

TEST(Motion, ReversalsCountEverySignChangeInMotion) {
  // 1 Hz sine over 10 s, phase-shifted so no sample lies near zero: two reversals a period.
  const MotionSummary s = run(
      1001, [](double) { return 0.0; }, [](double t) { return std::sin(2 * kPi * t + 0.3); });
  EXPECT_EQ(s.reversals, 20);
  EXPECT_NEAR(s.reversals_per_joint_s, 20.0 / (kNumJoints * 10.0), 1e-12);
}

TEST(Motion, AStopBeforeGoingBackIsNotAReversal) {
  // Out at +0.5 rad/s for 1 s, at rest for 0.5 s, back at -0.5 rad/s.
  const MotionSummary s = run(
      300, [](double) { return 0.0; }, [](double t) { return t < 1.0 ? 0.5 : (t < 1.5 ? 0.0 : -0.5); });
  EXPECT_EQ(s.reversals, 0);
  // Below the reversal speed on one side: not counted either.
  const MotionSummary slow = run(
      300, [](double) { return 0.0; }, [](double t) { return t < 1.0 ? 0.5 : (t < 1.01 ? 5e-4 : -0.5); });
  EXPECT_EQ(slow.reversals, 0);
  // Straight through: counted.
  const MotionSummary flip = run(
      300, [](double) { return 0.0; }, [](double t) { return t < 1.0 ? 0.5 : -0.5; });
  EXPECT_EQ(flip.reversals, 1);
}

TEST(Motion, ConstantAccelerationHasNoJerk) {
  // qd = 2 t: acceleration 2 rad/s^2 on joint 0 (0 on the other six), jerk 0.
  const MotionSummary s = run(
      500, [](double t) { return t * t; }, [](double t) { return 2.0 * t; });
  EXPECT_NEAR(s.acceleration_max_radps2, 2.0, 1e-9);
  EXPECT_NEAR(s.acceleration_rms_radps2, std::sqrt(4.0 / kNumJoints), 1e-9);
  EXPECT_NEAR(s.jerk_max_radps3, 0.0, 1e-6);
  EXPECT_EQ(s.acceleration_samples, 499L * kNumJoints);
  EXPECT_EQ(s.jerk_samples, 498L * kNumJoints);
}

TEST(Motion, QuadraticVelocityHasConstantJerk) {
  // qd = 1.5 t^2: second differences of a quadratic are exact, jerk 3 rad/s^3 throughout.
  const MotionSummary s = run(
      400, [](double) { return 0.0; }, [](double t) { return 1.5 * t * t; });
  EXPECT_NEAR(s.jerk_max_radps3, 3.0, 1e-6);
  EXPECT_NEAR(s.jerk_rms_radps3, std::sqrt(9.0 / kNumJoints), 1e-6);
  EXPECT_NEAR(s.acceleration_max_radps2, 3.0 * 3.99 - 1.5 * kDt, 1e-6);  // (qd(3.99) - qd(3.98)) / dt
}

TEST(Motion, TravelIsThePathLength) {
  // q = 0.2 sin(2 pi t) over 3 s, its extremes on samples: 4 x 0.2 rad a period.
  const MotionSummary s = run(
      301, [](double t) { return 0.2 * std::sin(2 * kPi * t); }, [](double) { return 0.0; });
  EXPECT_NEAR(s.travel_rad, 3 * 0.8, 1e-9);
  EXPECT_NEAR(s.duration_s, 3.0, 1e-12);
}

TEST(Motion, TimeToGoalIsWhenTheFinalStayBegan) {
  MotionMeter m(kDt);
  for (int k = 0; k <= 500; ++k) {
    const double t = k * kDt;
    const bool at_goal = (t >= 1.0 && t < 2.0) || t >= 3.5;  // there, away again, back for good
    m.add(t, JointVector::Zero(), JointVector::Zero(), at_goal);
  }
  const MotionSummary s = m.summary();
  EXPECT_TRUE(s.goal_reached);
  EXPECT_NEAR(s.time_to_goal_s, 3.5, 1e-9);
  const MotionSummary never = run(
      100, [](double) { return 0.0; }, [](double) { return 0.0; });
  EXPECT_FALSE(never.goal_reached);
  EXPECT_TRUE(never.json()["time_to_goal_s"].is_null());
}

TEST(Motion, ArmsCombine) {
  const MotionSummary a = run(
      1001, [](double) { return 0.0; }, [](double t) { return std::sin(2 * kPi * t + 0.3); }, 2.0);
  const MotionSummary b = run(
      1001, [](double t) { return t * t; }, [](double t) { return 2.0 * t; }, 4.0);
  const MotionSummary both = MotionMeter::combine({a, b});
  EXPECT_EQ(both.joints, 2 * kNumJoints);
  EXPECT_EQ(both.reversals, a.reversals + b.reversals);
  EXPECT_NEAR(both.reversals_per_joint_s, 20.0 / (2 * kNumJoints * 10.0), 1e-12);
  EXPECT_NEAR(both.travel_rad, a.travel_rad + b.travel_rad, 1e-12);
  EXPECT_NEAR(both.acceleration_rms_radps2,
              std::sqrt((a.acceleration_rms_radps2 * a.acceleration_rms_radps2 +
                         b.acceleration_rms_radps2 * b.acceleration_rms_radps2) /
                        2),
              1e-12);
  EXPECT_DOUBLE_EQ(both.acceleration_max_radps2, std::max(a.acceleration_max_radps2, b.acceleration_max_radps2));
  EXPECT_TRUE(both.goal_reached);
  EXPECT_NEAR(both.time_to_goal_s, 4.0, 1e-9);
  const MotionSummary one_short =
      MotionMeter::combine({a, run(
                                   10, [](double) { return 0.0; }, [](double) { return 0.0; })});
  EXPECT_FALSE(one_short.goal_reached);
}

}  // namespace
}  // namespace cfk::record
