// The cfk planner's own behaviour against an ideal kinematic plant (q <- q_cmd each period): an arm
// without a usable target holds and still yields, comes to rest where it stops, approaches a
// target without overshoot; the neighbour pass keeps the most critical pairs; reciprocal shares
// add up; what no joint can move is counted; a deadlock is escaped; the work stays bounded.

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "control/controller.hpp"
#include "ik/pose_error.hpp"
#include "math/random.hpp"
#include "support/controller_fixtures.hpp"

namespace cfk::control {
namespace {

constexpr double kDt = test::kPeriod_s;
using test::neutral;
using test::one_baxter;
using test::target_of;

/// Steps the controller against an ideal plant and records what the tests look at.
struct Plant {
  std::unique_ptr<Controller> c = std::make_unique<Controller>();
  Inputs in{};
  Outputs out{};
  explicit Plant(const Setup& setup) {
    EXPECT_EQ(c->configure(setup), SetupStatus::kOk);
    for (int a = 0; a < c->num_arms(); ++a) in.arms[static_cast<unsigned>(a)].q_rad = neutral();
  }
  void step() {
    c->step(in, out);
    for (int a = 0; a < c->num_arms(); ++a) {
      in.arms[static_cast<unsigned>(a)].q_rad = out.arms[static_cast<unsigned>(a)].q_cmd_rad;
      in.arms[static_cast<unsigned>(a)].qd_radps = out.arms[static_cast<unsigned>(a)].qd_cmd_radps;
    }
  }
  /// Smallest gap (m) between `arm`'s spheres and a sphere at `center` of `radius`.
  double gap(int arm, const Eigen::Vector3d& center, double radius) const {
    control::ArmSpheres s;
    const int n = c->arm_spheres(arm, in.arms[static_cast<unsigned>(arm)].q_rad, s);
    double g = 1e9;
    for (int m = 0; m < n; ++m) g = std::min(g, (s[m].center_m - center).norm() - s[m].radius_m - radius);
    return g;
  }
  Eigen::Vector3d tool(int arm) const {
    ArmData d;
    forward_kinematics(c->arm_model(arm), d, in.arms[static_cast<unsigned>(arm)].q_rad);
    return d.tool.p;
  }
};

/// An obstacle dropped through the right arm's elbow from above, on down and away.
struct Thrown {
  Eigen::Vector3d start, velocity;
  double radius = 0.08;
  Eigen::Vector3d at(int k) const { return start + velocity * (k * kDt); }
};

Thrown at_the_elbow(const Plant& p, double speed_mps) {
  ArmData d;
  forward_kinematics(p.c->arm_model(1), d, p.in.arms[1].q_rad);
  return Thrown{d.body[3].p + Eigen::Vector3d(0.0, 0.0, 0.7), Eigen::Vector3d(0.0, 0.0, -speed_mps)};
}

/// Every pair of arm `a`'s spheres and another sphere in the neighbour region, by gather_neighbours'
/// definitions without anticipation (window tau), brute force: f(key, arm sphere, other index).
template <typename F>
void for_each_region_pair(const CellModel& model, const CycleSpheres& cycle, int a, double tau, double margin, F f) {
  const FixedVector<Sphere, kMaxSpheresPerArm>& arm = cycle.arm[static_cast<unsigned>(a)];
  for (int m = 0; m < arm.size(); ++m) {
    const Sphere& s = arm[m];
    for (int i = 0; i < cycle.others.size(); ++i) {
      const OtherSphere& o = cycle.others[i];
      if (o.source == SphereSource::kArm && o.arm == a) continue;
      if (o.source == SphereSource::kStatic && model.masked(a, m, o.index)) continue;
      const Eigen::Vector3d p = o.sphere.center_m - s.center_m;
      const double d = p.norm();
      if (d >
          s.radius_m + margin + o.sphere.radius_m + tau * (s.velocity_mps.norm() + model.speed_margin(a) + o.speed_mps))
        continue;
      const double closing = (s.velocity_mps - o.sphere.velocity_mps).dot(p) / d;
      f(d - s.radius_m - o.sphere.radius_m - margin - tau * std::max(0.0, closing), m, i);
    }
  }
}

/// Runs a held right arm (no usable target) while `o` passes; returns the smallest gap and the
/// largest tool excursion, and leaves the plant 3 s after the obstacle has gone.
void pass_by(Plant& p, const Thrown& o, double& min_gap, double& max_excursion, int cycles) {
  const Eigen::Vector3d held = p.tool(1);
  min_gap = 1e9;
  max_excursion = 0.0;
  for (int k = 0; k < cycles; ++k) {
    EXPECT_TRUE(p.in.obstacles.resize(1));
    p.in.obstacles[0] = Obstacle{o.at(k), o.radius, o.velocity};
    p.step();
    min_gap = std::min(min_gap, p.gap(1, o.at(k + 1), o.radius));
    max_excursion = std::max(max_excursion, (p.tool(1) - held).norm());
  }
}

TEST(CfkPlanner, AnArmWithoutATargetHoldsYieldsAndReturns) {
  Plant p(one_baxter(Planner::kCfk));
  p.in.arms[1].q_rad(0) = -0.3;
  const Eigen::Vector3d held = p.tool(1);
  const Thrown o = at_the_elbow(p, 0.3);
  double min_gap = 0.0, excursion = 0.0;
  pass_by(p, o, min_gap, excursion, 800);  // 2.3 s to reach the elbow, then well past it
  std::printf("held arm: smallest gap %.3f m, largest excursion %.3f m, back within %.4f m\n", min_gap, excursion,
              (p.tool(1) - held).norm());
  EXPECT_GT(min_gap, 0.0) << "the held arm yields";
  EXPECT_GT(excursion, 0.05) << "it had to move: the obstacle goes through where it held";
  EXPECT_LT((p.tool(1) - held).norm(), 0.01) << "and it returns once the obstacle has gone";
  EXPECT_EQ(p.out.arms[1].status, ArmStatus::kHolding);
}

TEST(CfkPlanner, AnArmWhoseTargetIsRefusedHoldsYieldsAndSaysWhy) {
  Plant p(one_baxter(Planner::kCfk));
  p.in.arms[1].q_rad(0) = -0.3;
  p.in.arms[1].has_target = true;
  p.in.arms[1].target = ik::Target{Eigen::Vector3d(3.0, -3.0, 0.3), Eigen::Quaterniond::Identity()};  // out of reach
  const Eigen::Vector3d held = p.tool(1);
  double min_gap = 0.0, excursion = 0.0;
  pass_by(p, at_the_elbow(p, 0.3), min_gap, excursion, 800);
  EXPECT_GT(min_gap, 0.0);
  EXPECT_GT(excursion, 0.05);
  EXPECT_LT((p.tool(1) - held).norm(), 0.01);
  EXPECT_EQ(p.out.arms[1].status, ArmStatus::kInvalidInput);
  EXPECT_EQ(p.out.arms[1].diagnostics.input_fault, InputFault::kTargetOutOfReach);
}

TEST(CfkPlanner, AnArmThatLosesItsTargetComesToRestWhereItStops) {
  Plant p(one_baxter(Planner::kCfk));
  JointVector far = neutral();
  far(0) = 0.8;
  far(3) = 1.2;
  p.in.arms[1].has_target = true;
  p.in.arms[1].target = target_of(p.c->arm_model(1), far);
  for (int k = 0; k < 40; ++k) p.step();  // under way
  ASSERT_GT(p.out.arms[1].qd_cmd_radps.cwiseAbs().maxCoeff(), 0.3);
  p.in.arms[1].has_target = false;
  const JointVector direction = p.out.arms[1].qd_cmd_radps;
  JointVector q_stop = p.in.arms[1].q_rad;
  bool stopped = false;
  for (int k = 0; k < 100; ++k) {
    p.step();
    const JointVector& qd = p.out.arms[1].qd_cmd_radps;
    // No joint goes back (a reversal as the motion metric counts one: above 1e-3 rad/s).
    for (int j = 0; j < kNumJoints; ++j)
      EXPECT_FALSE(qd(j) * direction(j) < 0.0 && std::abs(qd(j)) > 1e-3) << "joint " << j;
    if (!stopped && qd.cwiseAbs().maxCoeff() < 1e-3) {
      stopped = true;
      q_stop = p.in.arms[1].q_rad;
    }
  }
  ASSERT_TRUE(stopped);
  EXPECT_LT(p.out.arms[1].qd_cmd_radps.cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((p.in.arms[1].q_rad - q_stop).cwiseAbs().maxCoeff(), 1e-4) << "it holds where it came to rest";
}

TEST(CfkPlanner, ATargetThatJumpsIsApproachedWithoutOvershoot) {
  Plant p(one_baxter(Planner::kCfk));
  // A reachable pose 28 cm and 0.33 rad away, at once.
  JointVector goal;
  goal << 0.25, -0.35, 0.1, 0.5, 0.1, 1.5, 0.1;
  const ik::Target t = target_of(p.c->arm_model(1), goal);
  p.in.arms[1].has_target = true;
  p.in.arms[1].target = t;
  double closest = 1e9;
  int arrived = -1;
  for (int k = 0; k < 200; ++k) {
    p.step();
    const double e = (p.tool(1) - t.position_m).norm();
    EXPECT_LE(e, closest + 1e-3) << "cycle " << k << ": the tool comes back out of where it had been";
    closest = std::min(closest, e);
    if (arrived < 0 && e < 1e-3) arrived = k;
    if (arrived >= 0) EXPECT_LT(e, 1e-3) << "cycle " << k << ": overshoot after arriving";
  }
  ASSERT_GE(arrived, 0);
  EXPECT_LT(arrived * kDt, 1.0) << "within a second";
}

TEST(CfkPlanner, ReciprocalSharesAddUpToOneAndTheFasterTakesMore) {
  for (double a : {0.0, 0.01, 0.2, 1.0, 3.0}) {
    for (double b : {0.0, 0.05, 0.5, 2.0}) {
      EXPECT_NEAR(reciprocal_share(a, b) + reciprocal_share(b, a), 1.0, 1e-15);
      if (a > b) EXPECT_GT(reciprocal_share(a, b), 0.5);
    }
  }
  EXPECT_DOUBLE_EQ(reciprocal_share(0.3, 0.3), 0.5);
}

TEST(CfkPlanner, NeighboursAreTheMostCriticalPairsInTheRegionSortedAndCapped) {
  Controller c;
  ASSERT_EQ(c.configure(one_baxter(Planner::kCfk)), SetupStatus::kOk);
  const CellModel& model = c.model();
  auto cycle = std::make_unique<CycleSpheres>();
  set_arm_spheres(model, 1, true, neutral(), JointVector::Constant(0.2), *cycle);
  // A cloud of spheres around the arm, moving every way: far more pairs in the region than kept.
  cfk::Random rng(11);
  cycle->others.clear();
  for (int i = 0; i < 120; ++i) {
    OtherSphere& o = *cycle->others.append();  // 120 of kMaxOtherSpheres
    const Sphere& near = cycle->arm[1][i % cycle->arm[1].size()];
    o.sphere =
        Sphere{near.center_m + Eigen::Vector3d(rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4)),
               rng.uniform(0.02, 0.1), Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1))};
    o.speed_mps = o.sphere.velocity_mps.norm();
    o.index = static_cast<std::int16_t>(i);
  }
  const double tau = 0.3, margin = 0.01;
  Neighbours nb;
  gather_neighbours(model, *cycle, 1, Lookahead{tau, margin}, nb);
  ASSERT_GT(nb.in_region, kMaxOrcaConstraints);
  EXPECT_EQ(nb.items.size(), kMaxOrcaConstraints);
  EXPECT_EQ(nb.tested, cycle->arm[1].size() * cycle->others.size());
  for (int k = 1; k < nb.items.size(); ++k) EXPECT_LE(nb.items[k - 1].key_m, nb.items[k].key_m);
  // Brute force: every pair in the region, by the same definitions.
  std::vector<double> keys;
  for_each_region_pair(model, *cycle, 1, tau, margin, [&](double key, int, int) { keys.push_back(key); });
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(nb.in_region, static_cast<int>(keys.size()));
  for (int k = 0; k < nb.items.size(); ++k) EXPECT_NEAR(nb.items[k].key_m, keys[static_cast<std::size_t>(k)], 1e-12);
}

