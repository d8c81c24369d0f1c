// The avoidability oracle on constructed cases whose answer is known (issue 19): a slow object
// that the arm can step away from is avoidable, and the trajectory it returns is checked here with
// code of its own — the firmware's spheres, FCL's exact distances between the URDF cylinders, and
// the limits written out again; an object that sweeps the whole reachable space of a link is not;
// a run that touched nothing has nothing to decide.

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "oracle/avoidability.hpp"
#include "run/exact_clearance.hpp"
#include "support/controller_fixtures.hpp"

namespace cfk::sim {
namespace {

/// One Baxter, both arms holding at neutral (no task), for `duration` s.
Scenario holding_baxter(double duration_s) {
  Scenario s;
  s.name = "oracle_case";
  s.duration_s = duration_s;
  RobotSpec robot;
  robot.name = "baxter";
  for (ArmTask& arm : robot.arms) arm.initial_rad = test::neutral();
  s.robots.push_back(robot);
  return s;
}

/// The centre of sphere `index` of `arm` at neutral.
Eigen::Vector3d sphere_at_neutral(const Scenario& s, int arm, int index) {
  const auto c = make_controller(s);
  control::ArmSpheres spheres;
  (void)c->arm_spheres(arm, test::neutral(), spheres);
  return spheres[index].center_m;
}

/// A run that does not avoid: both arms hold at neutral the whole episode (and are struck).
JointTrajectory baseline_run(const Scenario& s) {
  const auto cycles = static_cast<std::size_t>(std::lround(s.duration_s / s.parameters.period_s)) + 1;
  return JointTrajectory(cycles, std::vector<JointVector>(2, test::neutral()));
}

constexpr int kRightForearm = 17;  // body 4 (w0) of the tight set: the forearm's middle

TEST(Avoidability, ASlowObjectTheArmCanStepAwayFromIsAvoidable) {
  // A sphere (r 8 cm) comes at the held right forearm from the front at 0.2 m/s and stays there.
  Scenario s = holding_baxter(6.0);
  const Eigen::Vector3d p = sphere_at_neutral(s, 1, kRightForearm);
  ObstacleSpec o;
  o.radius_m = 0.08;
  o.trajectory.kind = Trajectory::Kind::kWaypoints;
  o.trajectory.points = {{0.0, p + Eigen::Vector3d(0.6, 0.0, 0.0)}, {3.0, p}, {6.0, p}};
  s.obstacles.push_back(o);
  const JointTrajectory run = baseline_run(s);
  const OracleResult r = decide_avoidability(s, run);
  ASSERT_EQ(r.verdict, Avoidability::kAvoidable) << "best clearance " << r.best_clearance_m;
  EXPECT_LT(r.run_clearance_m, 0.0);  // the held arm was struck
  EXPECT_GE(r.best_clearance_m, 0.0);
  ASSERT_EQ(r.trajectory.size(), run.size());

  // The trajectory, checked with code other than the oracle's: the limits written out again ...
  const auto c = make_controller(s);
  const double h = s.parameters.period_s, a = s.parameters.acceleration_limit_radps2;
  double worst_velocity = 0.0, worst_acceleration = 0.0;
  for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
    for (int arm = 0; arm < 2; ++arm) {
      const ArmModel& m = c->arm_model(arm);
      const JointVector& q = r.trajectory[k][static_cast<std::size_t>(arm)];
      EXPECT_TRUE((q.array() >= m.lower_rad.array() - 1e-9).all() && (q.array() <= m.upper_rad.array() + 1e-9).all());
      if (k >= 1) {
        const JointVector v =
            (q - r.trajectory[k - 1][static_cast<std::size_t>(arm)]).cwiseQuotient(m.velocity_limit_radps * h);
        worst_velocity = std::max(worst_velocity, v.cwiseAbs().maxCoeff());
      }
      if (k >= 2) {
        const JointVector acc = (q - 2.0 * r.trajectory[k - 1][static_cast<std::size_t>(arm)] +
                                 r.trajectory[k - 2][static_cast<std::size_t>(arm)]) /
                                (a * h * h);
        worst_acceleration = std::max(worst_acceleration, acc.cwiseAbs().maxCoeff());
      }
    }
  }
  EXPECT_LE(worst_velocity, 1.0 + 1e-6);
  EXPECT_LE(worst_acceleration, 1.0 + 1e-6);
  EXPECT_GT(worst_velocity, 0.05);  // it did move

  // ... the firmware's spheres against the obstacle at every cycle, and FCL's exact distance
  // between the URDF cylinders and the obstacle.
  const ExactClearance exact(control::Setup{});
  const std::vector<ArmModel> models{c->arm_model(0), c->arm_model(1)};
  double sphere_gap = 1e9, exact_gap = 1e9;
  for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
    const double t = static_cast<double>(k) * h;
    const Eigen::Vector3d centre = o.trajectory.position(t);
    for (int arm = 0; arm < 2; ++arm) {
      control::ArmSpheres spheres;
      const int n = c->arm_spheres(arm, r.trajectory[k][static_cast<std::size_t>(arm)], spheres);
      for (int m = 0; m < n; ++m)
        sphere_gap = std::min(sphere_gap, (spheres[m].center_m - centre).norm() - spheres[m].radius_m - o.radius_m);
    }
    const ClearanceReport e = exact.measure(models, r.trajectory[k], {control::Obstacle{centre, o.radius_m, {}}});
    exact_gap = std::min(exact_gap, e.min_distance_m);
  }
  EXPECT_GE(sphere_gap, 0.0);
  EXPECT_GT(exact_gap, 0.0);
}

TEST(Avoidability, AnObjectSweepingALinksWholeReachableSpaceIsNot) {
  // A sphere of r 0.6 m whose centre passes through the right shoulder (joint s1) at 2 m/s: every
  // place the right arm's first bodies can be is inside it at some instant.
  Scenario s = holding_baxter(4.0);
  const auto c = make_controller(s);
  ArmData d;
  forward_kinematics(c->arm_model(1), d, test::neutral());
  const Eigen::Vector3d shoulder = d.body[1].p;
  ObstacleSpec o;
  o.radius_m = 0.6;
  o.trajectory.kind = Trajectory::Kind::kLinear;
  o.trajectory.velocity_mps = Eigen::Vector3d(-2.0, 0.0, 0.0);
  o.trajectory.start_m = shoulder - o.trajectory.velocity_mps * 2.0;  // through the shoulder at 2 s
  s.obstacles.push_back(o);
  const OracleResult r = decide_avoidability(s, baseline_run(s));
  EXPECT_EQ(r.verdict, Avoidability::kNotFound);
  EXPECT_LT(r.best_clearance_m, -0.1);
  EXPECT_GE(r.solves, 8) << "every start of the window was tried: the run, a brake, six escapes of the struck arm";
}

TEST(Avoidability, ARunThatTouchedNothingHasNothingToDecide) {
  Scenario s = holding_baxter(2.0);
  ObstacleSpec far;
  far.radius_m = 0.1;
  far.trajectory.start_m = Eigen::Vector3d(3.0, 0.0, 0.0);
  s.obstacles.push_back(far);
  const OracleResult r = decide_avoidability(s, baseline_run(s));
  EXPECT_EQ(r.verdict, Avoidability::kNoContact);
  EXPECT_GT(r.run_clearance_m, 0.0);
  EXPECT_EQ(r.solves, 0);
}

}  // namespace
}  // namespace cfk::sim
