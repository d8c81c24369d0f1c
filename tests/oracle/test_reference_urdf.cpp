// Extra: the project's Baxter URDF against Rethink's own (../shared/reference/baxter.urdf, not
// part of the repository). Skipped, and reported as skipped, when that file is not there.

#include <cstdio>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <kdl/chainfksolverpos_recursive.hpp>

#include "support/fixtures.hpp"
#include "support/kdl_oracle.hpp"

namespace cfk {
namespace {

constexpr const char* kReferenceUrdf = CFK_SOURCE_DIR "/../shared/reference/baxter.urdf";

TEST(ReferenceUrdf, ArmChainsMatchRethinksFile) {
  if (!std::ifstream(kReferenceUrdf)) GTEST_SKIP() << kReferenceUrdf << " is not there";
  const char* tips[2] = {"left_gripper", "right_gripper"};
  for (int arm = 0; arm < 2; ++arm) {
    KDL::Chain reference;
    ASSERT_TRUE(test::kdl_chain_from_urdf(kReferenceUrdf, "base", tips[arm], reference));
    ASSERT_EQ(reference.getNrOfJoints(), static_cast<unsigned>(kNumJoints));
    KDL::ChainFkSolverPos_recursive fk(reference);
    const ArmModel model = test::baxter_arm(arm);
    std::mt19937_64 rng(4000);
    double worst = 0.0;
    for (int sample = 0; sample < 10000; ++sample) {
      const JointVector q = test::random_within_limits(model, rng);
      KDL::JntArray jq(kNumJoints);
      for (int i = 0; i < kNumJoints; ++i) jq(static_cast<unsigned>(i)) = q(i);
      KDL::Frame f;
      ASSERT_GE(fk.JntToCart(jq, f), 0);
      ArmData data;
      forward_kinematics(model, data, q);
      worst = std::max(worst, (data.tool.p - Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z())).norm());
    }
    EXPECT_LT(worst, 1e-12) << "arm " << arm;
    std::printf("arm %d vs Rethink's URDF: worst tool difference %.3g m\n", arm, worst);
  }
}

}  // namespace
}  // namespace cfk