TEST(CfkPlanner, ALargeSphereOverTheArmDoesNotCrowdTheBodysPairsOutOfTheRows) {
  // A stale peer's sphere, grown by its age, over the whole arm, and more of them around it: their
  // pairs are all more critical than the arm's with its own body, and would fill every row. The
  // body's most critical pairs (up to kBodyRows) are kept all the same, in key order.
  Controller c;
  ASSERT_EQ(c.configure(one_baxter(Planner::kCfk)), SetupStatus::kOk);
  const CellModel& model = c.model();
  auto cycle = std::make_unique<CycleSpheres>();
  for (int a = 0; a < 2; ++a) set_arm_spheres(model, a, true, neutral(), JointVector::Constant(1.0), *cycle);
  auto in = std::make_unique<Inputs>();
  const FixedVector<Sphere, kMaxSpheresPerArm>& arm = cycle->arm[1];
  for (int i = 0; i < 4; ++i) {
    PeerSphere& p = *in->peer_spheres.append();
    p.center_m = arm[(i * 7) % arm.size()].center_m;
    p.radius_m = 1.0;  // grown by 3 m/s x 0.33 s: every arm sphere deep inside it
    p.velocity_mps.setZero();
    p.reciprocal = false;
  }
  collect_others(model, *in, *cycle);
  const double tau = 1.0, margin = 0.01;  // a long window: the torso and the pedestal are in the region
  Neighbours nb;
  gather_neighbours(model, *cycle, 1, Lookahead{tau, margin}, nb);
  // The body's pairs in the region, by the same definitions, most critical first.
  std::vector<std::pair<double, int>> body;
  std::vector<double> peer_keys;
  for_each_region_pair(model, *cycle, 1, tau, margin, [&](double key, int m, int i) {
    const OtherSphere& o = cycle->others[i];
    if (o.source == SphereSource::kStatic) body.emplace_back(key, m * 1000 + i);
    if (o.source == SphereSource::kPeer) peer_keys.push_back(key);
  });
  std::sort(body.begin(), body.end());
  std::sort(peer_keys.begin(), peer_keys.end());
  ASSERT_GT(body.size(), static_cast<std::size_t>(kBodyRows)) << "more pairs with the body than it keeps";
  ASSERT_GE(peer_keys.size(), static_cast<std::size_t>(kMaxOrcaConstraints));
  ASSERT_LT(peer_keys[kMaxOrcaConstraints - 1], body[0].first) << "the large spheres' pairs alone would fill the rows";
  const std::size_t expected = std::min<std::size_t>(kBodyRows, body.size());
  std::vector<int> kept;
  for (int k = 0; k < nb.items.size(); ++k) {
    if (cycle->others[nb.items[k].other].source == SphereSource::kStatic)
      kept.push_back(nb.items[k].sphere * 1000 + nb.items[k].other);
    if (k > 0) EXPECT_LE(nb.items[k - 1].key_m, nb.items[k].key_m);
  }
  EXPECT_EQ(nb.items.size(), kMaxOrcaConstraints);
  // (More of the body's pairs may be kept: they are measured, kMeasuredRows; the next test.)
  ASSERT_GE(kept.size(), expected);
  for (std::size_t k = 0; k < expected; ++k) EXPECT_EQ(kept[k], body[k].second) << "the body's pair " << k;
}

