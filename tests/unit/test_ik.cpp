// IK: the racing solver on TRAC-IK's protocol (a 1,000-sample version of tools/bench ik, as a
// deterministic count), solution validity, modes, bad input, unreachable targets, determinism;
// and the parts it is made of (rotation log, box QP).

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "ik/box_qp.hpp"
#include "ik/ik.hpp"
#include "ik/pose_error.hpp"
#include "math/random.hpp"
#include "support/fixtures.hpp"

namespace cfk {
namespace {

constexpr double kTolerance = 1e-5;

ik::Target target_of(const ArmModel& model, const JointVector& q) {
  ArmData data;
  forward_kinematics(model, data, q);
  return ik::Target{data.tool.p, Eigen::Quaterniond(data.tool.R).normalized()};
}

/// Independent check of a claimed solution.
double achieved_error(const ArmModel& model, const ik::Target& t, const JointVector& q) {
  ArmData data;
  forward_kinematics(model, data, q);
  const Pose target{t.orientation.toRotationMatrix(), t.position_m};
  return pose_error_max_component(target, pose_error(target, data.tool));
}

JointVector draw(const ArmModel& model, Random& rng) {
  JointVector q;
  for (int j = 0; j < kNumJoints; ++j) q(j) = rng.uniform(model.lower_rad(j), model.upper_rad(j));
  return q;
}

TEST(Ik, TracIkProtocolThousandSamplesPerArm) {
  // Every arm of every robot type, each with the benchmark's sample set (its first 1,000).
  for (int type = 0; type < kNumRobotTypes; ++type) {
    for (int arm = 0; arm < robot_model(robot_type_at(type)).robot->num_arms; ++arm) {
      const ArmModel model = test::arm_model(robot_type_at(type), arm);
      Random rng(0xC0FFEE + static_cast<unsigned>(arm) + 100U * static_cast<unsigned>(type));
      int solved = 0;
      for (int i = 0; i < 1000; ++i) {
        const ik::Target t = target_of(model, draw(model, rng));
        ik::Options options;
        options.random_seed = static_cast<std::uint64_t>(i) + 1;
        const ik::Result r = ik::solve(model, t, joint_midpoint(model), options);
        ASSERT_TRUE(within_limits(model, r.q)) << "sample " << i;
        if (r.status == ik::Status::kSolved) {
          ++solved;
          EXPECT_LT(achieved_error(model, t, r.q), kTolerance) << "sample " << i;
          EXPECT_DOUBLE_EQ(r.error, achieved_error(model, t, r.q));
          EXPECT_NE(r.solved_by, ik::Solver::kNone);
        } else {
          EXPECT_EQ(r.status, ik::Status::kNotConverged);
          EXPECT_EQ(r.iterations, kMaxIkIterations);
        }
        EXPECT_LE(r.iterations, kMaxIkIterations);
      }
      std::printf("%s arm %d: %d / 1000 solved\n", to_string(robot_type_at(type)), arm, solved);
      EXPECT_GE(solved, 995) << to_string(robot_type_at(type)) << " arm " << arm << ": solve rate below 99.5 %";
    }
  }
}

TEST(Ik, DistanceAndManipulabilityModesReturnValidSolutions) {
  const ArmModel model = test::baxter_arm(1);
  Random rng(5);
  for (int i = 0; i < 50; ++i) {
    const JointVector q_true = draw(model, rng);
    const ik::Target t = target_of(model, q_true);
    // A seed near the true configuration: Distance mode must come back at least as close.
    JointVector seed = q_true;
    for (int j = 0; j < kNumJoints; ++j) seed(j) += rng.uniform(-0.05, 0.05);
    seed = seed.cwiseMax(model.lower_rad).cwiseMin(model.upper_rad);
    ik::Options options;
    options.mode = ik::Mode::kDistance;
    const ik::Result d = ik::solve(model, t, seed, options);
    ASSERT_EQ(d.status, ik::Status::kSolved);
    EXPECT_LT(achieved_error(model, t, d.q), kTolerance);
    EXPECT_LE((d.q - seed).norm(), (q_true - seed).norm() + 1e-3) << "sample " << i;
    EXPECT_EQ(d.iterations, kMaxIkIterations) << "Distance mode searches the whole budget";

    options.mode = ik::Mode::kManipulability;
    const ik::Result m = ik::solve(model, t, seed, options);
    ASSERT_EQ(m.status, ik::Status::kSolved);
    EXPECT_LT(achieved_error(model, t, m.q), kTolerance);
    // Manipulability mode starts as Speed mode does and keeps the first solution unless it finds
    // a better one: from the same seed it is never less manipulable than Speed mode's answer.
    const ik::Result s = ik::solve(model, t, seed, ik::Options{});
    if (s.status == ik::Status::kSolved) {
      EXPECT_GE(ik::manipulability(model, m.q), ik::manipulability(model, s.q)) << "sample " << i;
    }
  }
}

TEST(Ik, ManipulabilityModePicksTheBestSolutionItFound) {
  const ArmModel model = test::baxter_arm(0);
  Random rng(6);
  for (int i = 0; i < 20; ++i) {
    const ik::Target t = target_of(model, draw(model, rng));
    ik::Options speed;
    const ik::Result first = ik::solve(model, t, joint_midpoint(model), speed);
    ik::Options manip;
    manip.mode = ik::Mode::kManipulability;
    const ik::Result best = ik::solve(model, t, joint_midpoint(model), manip);
    if (first.status != ik::Status::kSolved) continue;
    ASSERT_EQ(best.status, ik::Status::kSolved);
    // Both start identically, so Manip1 sees Speed's first solution and keeps it unless better.
    EXPECT_GE(ik::manipulability(model, best.q), ik::manipulability(model, first.q));
    EXPECT_GE(best.solutions, 1);
  }
}

TEST(Ik, UnreachableTargetReturnsBestIterateWithinLimits) {
  for (int arm = 0; arm < 2; ++arm) {
    const ArmModel model = test::baxter_arm(arm);
    const ik::Target far{Eigen::Vector3d(2.5, arm == 0 ? 1.0 : -1.0, 0.3), Eigen::Quaterniond::Identity()};
    const ik::Result r = ik::solve(model, far, joint_midpoint(model));
    EXPECT_EQ(r.status, ik::Status::kNotConverged);
    EXPECT_TRUE(r.q.allFinite());
    EXPECT_TRUE(within_limits(model, r.q));
    EXPECT_EQ(r.iterations, kMaxIkIterations);
    EXPECT_GT(r.error, 1.0);
    EXPECT_DOUBLE_EQ(r.error, achieved_error(model, far, r.q));
    // The best iterate is reported: at least as good as the seed.
    EXPECT_LE(r.error, achieved_error(model, far, joint_midpoint(model)));
  }
}

TEST(Ik, InvalidInputIsRefused) {
  const ArmModel model = test::baxter_arm(0);
  const ik::Target good = target_of(model, joint_midpoint(model));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ik::Target t = good;

  auto expect_invalid = [&](const ik::Target& target, const JointVector& seed, const char* what) {
    const ik::Result r = ik::solve(model, target, seed);
    EXPECT_EQ(r.status, ik::Status::kInvalidInput) << what;
    EXPECT_EQ(r.iterations, 0) << what;
    EXPECT_TRUE(r.q.allFinite() && within_limits(model, r.q)) << what;
  };
  t.position_m.x() = nan;
  expect_invalid(t, joint_midpoint(model), "NaN position");
  t = good;
  t.position_m.z() = inf;
  expect_invalid(t, joint_midpoint(model), "infinite position");
  t = good;
  t.orientation.coeffs() << nan, 0, 0, 1;
  expect_invalid(t, joint_midpoint(model), "NaN quaternion");
  t = good;
  t.orientation.coeffs() *= 1.1;
  expect_invalid(t, joint_midpoint(model), "non-unit quaternion");
  t = good;
  t.orientation.coeffs().setZero();
  expect_invalid(t, joint_midpoint(model), "zero quaternion");
  JointVector seed = joint_midpoint(model);
  seed(3) = nan;
  expect_invalid(good, seed, "NaN seed");

  ik::Options bad_tolerance;
  bad_tolerance.tolerance = -1.0;
  EXPECT_EQ(ik::solve(model, good, joint_midpoint(model), bad_tolerance).status, ik::Status::kInvalidInput);
  EXPECT_EQ(ik::solve(model, good, joint_midpoint(model)).status, ik::Status::kSolved);
}

TEST(Ik, SeedOutsideTheLimitsIsClampedNotRefused) {
  const ArmModel model = test::baxter_arm(0);
  const ik::Target t = target_of(model, joint_midpoint(model));
  JointVector seed = joint_midpoint(model);
  seed(1) = 10.0;
  const ik::Result r = ik::solve(model, t, seed);
  EXPECT_EQ(r.status, ik::Status::kSolved);
  EXPECT_TRUE(within_limits(model, r.q));
}

TEST(Ik, IdenticalInputsGiveIdenticalBits) {
  const ArmModel model = test::baxter_arm(1);
  Random rng(8);
  for (int i = 0; i < 200; ++i) {
    const ik::Target t = target_of(model, draw(model, rng));
    for (ik::Mode mode : {ik::Mode::kSpeed, ik::Mode::kDistance}) {
      if (mode == ik::Mode::kDistance && i % 10 != 0) continue;
      ik::Options options;
      options.mode = mode;
      options.random_seed = static_cast<std::uint64_t>(i);
      const ik::Result a = ik::solve(model, t, joint_midpoint(model), options);
      const ik::Result b = ik::solve(model, t, joint_midpoint(model), options);
      EXPECT_EQ(std::memcmp(a.q.data(), b.q.data(), sizeof(double) * kNumJoints), 0);
      EXPECT_EQ(a.iterations, b.iterations);
      EXPECT_EQ(a.status, b.status);
    }
  }
}

TEST(Ik, TrackingFromThePreviousSolutionTakesFewIterations) {
  const ArmModel model = test::baxter_arm(0);
  JointVector q = joint_midpoint(model);
  JointVector solution = q;
  int total_iterations = 0;
  for (int k = 1; k <= 500; ++k) {  // 5 s at 100 Hz
    const double t = 0.01 * k;
    for (int j = 0; j < kNumJoints; ++j) {
      q(j) = joint_midpoint(model)(j) + 0.3 * std::sin(0.8 * t + j);
    }
    const ik::Result r = ik::solve(model, target_of(model, q), solution);
    ASSERT_EQ(r.status, ik::Status::kSolved) << "step " << k;
    solution = r.q;
    total_iterations += r.iterations;
  }
  EXPECT_LT(total_iterations, 500 * 8);
}

TEST(PoseError, RotationLogInvertsExponentialIncludingNearPi) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, 3.14159265358979);
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    double a = angle(rng);
    if (i % 4 == 0) a = 3.14159265358979 - std::pow(10.0, -1.0 - (i % 13));  // close to pi
    if (i % 4 == 1) a = std::pow(10.0, -1.0 - (i % 15));                     // close to 0
    const Eigen::Matrix3d R = Eigen::AngleAxisd(a, axis).toRotationMatrix();
    const Eigen::Vector3d w = rotation_log(R);
    EXPECT_NEAR(w.norm(), a, 1e-9) << "angle " << a;
    const Eigen::Matrix3d back =
        Eigen::AngleAxisd(w.norm(), w.norm() > 0 ? Eigen::Vector3d(w.normalized()) : axis).toRotationMatrix();
    EXPECT_LT((back - R).cwiseAbs().maxCoeff(), 1e-9) << "angle " << a;
  }
  EXPECT_EQ(rotation_log(Eigen::Matrix3d::Identity()).norm(), 0.0);
}

