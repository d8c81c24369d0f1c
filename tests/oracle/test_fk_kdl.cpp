// FK of every joint frame and the tool, and the tool Jacobian, against Orocos KDL (Debian's
// liborocos-kdl) reading the project's URDF: 10,000 random configurations per arm.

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

const char* const kTips[2] = {"left_gripper", "right_gripper"};

Eigen::Vector3d to_eigen(const KDL::Vector& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
Eigen::Matrix3d to_eigen(const KDL::Rotation& r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = r(i, j);
  }
  return m;
}

KDL::Chain oracle_chain(int arm) {
  KDL::Chain chain;
  EXPECT_TRUE(test::kdl_chain_from_urdf(test::baxter_urdf_path(), "base", kTips[arm], chain));
  return chain;
}

TEST(FkOracle, EveryFrameMatchesKdl) {
  for (int arm = 0; arm < 2; ++arm) {
    const ArmModel model = test::baxter_arm(arm);
    const KDL::Chain chain = oracle_chain(arm);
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
    EXPECT_LT(worst_p, kTolerance) << "arm " << arm;
    EXPECT_LT(worst_r, kTolerance) << "arm " << arm;
    std::printf("arm %d: %d configurations x 8 frames, worst %.3g m, %.3g rad\n", arm, kSamplesPerArm, worst_p,
                worst_r);
  }
}

TEST(FkOracle, ToolJacobianMatchesKdl) {
  for (int arm = 0; arm < 2; ++arm) {
    const ArmModel model = test::baxter_arm(arm);
    const KDL::Chain chain = oracle_chain(arm);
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
    EXPECT_LT(worst, kTolerance) << "arm " << arm;
    std::printf("arm %d: %d Jacobians, worst entry difference %.3g\n", arm, kSamplesPerArm, worst);
  }
}

#ifdef CFK_HAVE_KDL_PARSER
// The oracle chain builder agrees with kdl_parser, the reference URDF -> KDL converter.
TEST(FkOracle, OracleChainAgreesWithKdlParser) {
  KDL::Tree tree;
  ASSERT_TRUE(kdl_parser::treeFromFile(test::baxter_urdf_path(), tree));
  for (int arm = 0; arm < 2; ++arm) {
    KDL::Chain reference;
    ASSERT_TRUE(tree.getChain("base", kTips[arm], reference));
    const KDL::Chain ours = oracle_chain(arm);
    ASSERT_EQ(reference.getNrOfJoints(), ours.getNrOfJoints());
    KDL::ChainFkSolverPos_recursive a(reference), b(ours);
    std::mt19937_64 rng(3000);
    const ArmModel model = test::baxter_arm(arm);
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

}  // namespace
}  // namespace cfk