TEST(CfkPlanner, AStalePeersSpheresOverTheArmDoNotCrowdAnObstacleOutOfTheRows) {
  // Stale peer spheres over the whole arm (as above) and an obstacle coming at its forearm: every
  // pair with the peer is more critical than any with the obstacle, and they alone would fill the
  // rows. The most critical pairs with what was measured (up to kMeasuredRows: the obstacle's and
  // the body's) are kept all the same, in key order; the stale pairs fill the rest.
  Controller c;
  ASSERT_EQ(c.configure(one_baxter(Planner::kCfk)), SetupStatus::kOk);
  const CellModel& model = c.model();
  auto cycle = std::make_unique<CycleSpheres>();
  for (int a = 0; a < 2; ++a) set_arm_spheres(model, a, true, neutral(), JointVector::Zero(), *cycle);
  auto in = std::make_unique<Inputs>();
  const FixedVector<Sphere, kMaxSpheresPerArm>& arm = cycle->arm[1];
  for (int i = 0; i < 4; ++i) {
    PeerSphere& p = *in->peer_spheres.append();
    p.center_m = arm[(i * 7) % arm.size()].center_m;
    p.radius_m = 1.0;
    p.velocity_mps.setZero();
    p.reciprocal = false;
  }
  ArmData d;
  forward_kinematics(model.arm(1), d, neutral());
  Obstacle& ob = *in->obstacles.append();
  ob.center_m = d.body[4].p + Eigen::Vector3d(0.0, 0.0, 0.25);
  ob.radius_m = 0.08;
  ob.velocity_mps = Eigen::Vector3d(0.0, 0.0, -0.5);  // coming down on the forearm
  collect_others(model, *in, *cycle);
  ASSERT_TRUE(cycle->stale_peers);
  const double tau = 1.0, margin = 0.01;
  Neighbours nb;
  gather_neighbours(model, *cycle, 1, Lookahead{tau, margin}, nb);
  std::vector<std::pair<double, int>> measured;
  std::vector<double> peer_keys;
  int obstacle_pairs = 0;
  for_each_region_pair(model, *cycle, 1, tau, margin, [&](double key, int m, int i) {
    const OtherSphere& o = cycle->others[i];
    if (is_stale_peer(o)) {
      peer_keys.push_back(key);
    } else {
      measured.emplace_back(key, m * 1000 + i);
      obstacle_pairs += o.source == SphereSource::kObstacle;
    }
  });
  std::sort(measured.begin(), measured.end());
  std::sort(peer_keys.begin(), peer_keys.end());
  ASSERT_GT(obstacle_pairs, 0) << "the obstacle is in the arm's region";
  ASSERT_GE(peer_keys.size(), static_cast<std::size_t>(kMaxOrcaConstraints));
  ASSERT_LT(peer_keys[kMaxOrcaConstraints - 1], measured[0].first) << "the stale pairs alone would fill the rows";
  const std::size_t expected = std::min<std::size_t>(kMeasuredRows, measured.size());
  std::vector<int> kept;
  int kept_obstacle = 0, kept_stale = 0;
  for (int k = 0; k < nb.items.size(); ++k) {
    const OtherSphere& o = cycle->others[nb.items[k].other];
    if (!is_stale_peer(o)) kept.push_back(nb.items[k].sphere * 1000 + nb.items[k].other);
    kept_obstacle += o.source == SphereSource::kObstacle;
    kept_stale += is_stale_peer(o);
    if (k > 0) EXPECT_LE(nb.items[k - 1].key_m, nb.items[k].key_m);
  }
  EXPECT_EQ(nb.items.size(), kMaxOrcaConstraints);
  EXPECT_GE(kept_stale, kMaxOrcaConstraints - kMeasuredRows - kBodyRows) << "the stale pairs fill the rows left";
  EXPECT_GT(kept_obstacle, 0) << "the obstacle's pairs are in the rows";
  // Every one of the most critical measured pairs (and the body's, which may add to them: the test above).
  for (std::size_t k = 0; k < expected; ++k) {
    EXPECT_NE(std::find(kept.begin(), kept.end(), measured[k].second), kept.end()) << "the measured pair " << k;
  }
}

