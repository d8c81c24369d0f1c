// The generated sphere sets of every robot type enclose the collision geometry they stand for:
// points sampled on every arm body's primitives (and the base-fixed ones) lie inside a sphere of
// the same body. Also reports how much volume each set adds over the cylinders (Monte Carlo, fixed seed).

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "support/fixtures.hpp"

namespace cfk {
namespace {

/// Both sphere sets of a robot type.
std::vector<const SphereSetTable*> sets_of(RobotType type) {
  return {robot_model(type).paper_spheres, robot_model(type).tight_spheres};
}

/// Points on the surface of a primitive (in the frame its pose is given in).
std::vector<Eigen::Vector3d> surface_points(const PrimitiveTable& p, std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Pose pose = pose_from_table(p.pose);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d local;
    const double phi = 6.283185307179586 * u(rng);
    if (p.kind == PrimitiveKind::kCylinder) {
      const double r = p.size_m[0], half = 0.5 * p.size_m[1];
      switch (i % 4) {
        case 0:
          local = Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), half * (2 * u(rng) - 1));
          break;  // side
        case 1:
          local = Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), (i % 8 < 4) ? half : -half);
          break;  // rims
        default: {
          const double rho = r * std::sqrt(u(rng));
          local = Eigen::Vector3d(rho * std::cos(phi), rho * std::sin(phi), i % 2 ? half : -half);  // caps
        }
      }
    } else if (p.kind == PrimitiveKind::kSphere) {
      const double z = 2 * u(rng) - 1;
      const double s = std::sqrt(1 - z * z);
      local = p.size_m[0] * Eigen::Vector3d(s * std::cos(phi), s * std::sin(phi), z);
    } else {
      local = Eigen::Vector3d((u(rng) - 0.5) * p.size_m[0], (u(rng) - 0.5) * p.size_m[1], (u(rng) - 0.5) * p.size_m[2]);
      local(i % 3) = (i % 2 ? 0.5 : -0.5) * p.size_m[static_cast<unsigned>(i % 3)];  // a face
    }
    out.push_back(transform_point(pose, local));
  }
  return out;
}

bool covered(const Eigen::Vector3d& x, const SphereTable* spheres, int n, int body) {
  for (int i = 0; i < n; ++i) {
    if (spheres[i].body == body && (x - vector_from_table(spheres[i].center_m)).norm() <= spheres[i].radius_m + 1e-12)
      return true;
  }
  return false;
}

TEST(Spheres, EveryArmBodysPrimitivesAreEnclosed) {
  std::mt19937_64 rng(41);
  // Collision primitives per arm: Baxter's ten cylinders; the Panda's and the iiwa's as their URDFs have them.
  const int expected_primitives[kNumRobotTypes] = {10, 12, 13};
  for (int t = 0; t < kNumRobotTypes; ++t) {
    const RobotTable& robot = *robot_model(robot_type_at(t)).robot;
    for (const SphereSetTable* set : sets_of(robot_type_at(t))) {
      for (int a = 0; a < robot.num_arms; ++a) {
        const ArmTable& arm = robot.arms[static_cast<unsigned>(a)];
        const auto& spheres = set->arm_spheres[static_cast<unsigned>(a)];
        ASSERT_LE(set->num_arm_spheres[static_cast<unsigned>(a)], kMaxSpheresPerArm);
        int checked = 0;
        for (int k = 0; k < kNumJoints; ++k) {
          const BodyTable& body = arm.bodies[static_cast<unsigned>(k)];
          for (int p = 0; p < body.num_primitives; ++p) {
            for (const auto& x : surface_points(body.primitives[static_cast<unsigned>(p)], rng, 4000)) {
              EXPECT_TRUE(covered(x, spheres.data(), set->num_arm_spheres[static_cast<unsigned>(a)], k))
                  << robot.name << " " << set->name << " " << arm.name << " body " << k << " point " << x.transpose();
              ++checked;
            }
          }
        }
        EXPECT_EQ(checked, expected_primitives[t] * 4000) << robot.name << " " << arm.name;
      }
      for (int a = robot.num_arms; a < kMaxArmsPerRobot; ++a) {
        EXPECT_EQ(set->num_arm_spheres[static_cast<unsigned>(a)], 0) << robot.name << " has no arm " << a;
      }
    }
  }
}

