// FK of every joint frame and the tool, and the tool Jacobian, against Orocos KDL (Debian's
// liborocos-kdl) reading the project's URDFs: 10,000 random configurations per arm of every robot
// type. And each model against its maker's published table: Franka's modified DH parameters for
// the Panda (every frame, at zero and at random joints), KUKA's joint offsets for the iiwa 14 (the
// joint frames at zero, where the arm stands upright).

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include "support/fixtures.hpp"
#include "support/kdl_oracle.hpp"

#ifdef CFK_HAVE_KDL_PARSER
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#endif

namespace cfk {
namespace {

constexpr int kSamplesPerArm = 10000;
constexpr double kTolerance = 1e-12;  // m and rad

constexpr double kPublishedTolerance = 1e-6;  // m and rad

/// Every arm of every robot type the firmware is built with.
struct TypeArm {
  RobotType type;
  int arm;
};
std::vector<TypeArm> every_arm() {
  std::vector<TypeArm> out;
  for (int t = 0; t < kNumRobotTypes; ++t) {
    for (int a = 0; a < robot_model(robot_type_at(t)).robot->num_arms; ++a) out.push_back({robot_type_at(t), a});
  }
  return out;
}
std::string label(const TypeArm& ta) {
  return std::string(to_string(ta.type)) + " " + robot_model(ta.type).robot->arms[static_cast<unsigned>(ta.arm)].name;
}

Eigen::Vector3d to_eigen(const KDL::Vector& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
Eigen::Matrix3d to_eigen(const KDL::Rotation& r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = r(i, j);
  }
  return m;
}

KDL::Chain oracle_chain(const TypeArm& ta) {
  const ArmTable& table = robot_model(ta.type).robot->arms[static_cast<unsigned>(ta.arm)];
  KDL::Chain chain;
  EXPECT_TRUE(test::kdl_chain_from_urdf(test::urdf_path(ta.type), table.base_link, table.tip_link, chain));
  return chain;
}

TEST(FkOracle, EveryFrameMatchesKdl) {
  for (const TypeArm& ta : every_arm()) {
    const int arm = ta.arm;
    SCOPED_TRACE(label(ta));
    const ArmModel model = test::arm_model(ta.type, arm);
    const KDL::Chain chain = oracle_chain(ta);
    ASSERT_EQ(chain.getNrOfJoints(), static_cast<unsigned>(kNumJoints));
    std::vector<int> revolute_segment;  // segment index of each revolute joint
    for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
      if (chain.getSegment(s).getJoint().getType() != KDL::Joint::None) revolute_segment.push_back(static_cast<int>(s));
    }
    KDL::ChainFkSolverPos_recursive fk(chain);
    std::mt19937_64 rng(1000 + static_cast<unsigned>(arm));
    double worst_p = 0.0, worst_r = 0.0;
    for (int sample = 0; sample < kSamplesPerArm; ++sample) {
      const JointVector q = test::random_within_limits(model, rng);
      KDL::JntArray jq(kNumJoints);
      for (int i = 0; i < kNumJoints; ++i) jq(static_cast<unsigned>(i)) = q(i);
      ArmData data;
      forward_kinematics(model, data, q);
      for (int k = 0; k <= kNumJoints; ++k) {
        KDL::Frame f;
        const int segments = k < kNumJoints ? revolute_segment[static_cast<unsigned>(k)] + 1 : -1;
        ASSERT_GE(fk.JntToCart(jq, f, segments), 0);
        const Pose& ours = k < kNumJoints ? data.body[static_cast<unsigned>(k)] : data.tool;
        worst_p = std::max(worst_p, (ours.p - to_eigen(f.p)).norm());
        worst_r = std::max(worst_r, test::rotation_angle_between(ours.R, to_eigen(f.M)));
      }
    }
    EXPECT_LT(worst_p, kTolerance);
    EXPECT_LT(worst_r, kTolerance);
    std::printf("%s: %d configurations x 8 frames, worst %.3g m, %.3g rad\n", label(ta).c_str(), kSamplesPerArm,
                worst_p, worst_r);
  }
}

TEST(FkOracle, ToolJacobianMatchesKdl) {
  for (const TypeArm& ta : every_arm()) {
    const int arm = ta.arm;
    SCOPED_TRACE(label(ta));
    const ArmModel model = test::arm_model(ta.type, arm);
    const KDL::Chain chain = oracle_chain(ta);
    KDL::ChainJntToJacSolver jac_solver(chain);
    std::mt19937_64 rng(2000 + static_cast<unsigned>(arm));
    double worst = 0.0;
    for (int sample = 0; sample < kSamplesPerArm; ++sample) {
      const JointVector q = test::random_within_limits(model, rng);
      KDL::JntArray jq(kNumJoints);
      for (int i = 0; i < kNumJoints; ++i) jq(static_cast<unsigned>(i)) = q(i);
      KDL::Jacobian kdl_J(kNumJoints);
      ASSERT_GE(jac_solver.JntToJac(jq, kdl_J), 0);
      ArmData data;
      forward_kinematics(model, data, q);
      Jacobian6 J;
      tool_jacobian(data, J);
      worst = std::max(worst, (J - kdl_J.data).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst, kTolerance);
    std::printf("%s: %d Jacobians, worst entry difference %.3g\n", label(ta).c_str(), kSamplesPerArm, worst);
  }
}

#ifdef CFK_HAVE_KDL_PARSER
// The oracle chain builder agrees with kdl_parser, the reference URDF -> KDL converter.
TEST(FkOracle, OracleChainAgreesWithKdlParser) {
  for (const TypeArm& ta : every_arm()) {
    const int arm = ta.arm;
    SCOPED_TRACE(label(ta));
    KDL::Tree tree;
    ASSERT_TRUE(kdl_parser::treeFromFile(test::urdf_path(ta.type), tree));
    const ArmTable& table = robot_model(ta.type).robot->arms[static_cast<unsigned>(arm)];
    KDL::Chain reference;
    ASSERT_TRUE(tree.getChain(table.base_link, table.tip_link, reference));
    const KDL::Chain ours = oracle_chain(ta);
    ASSERT_EQ(reference.getNrOfJoints(), ours.getNrOfJoints());
    KDL::ChainFkSolverPos_recursive a(reference), b(ours);
    std::mt19937_64 rng(3000);
    const ArmModel model = test::arm_model(ta.type, arm);
    for (int sample = 0; sample < 1000; ++sample) {
      const JointVector q = test::random_within_limits(model, rng);
      KDL::JntArray jq(kNumJoints);
      for (int i = 0; i < kNumJoints; ++i) jq(static_cast<unsigned>(i)) = q(i);
      KDL::Frame fa, fb;
      ASSERT_GE(a.JntToCart(jq, fa), 0);
      ASSERT_GE(b.JntToCart(jq, fb), 0);
      EXPECT_TRUE(KDL::Equal(fa, fb, 1e-14));
    }
  }
}
#endif

Pose rot_x(double a) {
  Pose t;
  t.R = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
  t.p.setZero();
  return t;
}
Pose rot_z(double a) {
  Pose t;
  t.R = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.p.setZero();
  return t;
}
Pose shift(double x, double y, double z) {
  Pose t;
  t.R.setIdentity();
  t.p = Eigen::Vector3d(x, y, z);
  return t;
}

// Franka's published modified-DH table (Craig: a and alpha of row i are a_{i-1}, alpha_{i-1}):
// frame i = frame i-1 * RotX(alpha) * TransX(a) * RotZ(q_i) * TransZ(d); the flange 0.107 m along
// frame 7's z; the Franka Hand's TCP 0.1034 m past it, turned -45 deg.
TEST(PublishedTables, PandaFramesFollowFrankasDhTable) {
  constexpr double kPi = 3.14159265358979323846;
  const double a[kNumJoints] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[kNumJoints] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[kNumJoints] = {0, -kPi / 2, kPi / 2, kPi / 2, -kPi / 2, kPi / 2, kPi / 2};
  const ArmModel model = test::arm_model(RobotType::kPanda, 0);
  std::mt19937_64 rng(4000);
  double worst_p = 0.0, worst_r = 0.0;
  for (int sample = 0; sample <= kSamplesPerArm; ++sample) {
    const JointVector q = sample == 0 ? JointVector::Zero() : test::random_within_limits(model, rng);
    ArmData data;
    forward_kinematics(model, data, q);
    Pose frame = shift(0, 0, 0);
    for (int i = 0; i < kNumJoints; ++i) {
      frame = frame * rot_x(alpha[i]) * shift(a[i], 0, 0) * rot_z(q(i)) * shift(0, 0, d[i]);
      worst_p = std::max(worst_p, (data.body[static_cast<unsigned>(i)].p - frame.p).norm());
      worst_r = std::max(worst_r, test::rotation_angle_between(data.body[static_cast<unsigned>(i)].R, frame.R));
    }
    const Pose tcp = frame * shift(0, 0, 0.107) * rot_z(-kPi / 4) * shift(0, 0, 0.1034);
    worst_p = std::max(worst_p, (data.tool.p - tcp.p).norm());
    worst_r = std::max(worst_r, test::rotation_angle_between(data.tool.R, tcp.R));
  }
  EXPECT_LT(worst_p, kPublishedTolerance);
  EXPECT_LT(worst_r, kPublishedTolerance);
  std::printf("panda vs Franka's DH table: %d configurations x 8 frames, worst %.3g m, %.3g rad\n", kSamplesPerArm + 1,
              worst_p, worst_r);
}

// KUKA's LBR iiwa 14 R820 data sheet: joint offsets 0.1575 0.2025 0.2045 0.2155 0.1845 0.2155
// 0.081 m along the upright arm, the flange 0.045 m past A7; A1 A3 A5 A7 along the arm (z),
// A2 A4 A6 across it (A2 positive tilting the arm towards +x, so about +y; A4 about -y, A6 +y).
TEST(PublishedTables, Iiwa14ZeroFramesFollowKukasOffsets) {
  const double offsets[kNumJoints] = {0.1575, 0.2025, 0.2045, 0.2155, 0.1845, 0.2155, 0.081};
  const Eigen::Vector3d axes[kNumJoints] = {
      Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY(),
      Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  const ArmModel model = test::arm_model(RobotType::kIiwa14, 0);
  ArmData data;
  forward_kinematics(model, data, JointVector::Zero());
  double height = 0.0, worst_p = 0.0, worst_axis = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    height += offsets[i];
    const Pose& body = data.body[static_cast<unsigned>(i)];
    worst_p = std::max(worst_p, (body.p - Eigen::Vector3d(0, 0, height)).norm());
    worst_axis = std::max(worst_axis, (body.R.col(2) - axes[i]).norm());
  }
  // The tool point: 0.045 m flange, then the model's own 0.12 m gripper (not KUKA's).
  worst_p = std::max(worst_p, (data.tool.p - Eigen::Vector3d(0, 0, height + 0.045 + 0.12)).norm());
  EXPECT_LT(worst_p, kPublishedTolerance);
  EXPECT_LT(worst_axis, kPublishedTolerance);
  std::printf("iiwa14 vs KUKA's offsets at zero: worst %.3g m, axes %.3g\n", worst_p, worst_axis);
}

}  // namespace
}  // namespace cfk