TEST(CfkPlanner, AnArmInsideAStalePeersSphereGoesNoDeeperButDoesNotFleeIt) {
  // The same sphere over a held arm's forearm: as a stale peer's (where the peer may be, grown by
  // its age) the arm stays; as an obstacle (where something is) it gets out.
  const auto run = [](bool stale_peer) {
    Plant p(one_baxter(Planner::kCfk));
    ArmData d;
    forward_kinematics(p.c->arm_model(1), d, p.in.arms[1].q_rad);
    const Eigen::Vector3d at = d.body[4].p;  // the right forearm
    const JointVector start = p.in.arms[1].q_rad;
    for (int k = 0; k < 100; ++k) {
      if (stale_peer) {
        EXPECT_TRUE(p.in.peer_spheres.resize(1));
        p.in.peer_spheres[0] = PeerSphere{};
        p.in.peer_spheres[0].center_m = at;
        p.in.peer_spheres[0].radius_m = 0.25;
        p.in.peer_spheres[0].reciprocal = false;
      } else {
        EXPECT_TRUE(p.in.obstacles.resize(1));
        p.in.obstacles[0] = Obstacle{at, 0.25, Eigen::Vector3d::Zero()};
      }
      p.step();
    }
    return (p.in.arms[1].q_rad - start).norm();
  };
  const double inside_peer = run(true), inside_obstacle = run(false);
  std::printf("  joint motion in 1 s: inside a stale peer's sphere %.4f rad, inside an obstacle %.4f rad\n",
              inside_peer, inside_obstacle);
  EXPECT_LT(inside_peer, 0.005);
  EXPECT_GT(inside_obstacle, 0.05);
}

