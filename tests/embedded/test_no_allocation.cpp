// The kinematics core allocates nothing: FK and all Jacobians over 10,000 configurations run
// under a counting allocator. A positive control proves the counter sees allocations.

#include <cstdlib>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "support/counting_allocator.hpp"
#include "support/fixtures.hpp"

namespace cfk {
namespace {

TEST(NoAllocation, CounterSeesAllocations) {
  test::CountingScope scope;
  std::vector<int>* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(test::allocations_counted(), 2u);
  if (test::counts_malloc()) {
    void* volatile p = std::malloc(16);
    std::free(p);
    EXPECT_GE(test::allocations_counted(), 3u);
  }
}

TEST(NoAllocation, KinematicsAllocatesNothing) {
  const ArmModel models[2] = {test::baxter_arm(0), test::baxter_arm(1)};
  std::mt19937_64 rng(5);
  std::vector<JointVector> configs;
  for (int i = 0; i < 10000; ++i) configs.push_back(test::random_within_limits(models[i % 2], rng));

  double sink = 0.0;
  {
    test::CountingScope scope;
    ArmData data;
    Jacobian6 J6;
    Jacobian3 J3;
    for (int i = 0; i < 10000; ++i) {
      const ArmModel& model = models[i % 2];
      forward_kinematics(model, data, configs[static_cast<std::size_t>(i)]);
      tool_jacobian(data, J6);
      if (point_jacobian(data, i % kNumJoints, Eigen::Vector3d(0.01, 0.02, 0.03), J3) != KinematicsStatus::kOk) {
        sink += 1e9;
      }
      sink += J6.sum() + J3.sum() + data.tool.p.sum();
    }
    EXPECT_EQ(test::allocations_counted(), 0u);
  }
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace cfk
