// Forward kinematics and Jacobians of the generated Baxter model, checked against the published
// zero-configuration table and against finite differences. The KDL comparison is in oracle/.

#include <array>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "support/fixtures.hpp"

namespace cfk {
namespace {

struct ZeroPoseRow {
  double x, y, z;     // joint frame origin in base (m)
  double ax, ay, az;  // joint z-axis in base
};

// Zero-configuration joint origins and axes of Baxter's arms, from the published kinematic
// tables (Baxter's published zero-pose frames, computed from Rethink's URDF). Facts, written in by hand.
constexpr std::array<ZeroPoseRow, 7> kLeftZero = {{
    {+0.06403, +0.25903, +0.12963, +0.00000, +0.00000, +1.00000},  // s0
    {+0.11282, +0.30782, +0.39998, -0.70711, +0.70711, +0.00000},  // s1
    {+0.18494, +0.37994, +0.39998, +0.70711, +0.70711, +0.00000},  // e0
    {+0.37050, +0.56550, +0.33098, -0.70711, +0.70711, +0.00000},  // e1
    {+0.44375, +0.63875, +0.33098, +0.70711, +0.70711, +0.00000},  // w0
    {+0.63516, +0.83017, +0.32098, -0.70711, +0.70711, +0.00000},  // w1
    {+0.71717, +0.91217, +0.32098, +0.70711, +0.70711, +0.00000},  // w2
}};
constexpr std::array<ZeroPoseRow, 7> kRightZero = {{
    {+0.06403, -0.25903, +0.12963, +0.00000, +0.00000, +1.00000},
    {+0.11282, -0.30782, +0.39998, +0.70711, +0.70711, +0.00000},
    {+0.18494, -0.37994, +0.39998, +0.70711, -0.70711, +0.00000},
    {+0.37050, -0.56550, +0.33098, +0.70711, +0.70711, +0.00000},
    {+0.44375, -0.63875, +0.33098, +0.70711, -0.70711, +0.00000},
    {+0.63516, -0.83017, +0.32098, +0.70711, +0.70711, +0.00000},
    {+0.71717, -0.91217, +0.32098, +0.70711, -0.70711, +0.00000},
}};
constexpr std::array<double, 3> kLeftMount = {+0.02465, +0.21965, +0.11859};
constexpr std::array<double, 3> kRightMount = {+0.02465, -0.21965, +0.11859};
constexpr std::array<double, 3> kLeftEndpoint = {+0.81514, +1.01014, +0.32098};
constexpr std::array<double, 3> kRightEndpoint = {+0.81514, -1.01014, +0.32098};
constexpr double kTableTolerance_m = 1e-4;  // the table is rounded to 1e-5

void expect_near3(const Eigen::Vector3d& v, double x, double y, double z, const char* what) {
  EXPECT_NEAR(v.x(), x, kTableTolerance_m) << what;
  EXPECT_NEAR(v.y(), y, kTableTolerance_m) << what;
  EXPECT_NEAR(v.z(), z, kTableTolerance_m) << what;
}

TEST(Kinematics, ZeroConfigurationMatchesPublishedTable) {
  for (int arm = 0; arm < 2; ++arm) {
    const ArmModel model = test::baxter_arm(arm);
    const auto& rows = arm == 0 ? kLeftZero : kRightZero;
    const auto& mount = arm == 0 ? kLeftMount : kRightMount;
    const auto& endpoint = arm == 0 ? kLeftEndpoint : kRightEndpoint;
    ArmData data;
    forward_kinematics(model, data, JointVector::Zero());
    expect_near3(model.mount.p, mount[0], mount[1], mount[2], "mount");
    for (int k = 0; k < kNumJoints; ++k) {
      const ZeroPoseRow& r = rows[static_cast<unsigned>(k)];
      SCOPED_TRACE(generated::kBaxter.arms[static_cast<unsigned>(arm)].joints[static_cast<unsigned>(k)].name);
      expect_near3(data.body[static_cast<unsigned>(k)].p, r.x, r.y, r.z, "joint origin");
      expect_near3(data.axis[static_cast<unsigned>(k)], r.ax, r.ay, r.az, "joint axis");
    }
    expect_near3(data.tool.p, endpoint[0], endpoint[1], endpoint[2], "endpoint");
  }
}

TEST(Kinematics, LimitsAndMidpointComeFromTheUrdf) {
  const ArmModel model = test::baxter_arm(1);
  EXPECT_DOUBLE_EQ(model.lower_rad(1), -2.147);
  EXPECT_DOUBLE_EQ(model.upper_rad(3), 2.618);
  EXPECT_DOUBLE_EQ(model.velocity_limit_radps(0), 1.5);
  EXPECT_DOUBLE_EQ(model.velocity_limit_radps(6), 4.0);
  EXPECT_DOUBLE_EQ(model.effort_limit_nm(1), 100.0);
  EXPECT_TRUE(within_limits(model, joint_midpoint(model)));
  JointVector q = joint_midpoint(model);
  q(3) = 2.7;
  EXPECT_FALSE(within_limits(model, q));
}

/// Angular difference of two rotations as a vector: log(R_b R_a^T) for small differences.
Eigen::Vector3d rotation_difference(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d d = b * a.transpose();
  const Eigen::Vector3d s(d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1));
  const double sin_angle = 0.5 * s.norm();
  const double angle = std::atan2(sin_angle, 0.5 * (d.trace() - 1.0));
  return sin_angle < 1e-15 ? Eigen::Vector3d(0.5 * s) : Eigen::Vector3d(angle / sin_angle * 0.5 * s);
}

TEST(Kinematics, ToolJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(11);
  constexpr double h = 1e-6;
  for (int arm = 0; arm < 2; ++arm) {
    const ArmModel model = test::baxter_arm(arm);
    for (int sample = 0; sample < 500; ++sample) {
      const JointVector q = test::random_within_limits(model, rng);
      ArmData data;
      forward_kinematics(model, data, q);
      Jacobian6 J;
      tool_jacobian(data, J);
      for (int k = 0; k < kNumJoints; ++k) {
        ArmData plus, minus;
        JointVector qp = q, qm = q;
        qp(k) += h;
        qm(k) -= h;
        forward_kinematics(model, plus, qp);
        forward_kinematics(model, minus, qm);
        const Eigen::Vector3d v = (plus.tool.p - minus.tool.p) / (2 * h);
        const Eigen::Vector3d w = rotation_difference(minus.tool.R, plus.tool.R) / (2 * h);
        EXPECT_LT((J.block<3, 1>(0, k) - v).cwiseAbs().maxCoeff(), 1e-6) << "arm " << arm << " joint " << k;
        EXPECT_LT((J.block<3, 1>(3, k) - w).cwiseAbs().maxCoeff(), 1e-6) << "arm " << arm << " joint " << k;
      }
    }
  }
}

TEST(Kinematics, PointJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> offset(-0.2, 0.2);
  std::uniform_int_distribution<int> pick_body(0, kNumJoints - 1);
  constexpr double h = 1e-6;
  const ArmModel model = test::baxter_arm(0);
  for (int sample = 0; sample < 2000; ++sample) {
    const JointVector q = test::random_within_limits(model, rng);
    const int body = pick_body(rng);
    const Eigen::Vector3d point(offset(rng), offset(rng), offset(rng));
    ArmData data;
    forward_kinematics(model, data, q);
    Jacobian3 J;
    ASSERT_EQ(point_jacobian(data, body, point, J), KinematicsStatus::kOk);
    for (int k = 0; k < kNumJoints; ++k) {
      ArmData plus, minus;
      JointVector qp = q, qm = q;
      qp(k) += h;
      qm(k) -= h;
      forward_kinematics(model, plus, qp);
      forward_kinematics(model, minus, qm);
      const Eigen::Vector3d v = (transform_point(plus.body[static_cast<unsigned>(body)], point) -
                                 transform_point(minus.body[static_cast<unsigned>(body)], point)) /
                                (2 * h);
      EXPECT_LT((J.col(k) - v).cwiseAbs().maxCoeff(), 1e-6) << "body " << body << " joint " << k;
      if (k > body) EXPECT_EQ(J.col(k).norm(), 0.0);
    }
  }
}

TEST(Kinematics, BodyVelocitiesGiveEveryPointsJacobianTimesQd) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> offset(-0.2, 0.2), speed(-1.5, 1.5);
  const ArmModel model = test::baxter_arm(1);
  for (int sample = 0; sample < 2000; ++sample) {
    const JointVector q = test::random_within_limits(model, rng);
    JointVector qd;
    for (int k = 0; k < kNumJoints; ++k) qd(k) = speed(rng);
    ArmData data;
    forward_kinematics(model, data, q);
    ArmVelocity velocity;
    body_velocities(data, qd, velocity);
    for (int body = 0; body < kNumJoints; ++body) {
      const Eigen::Vector3d point = transform_point(data.body[static_cast<unsigned>(body)],
                                                    Eigen::Vector3d(offset(rng), offset(rng), offset(rng)));
      Jacobian3 J;
      ASSERT_EQ(point_jacobian_world(data, body, point, J), KinematicsStatus::kOk);
      EXPECT_LT((point_velocity(data, velocity, body, point) - J * qd).cwiseAbs().maxCoeff(), 1e-13) << "body " << body;
    }
  }
}

