// Velocity obstacles against brute force: psi < 0 exactly when sampling t in [0, tau] finds a
// penetration; psi is the distance to the obstacle's boundary; the ORCA half-spaces exclude the
// obstacle (alone, and shared half and half); the neighbour region never culls a pair that could
// collide within tau.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "collision/rvo.hpp"

namespace cfk {
namespace {

constexpr double kDt = 0.01;

struct Pair {
  Eigen::Vector3d o_m, o_A, v_rel;
  double r_m, r_A, tau;
};

/// Smallest |p - t v| over t in [0, tau] (closed form) minus the combined radius.
double closest_approach_gap(const Pair& c, const Eigen::Vector3d& v) {
  const Eigen::Vector3d p = c.o_A - c.o_m;
  const double vv = v.squaredNorm();
  double t = vv > 0.0 ? p.dot(v) / vv : 0.0;
  t = t < 0.0 ? 0.0 : (t > c.tau ? c.tau : t);
  return (p - t * v).norm() - (c.r_m + c.r_A);
}

bool sampled_penetration(const Pair& c, const Eigen::Vector3d& v, int samples = 4001) {
  const Eigen::Vector3d p = c.o_A - c.o_m;
  for (int k = 0; k < samples; ++k) {
    const double t = c.tau * k / (samples - 1);
    if ((p - t * v).norm() < c.r_m + c.r_A) return true;
  }
  return false;
}

Pair random_pair(std::mt19937_64& rng, bool allow_overlap) {
  std::uniform_real_distribution<double> pos(-1.0, 1.0), rad(0.02, 0.25), vel(-1.0, 1.0), tau(0.2, 5.0);
  Pair c;
  do {
    c.o_m = Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
    c.o_A = Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
    c.r_m = rad(rng);
    c.r_A = rad(rng);
  } while (!allow_overlap && (c.o_A - c.o_m).norm() <= c.r_m + c.r_A);
  c.tau = tau(rng);
  // Aim a share of the velocities at the other sphere so both outcomes are well represented.
  const Eigen::Vector3d toward = (c.o_A - c.o_m) / c.tau;
  c.v_rel = Eigen::Vector3d(vel(rng), vel(rng), vel(rng)) * 0.5 + (rng() % 2 ? toward : Eigen::Vector3d::Zero());
  return c;
}

VelocityObstacle vo_of(const Pair& c) { return velocity_obstacle(c.o_m, c.r_m, c.o_A, c.r_A, c.v_rel, c.tau, kDt); }

TEST(Rvo, PsiNegativeExactlyWhenSamplingFindsAPenetration) {
  std::mt19937_64 rng(31);
  int inside = 0, outside = 0;
  for (int i = 0; i < 20000; ++i) {
    const Pair c = random_pair(rng, i % 10 == 0);
    const VelocityObstacle vo = vo_of(c);
    ASSERT_TRUE(std::isfinite(vo.psi));
    // Grazing cases cannot be resolved by sampling; the closed form covers them below.
    if (std::abs(closest_approach_gap(c, c.v_rel)) < 1e-4) continue;
    const bool penetrates = sampled_penetration(c, c.v_rel);
    EXPECT_EQ(vo.psi < 0.0, penetrates) << "pair " << i << " psi " << vo.psi;
    (penetrates ? inside : outside) += 1;
  }
  // Both outcomes must be well represented for the agreement to mean anything.
  EXPECT_GT(inside, 1500);
  EXPECT_GT(outside, 1500);
  std::printf("%d penetrating and %d clear pairs agree with sampling\n", inside, outside);
}

TEST(Rvo, PsiSignAgreesWithTheClosedFormEverywhere) {
  std::mt19937_64 rng(32);
  for (int i = 0; i < 100000; ++i) {
    const Pair c = random_pair(rng, false);
    const double gap = closest_approach_gap(c, c.v_rel);
    if (std::abs(gap) < 1e-9) continue;
    EXPECT_EQ(vo_of(c).psi < 0.0, gap < 0.0) << "pair " << i;
  }
}

TEST(Rvo, OmegaReachesTheBoundaryAndPsiIsTheDistanceToIt) {
  std::mt19937_64 rng(33);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 5000; ++i) {
    const Pair c = random_pair(rng, false);
    const VelocityObstacle vo = vo_of(c);
    ASSERT_FALSE(vo.overlapping);
    EXPECT_NEAR(vo.omega.norm(), std::abs(vo.psi), 1e-12);
    EXPECT_NEAR(vo.normal.norm(), 1.0, 1e-12);
    // v + omega is on the boundary.
    EXPECT_NEAR(closest_approach_gap(c, c.v_rel + vo.omega), 0.0, 1e-9) << "pair " << i;
    // No change of the relative velocity shorter than |psi| crosses the boundary.
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      const double gap = closest_approach_gap(c, c.v_rel + 0.999 * std::abs(vo.psi) * d);
      if (vo.psi > 0.0) {
        EXPECT_GT(gap, -1e-12) << "pair " << i;
      } else {
        EXPECT_LT(gap, 1e-12) << "pair " << i;
      }
    }
  }
}