TEST(CfkPlanner, APairNoJointCanMoveIsCountedNotDropped) {
  // An obstacle driven into the right shoulder's sphere on the first joint's axis: no step of
  // the arm changes that pair; it is counted and the arm reports the violation.
  Plant p(one_baxter(Planner::kCfk));
  control::ArmSpheres s;
  const int n = p.c->arm_spheres(1, neutral(), s);
  ASSERT_GT(n, 0);
  const Eigen::Vector3d shoulder = s[0].center_m;  // sphere 0 sits on the s0 axis
  EXPECT_TRUE(p.in.obstacles.resize(1));
  p.in.obstacles[0] = Obstacle{shoulder + Eigen::Vector3d(0.0, -0.16, 0.0), 0.05, Eigen::Vector3d(0.0, 0.5, 0.0)};
  p.in.arms[1].has_target = true;
  p.in.arms[1].target = target_of(p.c->arm_model(1), neutral());
  p.c->step(p.in, p.out);
  EXPECT_GT(p.out.arms[1].diagnostics.unavoidable_rows, 0);
  EXPECT_EQ(p.out.arms[1].status, ArmStatus::kUnsafe);
  EXPECT_GT(p.out.arms[1].diagnostics.violation_mps, 0.0);
}

TEST(CfkPlanner, ASphereInTheWayIsPassedAndAGoalItBlocksIsAStallThatIsEscaped) {
  Plant p(one_baxter(Planner::kCfk));
  JointVector goal = neutral();
  goal(0) = 0.5;
  const ik::Target t = target_of(p.c->arm_model(1), goal);
  const Eigen::Vector3d start = p.tool(1);
  p.in.arms[1].has_target = true;
  p.in.arms[1].target = t;
  // A static sphere halfway along the tool's way: it is passed (ORCA slides along it).
  const Eigen::Vector3d middle = 0.5 * (start + t.position_m);
  EXPECT_TRUE(p.in.obstacles.resize(1));
  p.in.obstacles[0] = Obstacle{middle, 0.12, Eigen::Vector3d::Zero()};
  double min_gap = 1e9;
  for (int k = 0; k < 600; ++k) {
    p.step();
    min_gap = std::min(min_gap, p.gap(1, middle, 0.12));
  }
  EXPECT_GT(min_gap, 0.0);
  EXPECT_LT((p.tool(1) - t.position_m).norm(), 0.01) << "around it to the goal";
  // Now a sphere right at the goal: the tool stops short, makes no progress, the planner turns
  // the arm in its null space for a while (the escape), and nothing touches.
  const Eigen::Vector3d beyond = t.position_m + 0.12 * (t.position_m - start).normalized();
  p.in.arms[1].target = target_of(p.c->arm_model(1), neutral());
  for (int k = 0; k < 300; ++k) p.step();
  p.in.arms[1].target = t;
  p.in.obstacles[0] = Obstacle{beyond, 0.1, Eigen::Vector3d::Zero()};
  int escaping = 0;
  min_gap = 1e9;
  for (int k = 0; k < 600; ++k) {
    p.step();
    escaping += p.out.arms[1].diagnostics.escaping;
    min_gap = std::min(min_gap, p.gap(1, beyond, 0.1));
  }
  std::printf("goal behind a sphere: %d cycles escaping, smallest gap %.3f m, final error %.3f m\n", escaping, min_gap,
              (p.tool(1) - t.position_m).norm());
  EXPECT_GT(min_gap, 0.0);
  EXPECT_GT(escaping, 0) << "the stall was detected";
  EXPECT_GT((p.tool(1) - t.position_m).norm(), 0.01) << "the goal is blocked: the test is what it says";
}