/// Reference: projected gradient descent with a tiny step, many iterations.
QpVector brute_force_box_qp(const QpMatrix& H, const QpVector& g, const QpVector& lo, const QpVector& hi) {
  QpVector x = QpVector::Zero();
  const double step = 1.0 / H.eigenvalues().real().maxCoeff();
  for (int k = 0; k < 30000; ++k) x = (x - step * (H * x + g)).cwiseMax(lo).cwiseMin(hi);
  return x;
}

TEST(BoxQp, MatchesProjectedGradientAndSatisfiesKkt) {
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int active_seen = 0;
  for (int trial = 0; trial < 300; ++trial) {
    QpMatrix A;
    for (int i = 0; i < kNumJoints * kNumJoints; ++i) A.data()[i] = u(rng);
    const QpMatrix H = A * A.transpose() + 0.1 * QpMatrix::Identity();
    QpVector g, lo, hi;
    for (int i = 0; i < kNumJoints; ++i) {
      g(i) = 3.0 * u(rng);
      lo(i) = -std::abs(u(rng));
      hi(i) = std::abs(u(rng));
    }
    if (trial % 7 == 0) lo(trial % kNumJoints) = 0.0;  // a variable starting on its bound
    QpVector x;
    int iterations = 0;
    ASSERT_EQ(solve_box_qp(H, g, lo, hi, x, iterations), BoxQpStatus::kOptimal) << trial;
    EXPECT_LE(iterations, kMaxBoxQpIterations);
    const QpVector reference = brute_force_box_qp(H, g, lo, hi);
    EXPECT_LT((x - reference).cwiseAbs().maxCoeff(), 1e-6) << trial;
    const QpVector grad = H * x + g;
    for (int i = 0; i < kNumJoints; ++i) {
      EXPECT_GE(x(i), lo(i));
      EXPECT_LE(x(i), hi(i));
      if (x(i) == lo(i)) {
        EXPECT_GE(grad(i), -1e-9);
        ++active_seen;
      } else if (x(i) == hi(i)) {
        EXPECT_LE(grad(i), 1e-9);
        ++active_seen;
      } else {
        EXPECT_NEAR(grad(i), 0.0, 1e-9);
      }
    }
  }
  EXPECT_GT(active_seen, 100) << "the cases must exercise active bounds";
}

TEST(BoxQp, RefusesAnIndefiniteHessian) {
  QpMatrix H = QpMatrix::Identity();
  H(2, 2) = -1.0;
  QpVector x;
  int iterations = 0;
  EXPECT_EQ(solve_box_qp(H, QpVector::Ones(), -QpVector::Ones(), QpVector::Ones(), x, iterations),
            BoxQpStatus::kNotPositive);
  EXPECT_EQ(x, QpVector::Zero());
}

}  // namespace
}  // namespace cfk