TEST(Kinematics, ToolJacobianEqualsPointJacobianOfTheToolOrigin) {
  const ArmModel model = test::baxter_arm(1);
  std::mt19937_64 rng(13);
  const JointVector q = test::random_within_limits(model, rng);
  ArmData data;
  forward_kinematics(model, data, q);
  Jacobian6 J6;
  Jacobian3 J3;
  tool_jacobian(data, J6);
  ASSERT_EQ(point_jacobian(data, kNumJoints - 1, model.tool.p, J3), KinematicsStatus::kOk);
  EXPECT_LT((J6.topRows<3>() - J3).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Kinematics, PointJacobianRejectsABodyOutOfRange) {
  const ArmModel model = test::baxter_arm(0);
  ArmData data;
  forward_kinematics(model, data, JointVector::Zero());
  Jacobian3 J = Jacobian3::Constant(7.0);
  EXPECT_EQ(point_jacobian(data, -1, Eigen::Vector3d::Zero(), J), KinematicsStatus::kBadBodyIndex);
  EXPECT_EQ(point_jacobian(data, kNumJoints, Eigen::Vector3d::Zero(), J), KinematicsStatus::kBadBodyIndex);
  EXPECT_EQ(J, Jacobian3::Constant(7.0)) << "a rejected call must not write its output";
}

TEST(Kinematics, GeneralAxisPathAgreesWithTheZAxisFastPath) {
  const ArmModel fast = test::baxter_arm(0);
  ArmModel general = fast;
  general.axis_is_z.fill(false);
  std::mt19937_64 rng(14);
  for (int sample = 0; sample < 1000; ++sample) {
    const JointVector q = test::random_within_limits(fast, rng);
    ArmData a, b;
    forward_kinematics(fast, a, q);
    forward_kinematics(general, b, q);
    EXPECT_LT((a.tool.p - b.tool.p).norm(), 1e-14);
    EXPECT_LT((a.tool.R - b.tool.R).cwiseAbs().maxCoeff(), 1e-14);
  }
}

ArmTable good_table() { return generated::kBaxter.arms[0]; }

TEST(Model, RejectsBrokenTables) {
  ArmModel out;
  ArmTable t = good_table();
  EXPECT_EQ(make_arm_model(t, out), ModelStatus::kOk);

  t = good_table();
  t.joints[2].axis = {0.0, 0.0, 2.0};
  EXPECT_EQ(make_arm_model(t, out), ModelStatus::kAxisNotUnit);

  t = good_table();
  t.joints[3].lower_rad = t.joints[3].upper_rad;
  EXPECT_EQ(make_arm_model(t, out), ModelStatus::kBadLimits);

  t = good_table();
  t.joints[4].velocity_radps = 0.0;
  EXPECT_EQ(make_arm_model(t, out), ModelStatus::kBadLimits);

  t = good_table();
  t.joints[1].origin.translation_m[0] = std::nan("");
  EXPECT_EQ(make_arm_model(t, out), ModelStatus::kNonFinite);

  t = good_table();
  t.tool.rotation[0] = 2.0;
  EXPECT_EQ(make_arm_model(t, out), ModelStatus::kNotARotation);

  t = good_table();
  t.mount.rotation = {1, 0, 0, 0, 1, 0, 0, 0, -1};  // a reflection
  EXPECT_EQ(make_arm_model(t, out), ModelStatus::kNotARotation);
}

}  // namespace
}  // namespace cfk