TEST(CfkPlanner, AFastPairLooksAsFarAheadAsItNeedsToGetClear) {
  // Escape time: min(sqrt(2 R / a), v_c / a): stepping 0.2 m aside at 2 m/s^2 takes 0.447 s; matching
  // a 0.2 m/s closing speed 0.1 s; an opening pair needs nothing.
  EXPECT_NEAR(escape_time(0.2, 2.0, 2.0), std::sqrt(0.2), 1e-12);
  EXPECT_NEAR(escape_time(0.2, 0.2, 2.0), 0.1, 1e-12);
  EXPECT_EQ(escape_time(0.2, -1.0, 2.0), 0.0);
  const Lookahead look{0.3, 0.01, 2.0, 1.5, 6.5};
  EXPECT_EQ(pair_window(look, true, 0.1), 0.3) << "a slow pair keeps tau";
  EXPECT_NEAR(pair_window(look, true, std::sqrt(0.2)), 2.0 * std::sqrt(0.2), 1e-12);
  EXPECT_EQ(pair_window(look, true, 1.0), 1.5) << "at most max_tau";
  EXPECT_EQ(pair_window(look, false, 1.0), 0.3) << "what does not move of its own accord keeps tau";
  EXPECT_EQ(pair_window(Lookahead{0.3, 0.01}, true, 1.0), 0.3) << "anticipation 0: off";
  EXPECT_NEAR(sphere_acceleration(look, 0.8), 6.5 * 0.8, 1e-12);
}