TEST(Rvo, OrcaHalfSpaceExcludesTheObstacle) {
  std::mt19937_64 rng(34);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 3000; ++i) {
    const Pair c = random_pair(rng, false);
    const VelocityObstacle vo = vo_of(c);
    const Eigen::Vector3d v_A(u(rng) * 0.1, u(rng) * 0.1, u(rng) * 0.1);
    const Eigen::Vector3d v_m = c.v_rel + v_A;
    const HalfSpace h = orca_half_space(vo, v_m, 1.0);  // A does not avoid
    for (int k = 0; k < 50; ++k) {
      Eigen::Vector3d candidate = v_m + Eigen::Vector3d(u(rng), u(rng), u(rng));
      const double slack = h.normal.dot(candidate) - h.offset;
      if (slack < 0.0) candidate -= slack * h.normal;  // project into the half-space
      EXPECT_GT(closest_approach_gap(c, candidate - v_A), -1e-9) << "pair " << i;
    }
  }
}

TEST(Rvo, ReciprocalHalvesTogetherExcludeTheObstacle) {
  std::mt19937_64 rng(35);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < 3000; ++i) {
    const Pair c = random_pair(rng, false);
    const Eigen::Vector3d v_A(u(rng) * 0.2, u(rng) * 0.2, u(rng) * 0.2);
    const Eigen::Vector3d v_m = c.v_rel + v_A;
    const VelocityObstacle vo_m = velocity_obstacle(c.o_m, c.r_m, c.o_A, c.r_A, v_m - v_A, c.tau, kDt);
    const VelocityObstacle vo_A = velocity_obstacle(c.o_A, c.r_A, c.o_m, c.r_m, v_A - v_m, c.tau, kDt);
    EXPECT_NEAR(vo_m.psi, vo_A.psi, 1e-9);  // the obstacle is symmetric
    const HalfSpace h_m = orca_half_space(vo_m, v_m, 0.5);
    const HalfSpace h_A = orca_half_space(vo_A, v_A, 0.5);
    for (int k = 0; k < 30; ++k) {
      Eigen::Vector3d new_m = v_m + Eigen::Vector3d(u(rng), u(rng), u(rng));
      Eigen::Vector3d new_A = v_A + Eigen::Vector3d(u(rng), u(rng), u(rng));
      const double sm = h_m.normal.dot(new_m) - h_m.offset;
      if (sm < 0.0) new_m -= sm * h_m.normal;
      const double sa = h_A.normal.dot(new_A) - h_A.offset;
      if (sa < 0.0) new_A -= sa * h_A.normal;
      EXPECT_GT(closest_approach_gap(c, new_m - new_A), -1e-9) << "pair " << i;
    }
    // The jointly planned form is the same constraint on the relative velocity.
    const HalfSpace joint = orca_relative_half_space(vo_m, v_m - v_A);
    EXPECT_NEAR(joint.offset, vo_m.normal.dot(v_m - v_A + vo_m.omega), 1e-12);
  }
}

TEST(Rvo, OverlappingSpheresAreAlwaysInside) {
  std::mt19937_64 rng(36);
  for (int i = 0; i < 2000; ++i) {
    Pair c = random_pair(rng, true);
    c.o_A = c.o_m + (c.o_A - c.o_m).normalized() * 0.5 * (c.r_m + c.r_A);
    const VelocityObstacle vo = vo_of(c);
    EXPECT_TRUE(vo.overlapping);
    EXPECT_LT(vo.psi, 0.0);
    EXPECT_NEAR(vo.psi, -0.5 * (c.r_m + c.r_A) / c.tau, 1e-12);
    // ORCA's escape: the boundary point moves the spheres apart within one period.
    const Eigen::Vector3d escaped = c.v_rel + vo.omega;
    EXPECT_GE(((c.o_A - c.o_m) - kDt * escaped).norm(), c.r_m + c.r_A - 1e-9);
  }
  const VelocityObstacle same =
      velocity_obstacle(Eigen::Vector3d::Zero(), 0.1, Eigen::Vector3d::Zero(), 0.1, Eigen::Vector3d::Zero(), 1.0, kDt);
  EXPECT_TRUE(same.normal.allFinite() && same.omega.allFinite());
  EXPECT_LT(same.psi, 0.0);
}

