// cfk-ik-digest: solves a fixed set of IK problems (both arms, every mode, random and tracking)
// and prints every result bit for bit (hexadecimal floats). The parity test runs it natively and
// on the cross targets and requires identical output.

#include <cstdio>

#include "ik/ik.hpp"
#include "math/random.hpp"
#include "support/fixtures.hpp"

namespace {

using namespace cfk;

void print(const char* tag, int i, const ik::Result& r, const ArmData& fk) {
  std::printf("%s %d %d %d %d %a", tag, i, static_cast<int>(r.status), r.iterations, r.solutions, r.error);
  for (int j = 0; j < kNumJoints; ++j) std::printf(" %a", r.q(j));
  for (int j = 0; j < 3; ++j) std::printf(" %a", fk.tool.p(j));
  std::printf("\n");
}

}  // namespace

int main() {
  for (int arm = 0; arm < 2; ++arm) {
    const ArmModel model = test::baxter_arm(arm);
    Random rng(1234 + static_cast<unsigned>(arm));
    JointVector previous = joint_midpoint(model);
    for (int i = 0; i < 120; ++i) {
      JointVector q;
      for (int j = 0; j < kNumJoints; ++j) q(j) = rng.uniform(model.lower_rad(j), model.upper_rad(j));
      ArmData data;
      forward_kinematics(model, data, q);
      const ik::Target target{data.tool.p, Eigen::Quaterniond(data.tool.R).normalized()};
      ik::Options options;
      options.mode = i % 20 == 1 ? ik::Mode::kDistance : i % 20 == 2 ? ik::Mode::kManipulability : ik::Mode::kSpeed;
      options.random_seed = static_cast<std::uint64_t>(i);
      const ik::Result r = ik::solve(model, target, i % 3 == 0 ? previous : joint_midpoint(model), options);
      forward_kinematics(model, data, r.q);
      print(arm == 0 ? "left" : "right", i, r, data);
      previous = r.q;
    }
  }
  return 0;
}