TEST(CfkPlanner, OneArmACycleSearchesForAnEvasion) {
  // A fast sphere at each held forearm at once: both arms' rows cannot hold, both want the search;
  // one arm a cycle runs it, the other goes on with its manoeuvre.
  Plant p(one_baxter(Planner::kCfk));
  control::ArmSpheres left, right;
  (void)p.c->arm_spheres(0, neutral(), left);
  (void)p.c->arm_spheres(1, neutral(), right);
  const Eigen::Vector3d v(-2.5, 0.0, 0.0);
  int both_evading = 0, searches = 0;
  for (int k = 0; k < 60; ++k) {
    EXPECT_TRUE(p.in.obstacles.resize(2));
    const double t = (k - 30) * kDt;  // both reach where the forearms were at cycle 30
    p.in.obstacles[0] = Obstacle{left[17].center_m + v * t, 0.06, v};
    p.in.obstacles[1] = Obstacle{right[17].center_m + v * t, 0.06, v};
    p.step();
    const ArmDiagnostics &l = p.out.arms[0].diagnostics, &r = p.out.arms[1].diagnostics;
    EXPECT_LE(int{l.searched} + int{r.searched}, 1) << "cycle " << k;
    searches += int{l.searched} + int{r.searched};
    both_evading += l.evading && r.evading ? 1 : 0;
  }
  std::printf("searches %d, cycles both arms evading %d\n", searches, both_evading);
  EXPECT_GT(both_evading, 0) << "the case is what it says: both arms evaded at once";
}

TEST(CfkPlanner, TheCycleStaysWithinItsWorkBound) {
  Plant p(one_baxter(Planner::kCfk));
  p.in.arms[0].has_target = p.in.arms[1].has_target = true;
  p.in.arms[0].target = target_of(p.c->arm_model(0), neutral());
  p.in.arms[1].target = target_of(p.c->arm_model(1), neutral());
  const Thrown o = at_the_elbow(p, 1.0);
  int most = 0;
  for (int k = 0; k < 300; ++k) {
    EXPECT_TRUE(p.in.obstacles.resize(1));
    p.in.obstacles[0] = Obstacle{o.at(k), o.radius, o.velocity};
    p.step();
    for (int a = 0; a < 2; ++a) {
      const ArmDiagnostics& d = p.out.arms[static_cast<unsigned>(a)].diagnostics;
      most = std::max(most, d.qp_iterations);
      EXPECT_LE(d.pairs, kMaxOrcaConstraints);
      EXPECT_NE(d.qp_status, qp::Status::kBadProblem);
    }
  }
  EXPECT_LE(most, qp::kMaxIterations);
  const CycleWork w = worst_case_work(2, 1, 0, 2, 26, 1, 18, true);
  EXPECT_EQ(w.ik_iterations, 0);
  EXPECT_EQ(w.neighbour_tests, 2L * 26 * (1 + 18 + 26));
  EXPECT_EQ(w.velocity_obstacles, 2L * kMaxOrcaConstraints);
  EXPECT_EQ(w.qp_iterations, 2L * qp::kMaxIterations);
  EXPECT_EQ(w.evasion_searches, 1);  // one arm a cycle searches
}

}  // namespace
}  // namespace cfk::control