TEST(Spheres, BaseFixedPrimitivesAreEnclosed) {
  std::mt19937_64 rng(42);
  for (int t = 0; t < kNumRobotTypes; ++t) {
    const RobotTable& robot = *robot_model(robot_type_at(t)).robot;
    ASSERT_GE(robot.num_static_primitives, 1) << robot.name;
    for (const SphereSetTable* set : sets_of(robot_type_at(t))) {
      for (int p = 0; p < robot.num_static_primitives; ++p) {
        for (const auto& x : surface_points(robot.static_primitives[static_cast<unsigned>(p)], rng, 4000)) {
          EXPECT_TRUE(covered(x, set->static_spheres.data(), set->num_static_spheres, -1))
              << robot.name << " " << x.transpose();
        }
      }
    }
  }
}

TEST(Spheres, PaperSetHasOneSpherePerLinkAndTightSetIsSmaller) {
  for (int t = 0; t < kNumRobotTypes; ++t) {
    const RobotModelTables& model = robot_model(robot_type_at(t));
    double paper_max = 0.0, tight_max = 0.0;
    for (int a = 0; a < model.robot->num_arms; ++a) {
      EXPECT_EQ(model.paper_spheres->num_arm_spheres[static_cast<unsigned>(a)], kNumJoints);
      for (int i = 0; i < model.paper_spheres->num_arm_spheres[static_cast<unsigned>(a)]; ++i) {
        paper_max = std::max(
            paper_max, model.paper_spheres->arm_spheres[static_cast<unsigned>(a)][static_cast<unsigned>(i)].radius_m);
      }
      for (int i = 0; i < model.tight_spheres->num_arm_spheres[static_cast<unsigned>(a)]; ++i) {
        tight_max = std::max(
            tight_max, model.tight_spheres->arm_spheres[static_cast<unsigned>(a)][static_cast<unsigned>(i)].radius_m);
      }
    }
    EXPECT_LT(tight_max, 0.5 * paper_max) << model.robot->name;
  }
}

/// Monte Carlo union volumes of one arm at the zero configuration (m^3).
TEST(Spheres, ReportVolumeAddedOverTheCylinders) {
  const ArmModel model = test::baxter_arm(0);
  ArmData data;
  forward_kinematics(model, data, joint_midpoint(model));
  const ArmTable& arm = robot_model(RobotType::kBaxter).robot->arms[0];
  std::mt19937_64 rng(43);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  constexpr int kSamples = 500000;
  int in_cylinders = 0, in_paper = 0, in_tight = 0;
  auto in_set = [&](const SphereSetTable& set, const Eigen::Vector3d& x) {
    for (int i = 0; i < set.num_arm_spheres[0]; ++i) {
      const SphereTable& s = set.arm_spheres[0][static_cast<unsigned>(i)];
      if ((x - transform_point(data.body[static_cast<unsigned>(s.body)], vector_from_table(s.center_m))).norm() <=
          s.radius_m)
        return true;
    }
    return false;
  };
  for (int i = 0; i < kSamples; ++i) {
    const Eigen::Vector3d x(0.4 + 0.6 * u(rng), 0.5 + 0.6 * u(rng), 0.3 + 0.5 * u(rng));
    bool cyl = false;
    for (int k = 0; k < kNumJoints && !cyl; ++k) {
      const BodyTable& body = arm.bodies[static_cast<unsigned>(k)];
      for (int p = 0; p < body.num_primitives && !cyl; ++p) {
        const PrimitiveTable& prim = body.primitives[static_cast<unsigned>(p)];
        const Pose world = data.body[static_cast<unsigned>(k)] * pose_from_table(prim.pose);
        const Eigen::Vector3d local = world.R.transpose() * (x - world.p);
        cyl = std::hypot(local.x(), local.y()) <= prim.size_m[0] && std::abs(local.z()) <= 0.5 * prim.size_m[1];
      }
    }
    in_cylinders += cyl;
    in_paper += in_set(*robot_model(RobotType::kBaxter).paper_spheres, x);
    in_tight += in_set(*robot_model(RobotType::kBaxter).tight_spheres, x);
  }
  ASSERT_GT(in_cylinders, 500);
  std::printf("one arm: cylinders %d samples; paper set +%.0f %% volume (7 spheres), tight set +%.0f %% (%d spheres)\n",
              in_cylinders, 100.0 * (in_paper - in_cylinders) / in_cylinders,
              100.0 * (in_tight - in_cylinders) / in_cylinders,
              robot_model(RobotType::kBaxter).tight_spheres->num_arm_spheres[0]);
  EXPECT_GT(in_paper, in_tight);
  EXPECT_GE(in_tight, in_cylinders);
}

}  // namespace
}  // namespace cfk
