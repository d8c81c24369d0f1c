// cfk-model-report: what tools/demo prints today. The generated Baxter model (joints, limits,
// bodies), forward kinematics at the zero and SDK neutral poses, and a check of cfk's FK against
// KDL reading the same URDF.

#include <cstdio>
#include <random>

#include <kdl/chainfksolverpos_recursive.hpp>

#include "support/fixtures.hpp"
#include "support/kdl_oracle.hpp"

namespace {

using namespace cfk;

void print_pose(const char* label, const Pose& pose) {
  const Eigen::Quaterniond q(pose.R);
  std::printf("    %-8s p = (%+.5f, %+.5f, %+.5f) m   q(xyzw) = (%+.4f, %+.4f, %+.4f, %+.4f)\n", label, pose.p.x(),
              pose.p.y(), pose.p.z(), q.x(), q.y(), q.z(), q.w());
}

double worst_fk_difference_vs_kdl(const ArmModel& model, const char* tip, int samples) {
  KDL::Chain chain;
  if (!test::kdl_chain_from_urdf(test::baxter_urdf_path(), "base", tip, chain)) return -1.0;
  KDL::ChainFkSolverPos_recursive fk(chain);
  std::mt19937_64 rng(7);
  double worst = 0.0;
  for (int s = 0; s < samples; ++s) {
    const JointVector q = test::random_within_limits(model, rng);
    KDL::JntArray jq(kNumJoints);
    for (int i = 0; i < kNumJoints; ++i) jq(static_cast<unsigned>(i)) = q(i);
    KDL::Frame f;
    if (fk.JntToCart(jq, f) < 0) return -1.0;
    ArmData data;
    forward_kinematics(model, data, q);
    worst = std::max(worst, (data.tool.p - Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z())).norm());
  }
  return worst;
}

}  // namespace

int main() {
  const RobotTable& robot = generated::kBaxter;
  std::printf("cfk model '%s' (generated from codegen/models/baxter.urdf, SHA-256 %.16s...)\n", robot.name,
              generated::kBaxterSourceSha256);
  std::printf("  static collision primitives: %d (torso, pedestal, head)\n\n", robot.num_static_primitives);

  JointVector neutral;
  neutral << 0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0;  // baxter_interface move_to_neutral
  bool ok = true;
  for (int a = 0; a < kMaxArmsPerRobot; ++a) {
    const ArmTable& arm = robot.arms[static_cast<unsigned>(a)];
    const ArmModel model = test::baxter_arm(a);
    std::printf("  arm '%s': %s -> %s\n", arm.name, arm.base_link, arm.tip_link);
    std::printf("    %-9s %9s %9s %9s %8s   %-22s %8s %5s\n", "joint", "lower", "upper", "vel", "effort", "body",
                "mass", "prims");
    double total_mass = 0.0;
    for (int k = 0; k < kNumJoints; ++k) {
      const JointTable& j = arm.joints[static_cast<unsigned>(k)];
      const BodyTable& b = arm.bodies[static_cast<unsigned>(k)];
      total_mass += b.inertia.mass_kg;
      std::printf("    %-9s %+9.4f %+9.4f %9.2f %8.1f   %-22s %8.4f %5d\n", j.name, j.lower_rad, j.upper_rad,
                  j.velocity_radps, j.effort_nm, b.link, b.inertia.mass_kg, b.num_primitives);
    }
    std::printf("    arm mass %.4f kg\n", total_mass);
    ArmData data;
    forward_kinematics(model, data, JointVector::Zero());
    print_pose("zero", data.tool);
    forward_kinematics(model, data, neutral);
    print_pose("neutral", data.tool);
    const double worst = worst_fk_difference_vs_kdl(model, arm.tip_link, 10000);
    const bool pass = worst >= 0.0 && worst < 1e-12;
    ok = ok && pass;
    std::printf("    FK vs KDL over 10000 random configurations: worst tool difference %.2e m  [%s]\n\n", worst,
                pass ? "ok" : "FAIL");
  }
  return ok ? 0 : 1;
}