TEST(Rvo, NeighbourRegionNeverCullsAPossibleCollision) {
  std::mt19937_64 rng(37);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> speed(0.0, 0.4), frac(0.0, 1.0);
  int culled = 0;
  for (int i = 0; i < 5000; ++i) {
    const Pair c = random_pair(rng, false);
    const double s_m = speed(rng), s_A = speed(rng);
    if (in_neighbour_region(c.o_m, c.r_m, s_m, c.o_A, c.r_A, s_A, c.tau)) continue;
    ++culled;
    for (int k = 0; k < 20; ++k) {
      // The most threatening relative velocity within the bounds points straight at A.
      const Eigen::Vector3d d = k == 0 ? Eigen::Vector3d((c.o_A - c.o_m).normalized())
                                       : Eigen::Vector3d(Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized());
      const Eigen::Vector3d v = (s_m + s_A) * (k == 0 ? 1.0 : frac(rng)) * d;
      EXPECT_GT(closest_approach_gap(c, v), 0.0) << "pair " << i;
    }
  }
  EXPECT_GT(culled, 500);
}

TEST(Approach, TimeToContactMissAndTheSideAcross) {
  // Dead-on: A 1 m ahead closing at 2 m/s, combined radius 0.2 m: touch at (1 - 0.2) / 2 s, miss 0.
  Approach a = pair_approach(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(2, 0, 0), 0.2);
  EXPECT_NEAR(a.time_to_contact_s, 0.4, 1e-12);
  EXPECT_NEAR(a.miss_m, 0.0, 1e-12);
  EXPECT_NEAR(a.closing_mps, 2.0, 1e-12);
  EXPECT_NEAR(a.across.norm(), 1.0, 1e-12);
  EXPECT_NEAR(a.across.dot(Eigen::Vector3d::UnitX()), 0.0, 1e-12) << "across is across the line of approach";
  // Offset 0.1 m in y (S_m is below A's path): the miss is 0.1 m, across points from the path to S_m (-y).
  a = pair_approach(Eigen::Vector3d(1, 0.1, 0), Eigen::Vector3d(2, 0, 0), 0.2);
  EXPECT_NEAR(a.miss_m, 0.1, 1e-12);
  EXPECT_NEAR(a.across.y(), -1.0, 1e-12);
  EXPECT_NEAR(a.time_to_contact_s, (1.0 - std::sqrt(0.04 - 0.01)) / 2.0, 1e-12);
  // Passing wide, opening, overlapping.
  EXPECT_EQ(pair_approach(Eigen::Vector3d(1, 0.3, 0), Eigen::Vector3d(2, 0, 0), 0.2).time_to_contact_s, kNever_s);
  EXPECT_EQ(pair_approach(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-2, 0, 0), 0.2).time_to_contact_s, kNever_s);
  EXPECT_EQ(pair_approach(Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(-2, 0, 0), 0.2).time_to_contact_s, 0.0);
}

TEST(Approach, TheTimeToContactIsWhereTheVelocityObstacleBegins) {
  // psi < 0 exactly when the pair touches within tau: the two constructions agree.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng)), v(2 * u(rng), 2 * u(rng), 2 * u(rng));
    const double R = 0.1 + 0.1 * (u(rng) + 1.0), tau = 0.3 + 0.5 * (u(rng) + 1.0);
    if (p.norm() <= R) continue;
    const double ttc = pair_approach(p, v, R).time_to_contact_s;
    if (std::abs(ttc - tau) < 1e-6) continue;  // on the boundary
    const VelocityObstacle vo = velocity_obstacle(Eigen::Vector3d::Zero(), R / 2, p, R / 2, v, tau, 0.01);
    EXPECT_EQ(vo.psi < 0.0, ttc < tau) << "p " << p.transpose() << " v " << v.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 19000);
}

}  // namespace
}  // namespace cfk
