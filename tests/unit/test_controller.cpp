// The control cycle against an ideal kinematic plant (q <- q_cmd each period): tracking,
// avoidance of a crossing obstacle by both planners where the no-avoidance baseline collides,
// two arms of one robot, limits, chatter, bad input, determinism.

#include <cmath>
#include <cstring>
#include <memory>

#include <functional>

#include <gtest/gtest.h>

#include "control/controller.hpp"
#include "support/controller_fixtures.hpp"
#include "support/fixtures.hpp"

namespace cfk::control {
namespace {

constexpr double kDt = test::kPeriod_s;
using test::neutral;
using test::one_baxter;
using test::target_of;

struct CrossingResult {
  int overlaps = 0;         ///< cycles with an arm sphere overlapping the obstacle
  double max_tracking = 0;  ///< largest tracking error (m or rad) after settling
  double min_gap = 1e9;     ///< smallest obstacle - arm sphere gap (m)
  int velocity_violations = 0;
  int acceleration_violations = 0;
};

/// The right arm holds its neutral tool pose while an obstacle crosses its forearm.
CrossingResult crossing(const control::Setup& setup, double obstacle_speed_mps, int cycles = 600) {
  auto c = std::make_unique<Controller>();
  EXPECT_EQ(c->configure(setup), SetupStatus::kOk);
  const ArmModel& right = c->arm_model(1);
  ArmData data;
  JointVector q_right = neutral();
  q_right(0) = -0.3;
  forward_kinematics(right, data, q_right);
  // Aim the obstacle at the elbow (body 3 origin) from the front, moving along -x through it.
  const Eigen::Vector3d elbow = data.body[3].p;
  Eigen::Vector3d obstacle = elbow + Eigen::Vector3d(0.6, 0.0, 0.0);
  const Eigen::Vector3d velocity(-obstacle_speed_mps, 0.0, 0.0);

  Inputs in;
  in.arms[0].q_rad = neutral();
  in.arms[0].has_target = true;
  in.arms[0].target = target_of(c->arm_model(0), neutral());
  in.arms[1].q_rad = q_right;
  in.arms[1].has_target = true;
  in.arms[1].target = target_of(right, q_right);
  EXPECT_TRUE(in.obstacles.resize(1));
  CrossingResult run;
  Outputs out;
  JointVector qd_prev = JointVector::Zero();
  for (int k = 0; k < cycles; ++k) {
    in.obstacles[0] = Obstacle{obstacle, 0.08, velocity};
    c->step(in, out);
    for (int a = 0; a < 2; ++a) {
      const JointVector& qd = out.arms[static_cast<unsigned>(a)].qd_cmd_radps;
      const ArmModel& model = c->arm_model(a);
      for (int j = 0; j < kNumJoints; ++j) {
        if (std::abs(qd(j)) > model.velocity_limit_radps(j) + 1e-9) ++run.velocity_violations;
      }
      if (a == 1) {
        for (int j = 0; j < kNumJoints; ++j) {
          if (std::abs(qd(j) - qd_prev(j)) > setup.parameters.acceleration_limit_radps2 * kDt + 1e-9)
            ++run.acceleration_violations;
        }
        qd_prev = qd;
      }
      in.arms[static_cast<unsigned>(a)].q_rad = out.arms[static_cast<unsigned>(a)].q_cmd_rad;
      in.arms[static_cast<unsigned>(a)].qd_radps = qd;
    }
    obstacle += velocity * kDt;
    control::ArmSpheres spheres;
    const int n = c->arm_spheres(1, in.arms[1].q_rad, spheres);
    bool overlap = false;
    for (int m = 0; m < n; ++m) {
      const double gap = (spheres[m].center_m - obstacle).norm() - spheres[m].radius_m - 0.08;
      run.min_gap = std::min(run.min_gap, gap);
      overlap = overlap || gap < 0.0;
    }
    run.overlaps += overlap;
    if (k > 50) run.max_tracking = std::max(run.max_tracking, out.arms[0].diagnostics.tracking_error);
  }
  return run;
}

/// Both arms of one Baxter at the neutral pose, each holding its neutral tool pose as target.
Inputs both_arms_at_neutral(const Controller& c) {
  Inputs in;
  for (int a = 0; a < 2; ++a) {
    in.arms[static_cast<unsigned>(a)].q_rad = neutral();
    in.arms[static_cast<unsigned>(a)].has_target = true;
    in.arms[static_cast<unsigned>(a)].target = target_of(c.arm_model(a), neutral());
  }
  return in;
}

TEST(Controller, AReconfiguredControllerForgetsItsLastCommand) {
  // Issue 13, defect 1: after configure, a NaN joint reading must not repeat a command of the
  // old setup (it may belong to another robot or mounting): the arm's joint midpoint, at rest.
  auto c = std::make_unique<Controller>();
  ASSERT_EQ(c->configure(one_baxter(Planner::kCfk)), SetupStatus::kOk);
  Inputs in = both_arms_at_neutral(*c);
  Outputs out;
  c->step(in, out);
  ASSERT_TRUE(out.arms[1].q_cmd_rad.isApprox(neutral(), 1e-3));
  ASSERT_EQ(c->configure(one_baxter(Planner::kCfk)), SetupStatus::kOk);
  in.arms[1].q_rad(2) = std::nan("");
  c->step(in, out);
  EXPECT_EQ(out.arms[1].status, ArmStatus::kInvalidInput);
  EXPECT_EQ(out.arms[1].q_cmd_rad, joint_midpoint(c->arm_model(1)));
  EXPECT_TRUE(out.arms[1].qd_cmd_radps.isZero());
}

TEST(Controller, AnUnconfiguredControllerHasNoSpheres) {
  // Issue 13, defect 4: before configure there is no sphere table to read.
  const auto c = std::make_unique<Controller>();
  control::ArmSpheres s;
  EXPECT_EQ(c->arm_spheres(0, JointVector::Zero(), s), 0);
  EXPECT_EQ(c->arm_spheres(-1, JointVector::Zero(), s), 0);
}

TEST(Controller, NoPairExaminedIsNotReportedAsOnTheBoundary) {
  // Issue 13, defect 3: with nothing near an arm, psi_min is the minimum over no pair: kNoPairPsi,
  // not 0 (which reads "on the boundary of a velocity obstacle").
  for (const Planner planner : {Planner::kCfk, Planner::kPaper}) {
    const control::Setup setup = one_baxter(planner, SphereModel::kTight);
    auto c = std::make_unique<Controller>();
    ASSERT_EQ(c->configure(setup), SetupStatus::kOk);
    Inputs in = both_arms_at_neutral(*c);
    Outputs out;
    c->step(in, out);
    int without_pairs = 0;
    for (int a = 0; a < 2; ++a) {
      const ArmDiagnostics& d = out.arms[static_cast<unsigned>(a)].diagnostics;
      if (d.pairs == 0) {
        ++without_pairs;
        EXPECT_EQ(d.psi_min_mps, kNoPairPsi_mps) << "arm " << a;
      } else {
        EXPECT_LT(d.psi_min_mps, kNoPairPsi_mps) << "arm " << a;
      }
    }
    EXPECT_GT(without_pairs, 0) << "at rest at neutral with nothing near, some arm examines no pair";
  }
}

TEST(Controller, NoAvoidanceBaselineHitsTheCrossingObstacle) {
  control::Setup s = one_baxter(Planner::kPaper);
  s.parameters.alpha = 0.0;  // no collision term: plain IK tracking
  const CrossingResult r = crossing(s, 0.3);
  EXPECT_GT(r.overlaps, 10) << "the scenario must be a real threat";
}

TEST(Controller, CfkPlannerAvoidsTheCrossingObstacle) {
  const CrossingResult r = crossing(one_baxter(Planner::kCfk), 0.3);
  std::printf("cfk planner: min gap %.3f m, overlaps %d\n", r.min_gap, r.overlaps);
  EXPECT_EQ(r.overlaps, 0);
  EXPECT_EQ(r.velocity_violations, 0);
  EXPECT_EQ(r.acceleration_violations, 0);
  EXPECT_LT(r.max_tracking, 1e-3) << "the unobstructed left arm keeps tracking";
}

TEST(Controller, PaperPlannerAvoidsTheCrossingObstacle) {
  const CrossingResult r = crossing(one_baxter(Planner::kPaper), 0.3);
  std::printf("paper planner: min gap %.3f m, overlaps %d\n", r.min_gap, r.overlaps);
  EXPECT_EQ(r.overlaps, 0);
  EXPECT_EQ(r.velocity_violations, 0);
  EXPECT_EQ(r.acceleration_violations, 0);
}

TEST(Controller, TracksASmoothPathWithoutChatter) {
  auto c = std::make_unique<Controller>();
  ASSERT_EQ(c->configure(one_baxter(Planner::kCfk)), SetupStatus::kOk);
  Inputs in;
  Outputs out;
  in.arms[0].q_rad = in.arms[1].q_rad = neutral();
  int flips = 0;
  JointVector last_qd = JointVector::Zero();
  double worst = 0.0;
  for (int k = 0; k < 500; ++k) {
    const double t = k * kDt;
    JointVector q_path = neutral();
    q_path(0) += 0.4 * std::sin(0.5 * t);
    q_path(2) += 0.3 * std::sin(0.3 * t);
    q_path(4) += 0.3 * (1.0 - std::cos(0.4 * t));
    for (int a = 0; a < 2; ++a) {
      in.arms[static_cast<unsigned>(a)].has_target = true;
      in.arms[static_cast<unsigned>(a)].target = target_of(c->arm_model(a), a == 0 ? q_path : neutral());
    }
    c->step(in, out);
    for (int j = 0; j < kNumJoints; ++j) {
      const double v = out.arms[0].qd_cmd_radps(j);
      if (std::abs(v) > 1e-3 && std::abs(last_qd(j)) > 1e-3 && v * last_qd(j) < 0.0) ++flips;
    }
    last_qd = out.arms[0].qd_cmd_radps;
    for (int a = 0; a < 2; ++a) {
      in.arms[static_cast<unsigned>(a)].q_rad = out.arms[static_cast<unsigned>(a)].q_cmd_rad;
      in.arms[static_cast<unsigned>(a)].qd_radps = out.arms[static_cast<unsigned>(a)].qd_cmd_radps;
    }
    if (k > 20) worst = std::max(worst, out.arms[0].diagnostics.tracking_error);
    EXPECT_EQ(out.arms[1].status, ArmStatus::kTracking);
  }
  EXPECT_LT(worst, 2e-3);
  EXPECT_LE(flips, 6) << "joint velocities chatter";
}

TEST(Controller, BadInputHoldsAndSaysWhy) {
  auto c = std::make_unique<Controller>();
  ASSERT_EQ(c->configure(one_baxter(Planner::kCfk)), SetupStatus::kOk);
  Inputs in;
  Outputs out;
  in.arms[0].q_rad = in.arms[1].q_rad = neutral();
  in.arms[0].has_target = true;
  in.arms[0].target.position_m = Eigen::Vector3d(std::nan(""), 0, 0);
  c->step(in, out);
  EXPECT_EQ(out.arms[0].status, ArmStatus::kInvalidInput);
  EXPECT_EQ(out.arms[1].status, ArmStatus::kHolding);
  EXPECT_TRUE(out.arms[0].q_cmd_rad.isApprox(neutral()));

  in.arms[0].has_target = false;
  in.arms[1].q_rad(2) = std::numeric_limits<double>::infinity();
  c->step(in, out);
  EXPECT_EQ(out.arms[1].status, ArmStatus::kInvalidInput);
  EXPECT_TRUE(out.arms[1].q_cmd_rad.allFinite());
  EXPECT_EQ(out.arms[1].qd_cmd_radps, JointVector::Zero());

  in.arms[1].q_rad = neutral();
  EXPECT_TRUE(in.obstacles.resize(1));
  in.obstacles[0] = Obstacle{Eigen::Vector3d(1, 0, 0), 50.0, Eigen::Vector3d::Zero()};  // absurd radius
  in.arms[0].has_target = true;
  in.arms[0].target = target_of(c->arm_model(0), neutral());
  c->step(in, out);
  EXPECT_EQ(out.arms[0].status, ArmStatus::kInvalidInput);

  control::Setup bad = one_baxter(Planner::kCfk);
  bad.num_robots = 4;
  EXPECT_EQ(c->configure(bad), SetupStatus::kBadRobotCount);
  bad = one_baxter(Planner::kCfk);
  bad.parameters.particles = kMaxParticles + 1;
  EXPECT_EQ(c->configure(bad), SetupStatus::kBadParameters);
}

TEST(Controller, EachKindOfBadInputHasItsOwnReasonAndTheArmHolds) {
  auto c = std::make_unique<Controller>();
  ASSERT_EQ(c->configure(one_baxter(Planner::kCfk)), SetupStatus::kOk);
  const ik::Target good = target_of(c->arm_model(1), neutral());
  auto run = [&](const std::function<void(Inputs&)>& spoil) {
    Inputs in;
    in.arms[0].q_rad = in.arms[1].q_rad = neutral();
    in.arms[1].has_target = true;
    in.arms[1].target = good;
    spoil(in);
    Outputs out;
    c->step(in, out);
    const ArmOutput& arm = out.arms[1];
    EXPECT_EQ(arm.status, ArmStatus::kInvalidInput);
    EXPECT_TRUE(arm.q_cmd_rad.allFinite() && arm.qd_cmd_radps.allFinite());
    if (in.arms[1].q_rad.allFinite()) {
      // Holds: no further than one period of braking from where it is.
      EXPECT_LT((arm.q_cmd_rad - in.arms[1].q_rad).cwiseAbs().maxCoeff(), 1e-6);
    }
    return arm.diagnostics.input_fault;
  };
  EXPECT_EQ(run([](Inputs& in) { in.arms[1].q_rad(3) = std::nan(""); }), InputFault::kNonFiniteJoints);
  EXPECT_EQ(run([](Inputs& in) { in.arms[1].target.orientation.coeffs() *= 2.0; }), InputFault::kBadTarget);
  EXPECT_EQ(run([](Inputs& in) { in.arms[1].target.position_m.x() = std::numeric_limits<double>::infinity(); }),
            InputFault::kBadTarget);
  EXPECT_EQ(run([](Inputs& in) { in.arms[1].target.position_m = Eigen::Vector3d(3.0, -3.0, 0.3); }),
            InputFault::kTargetOutOfReach);
  const control::StaticSpheres& statics = c->static_spheres();
  ASSERT_GT(statics.size(), 0);
  const Eigen::Vector3d torso = statics[0].center_m;
  EXPECT_EQ(run([&](Inputs& in) { in.arms[1].target.position_m = torso; }), InputFault::kTargetInStaticBody);
  auto one_obstacle = [](double r, const Eigen::Vector3d& v) {
    return [r, v](Inputs& in) {
      EXPECT_TRUE(in.obstacles.resize(1));
      in.obstacles[0] = Obstacle{Eigen::Vector3d(1.0, -1.0, 0.5), r, v};
    };
  };
  EXPECT_EQ(run(one_obstacle(std::nan(""), Eigen::Vector3d::Zero())), InputFault::kObstacleNonFinite);
  EXPECT_EQ(run(one_obstacle(0.1, Eigen::Vector3d(0, std::nan(""), 0))), InputFault::kObstacleNonFinite);
  EXPECT_EQ(run(one_obstacle(0.0, Eigen::Vector3d::Zero())), InputFault::kObstacleRadius);
  EXPECT_EQ(run(one_obstacle(-0.1, Eigen::Vector3d::Zero())), InputFault::kObstacleRadius);
  EXPECT_EQ(run(one_obstacle(kMaxObstacleRadius_m * 1.01, Eigen::Vector3d::Zero())), InputFault::kObstacleRadius);
  EXPECT_EQ(run(one_obstacle(0.1, Eigen::Vector3d(kMaxObstacleSpeed_mps * 1.01, 0, 0))), InputFault::kObstacleSpeed);
  // And a good input has no fault.
  Inputs in;
  in.arms[0].q_rad = in.arms[1].q_rad = neutral();
  in.arms[1].has_target = true;
  in.arms[1].target = good;
  Outputs out;
  c->step(in, out);
  EXPECT_EQ(out.arms[1].status, ArmStatus::kTracking);
  EXPECT_EQ(out.arms[1].diagnostics.input_fault, InputFault::kNone);
}

TEST(Controller, IdenticalInputsGiveIdenticalSetpoints) {
  control::Setup s = one_baxter(Planner::kCfk);
  auto a = std::make_unique<Controller>();
  auto b = std::make_unique<Controller>();
  ASSERT_EQ(a->configure(s), SetupStatus::kOk);
  ASSERT_EQ(b->configure(s), SetupStatus::kOk);
  Inputs in;
  in.arms[0].q_rad = in.arms[1].q_rad = neutral();
  in.arms[1].has_target = true;
  in.arms[1].target = target_of(a->arm_model(1), neutral());
  EXPECT_TRUE(in.obstacles.resize(1));
  for (int k = 0; k < 100; ++k) {
    in.obstacles[0] = Obstacle{Eigen::Vector3d(1.0 - 0.005 * k, -0.6, 0.3), 0.1, Eigen::Vector3d(-0.5, 0, 0)};
    Outputs oa, ob;
    a->step(in, oa);
    b->step(in, ob);
    for (int arm = 0; arm < 2; ++arm) {
      ASSERT_EQ(std::memcmp(oa.arms[static_cast<unsigned>(arm)].q_cmd_rad.data(),
                            ob.arms[static_cast<unsigned>(arm)].q_cmd_rad.data(), sizeof(double) * kNumJoints),
                0);
    }
    in.arms[1].q_rad = oa.arms[1].q_cmd_rad;
    in.arms[1].qd_radps = oa.arms[1].qd_cmd_radps;
  }
}

}  // namespace
}  // namespace cfk::control
