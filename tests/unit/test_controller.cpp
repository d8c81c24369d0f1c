// The control cycle against an ideal kinematic plant (q <- q_cmd each period): tracking,
// avoidance of a crossing obstacle by both planners where the no-avoidance baseline collides,
// two arms of one robot, limits, chatter, bad input, determinism.

#include <cmath>
#include <cstring>
#include <memory>

#include <functional>

#include <gtest/gtest.h>

#include "control/cell_model.hpp"
#include "control/controller.hpp"
#include "control/parameter_check.hpp"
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
  bad.num_robots = kMaxRobots + 1;
  EXPECT_EQ(c->configure(bad), SetupStatus::kBadRobotCount);
  bad = one_baxter(Planner::kCfk);
  bad.parameters.particles = kMaxParticles + 1;
  EXPECT_EQ(c->configure(bad), SetupStatus::kBadParameters);
  // Two robots on one base, or so near that their torsos meet: refused as such.
  bad = one_baxter(Planner::kCfk);
  bad.num_robots = 2;
  bad.robot_base[1] = bad.robot_base[0];
  EXPECT_EQ(c->configure(bad), SetupStatus::kRobotsOverlap);
  int first = -1, second = -1;
  EXPECT_TRUE(overlapping_robots(bad, first, second));
  EXPECT_EQ(first, 0);
  EXPECT_EQ(second, 1);
  bad.robot_base[1].p = Eigen::Vector3d(0.0, 2.0, 0.0);  // 2 m apart: the arms may meet, the bodies do not
  EXPECT_FALSE(overlapping_robots(bad, first, second));
  EXPECT_EQ(c->configure(bad), SetupStatus::kOk);
  // A robot type past the ones the firmware is built with.
  bad = one_baxter(Planner::kCfk);
  bad.robot_type[0] = static_cast<RobotType>(kNumRobotTypes);
  EXPECT_EQ(c->configure(bad), SetupStatus::kUnknownRobotType);
  EXPECT_STREQ(to_string(SetupStatus::kUnknownRobotType), "a robot type this firmware is not built with");
  // A Panda beside the Baxter: one arm more, numbered after the Baxter's two, with its own limits.
  control::Setup mixed = one_baxter(Planner::kCfk);
  mixed.num_robots = 2;
  mixed.robot_type[1] = RobotType::kPanda;
  mixed.robot_base[1].p = Eigen::Vector3d(1.2, 0.0, 0.0);
  ASSERT_EQ(c->configure(mixed), SetupStatus::kOk);
  EXPECT_EQ(c->num_arms(), 3);
  EXPECT_EQ(c->model().robot_of(2), 1);
  EXPECT_NEAR(c->arm_model(2).upper_rad(3), -0.0698, 1e-12);
  EXPECT_STREQ(c->model().arm_table(2).name, "arm");
  EXPECT_EQ(c->model().num_arm_spheres(2), robot_model(RobotType::kPanda).tight_spheres->num_arm_spheres[0]);
}

TEST(Controller, EveryParameterRuleIsItsOwnFaultWithAKeyAndARule) {
  // One breach of each rule, in the enum's order: check_parameters names exactly that one.
  using F = ParameterFault;
  const double nan = std::nan("");
  const std::function<void(Parameters&)> breach[kNumParameterFaults] = {
      [](Parameters&) {},
      [](Parameters& p) { p.period_s = 1.0 / 2000.0; },
      [](Parameters& p) { p.acceleration_limit_radps2 = 0.0; },
      [](Parameters& p) { p.spheres = static_cast<SphereModel>(7); },
      [](Parameters& p) { p.tau_s = -1.0; },
      [](Parameters& p) { p.particles = 0; },
      [](Parameters& p) { p.pso_iterations = kMaxPsoIterations + 1; },
      [nan](Parameters& p) { p.alpha = nan; },
      [nan](Parameters& p) { p.beta = nan; },
      [nan](Parameters& p) { p.lambda(3) = nan; },
      [nan](Parameters& p) { p.epsilon_mps = nan; },
      [](Parameters& p) { p.margin_m = -0.01; },
      [nan](Parameters& p) { p.c1 = nan; },
      [nan](Parameters& p) { p.c2 = nan; },
      [](Parameters& p) { p.seed_spread_rad = -1.0; },
      [](Parameters& p) { p.ik_iterations = 1; },
      [](Parameters& p) { p.cfk.tau_s = 0.0; },
      [](Parameters& p) { p.cfk.orca_rate = 1.5; },
      [](Parameters& p) { p.cfk.margin_m = -1.0; },
      [](Parameters& p) { p.cfk.orientation_weight_m = -1.0; },
      [](Parameters& p) { p.cfk.smoothness_weight = -1.0; },
      [](Parameters& p) { p.cfk.jerk_limit_radps3 = 0.0; },
      [](Parameters& p) { p.cfk.acceleration_margin_radps2 = p.acceleration_limit_radps2; },
      [](Parameters& p) { p.cfk.deviation_weight = 0.0; },
      [](Parameters& p) { p.cfk.reference_damping = 0.0; },
      [](Parameters& p) { p.cfk.slack_weight = 0.0; },
      [](Parameters& p) { p.cfk.slack_linear = -1.0; },
      [](Parameters& p) { p.cfk.convergence_time_s = 0.0; },
      [](Parameters& p) { p.cfk.task_speed_mps = 0.0; },
      [](Parameters& p) { p.cfk.task_rate_radps = 0.0; },
      [](Parameters& p) { p.cfk.task_acceleration_mps2 = 0.0; },
      [](Parameters& p) { p.cfk.task_angular_acceleration_radps2 = 0.0; },
      [](Parameters& p) { p.cfk.stall_time_s = 0.0; },
      [](Parameters& p) { p.cfk.escape_rate_radps = -1.0; },
      [](Parameters& p) { p.cfk.escape_time_s = -1.0; },
      [](Parameters& p) { p.cfk.clearance_distance_m = 0.0; },
      [](Parameters& p) { p.cfk.clearance_rate_radps = -1.0; },
      [](Parameters& p) { p.cfk.anticipation = 0.5; },
      [](Parameters& p) { p.cfk.max_tau_s = p.cfk.tau_s / 2; },
      [](Parameters& p) { p.cfk.escape_acceleration_share = 0.0; },
      [](Parameters& p) { p.cfk.evasion_horizon_s = 0.0; },
      [](Parameters& p) { p.cfk.evasion_gain_m = -1.0; },
      [](Parameters& p) { p.cfk.station_rate_radps = -1.0; },
      [](Parameters& p) { p.cfk.station_gain = 0.0; },
  };
  EXPECT_EQ(check_parameters(Parameters{}), F::kNone);
  for (int i = 1; i < kNumParameterFaults; ++i) {
    Parameters p;
    breach[i](p);
    const auto fault = static_cast<F>(i);
    EXPECT_EQ(check_parameters(p), fault) << parameter_key(fault);
    EXPECT_STRNE(parameter_key(fault), "");
    EXPECT_STRNE(parameter_rule(fault), "");
  }
  // The rate's bounds themselves are accepted (10 Hz and 1 kHz), beyond them not.
  Parameters p;
  p.period_s = 0.1;
  EXPECT_EQ(check_parameters(p), F::kNone);
  p.period_s = 0.001;
  EXPECT_EQ(check_parameters(p), F::kNone);
  p.period_s = 0.11;
  EXPECT_EQ(check_parameters(p), F::kRate);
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
