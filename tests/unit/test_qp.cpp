// The dual active-set QP solver (firmware/qp/) on problems with known answers; the oracle test
// (oracle.qp_against_cvxopt) checks it against cvxopt on 12,000 random problems.

#include <cmath>
#include <cstring>
#include <new>

#include <gtest/gtest.h>

#include "math/random.hpp"
#include "qp/dual_qp.hpp"

namespace cfk::qp {
namespace {

/// min 0.5 |x|^2 - x0 - x1: the unconstrained optimum is (1, 1).
Problem two_variables() {
  Problem p;
  p.g(0) = -1.0;
  p.g(1) = -1.0;
  return p;
}

Vector unit_vector(int j, double sign = 1.0) {
  Vector v = Vector::Zero();
  v(j) = sign;
  return v;
}

TEST(DualQp, UnconstrainedMinimum) {
  const Solution s = solve(two_variables());
  EXPECT_EQ(s.status, Status::kOptimal);
  EXPECT_EQ(s.iterations, 0);
  EXPECT_NEAR(s.x(0), 1.0, 1e-15);
  EXPECT_NEAR(s.x(1), 1.0, 1e-15);
  EXPECT_NEAR(s.objective, -1.0, 1e-15);
}

TEST(DualQp, OneRowActive) {
  Problem p = two_variables();
  p.rows = 1;
  p.a[0] = -(unit_vector(0) + unit_vector(1));  // x0 + x1 <= 1
  p.b[0] = -1.0;
  const Solution s = solve(p);
  EXPECT_EQ(s.status, Status::kOptimal);
  EXPECT_NEAR(s.x(0), 0.5, 1e-15);
  EXPECT_NEAR(s.x(1), 0.5, 1e-15);
  EXPECT_NEAR(s.multiplier[0], 0.5, 1e-15);
  EXPECT_TRUE(s.in_working_set[0]);
  EXPECT_EQ(s.active, 1);
}

TEST(DualQp, RowAndBoundActiveWithTheirMultipliers) {
  Problem p = two_variables();
  p.rows = 1;
  p.a[0] = -(unit_vector(0) + unit_vector(1));
  p.b[0] = -1.0;
  p.lower(0) = 0.8;
  const Solution s = solve(p);
  EXPECT_EQ(s.status, Status::kOptimal);
  EXPECT_NEAR(s.x(0), 0.8, 1e-15);
  EXPECT_NEAR(s.x(1), 0.2, 1e-15);
  // x + g = lambda_row a + lambda_lower e0: (-0.2, -0.8) = 0.8 (-1, -1) + 0.6 (1, 0).
  EXPECT_NEAR(s.multiplier[0], 0.8, 1e-14);
  EXPECT_NEAR(s.multiplier[kMaxRows + 0], 0.6, 1e-14);
  EXPECT_NEAR(s.objective, -0.66, 1e-15);
}

TEST(DualQp, AWorkingConstraintIsDroppedWhenItsMultiplierWouldTurnNegative) {
  // H = diag(1, 100), optimum (1, 1) unconstrained. x0 <= 0.5 is the most violated and enters
  // first; x0 + x1 <= 1.3, satisfied mostly by moving the cheap x0, then pushes x0 to 0.307, and
  // the first row must leave the working set.
  Problem p;
  p.H(1, 1) = 100.0;
  p.g(0) = -1.0;
  p.g(1) = -100.0;
  p.rows = 2;
  p.a[0] = unit_vector(0, -1.0);
  p.b[0] = -0.5;
  p.a[1] = -(unit_vector(0) + unit_vector(1));
  p.b[1] = -1.3;
  const Solution s = solve(p);
  EXPECT_EQ(s.status, Status::kOptimal);
  const double lambda = 0.7 / 1.01;
  EXPECT_NEAR(s.x(0), 1.0 - lambda, 1e-14);
  EXPECT_NEAR(s.x(1), 1.0 - lambda / 100.0, 1e-14);
  EXPECT_FALSE(s.in_working_set[0]);
  EXPECT_EQ(s.multiplier[0], 0.0);
  EXPECT_NEAR(s.multiplier[1], lambda, 1e-14);
  EXPECT_EQ(s.iterations, 3) << "add, add, drop";
}

TEST(DualQp, ContradictoryRowsAreInfeasible) {
  Problem p = two_variables();
  p.rows = 2;
  p.a[0] = unit_vector(0);
  p.b[0] = 1.0;
  p.a[1] = unit_vector(0, -1.0);
  p.b[1] = -0.5;  // x0 >= 1 and x0 <= 0.5
  EXPECT_EQ(solve(p).status, Status::kInfeasible);
  Problem q = two_variables();
  q.upper(0) = 0.3;
  q.rows = 1;
  q.a[0] = unit_vector(0);
  q.b[0] = 0.4;  // beyond the box
  EXPECT_EQ(solve(q).status, Status::kInfeasible);
  Problem z = two_variables();
  z.rows = 1;
  z.a[0] = Vector::Zero();
  z.b[0] = 0.1;  // 0 >= 0.1
  EXPECT_EQ(solve(z).status, Status::kInfeasible);
  z.b[0] = -0.1;  // 0 >= -0.1: always true
  EXPECT_EQ(solve(z).status, Status::kOptimal);
}

TEST(DualQp, DuplicatedRowsAndAPinnedVariable) {
  Problem p = two_variables();
  p.lower(1) = p.upper(1) = 0.25;
  p.rows = 3;
  for (int i = 0; i < 3; ++i) {
    p.a[static_cast<unsigned>(i)] = -(1.0 + i) * (unit_vector(0) + unit_vector(1));  // x0 + x1 <= 1, three times
    p.b[static_cast<unsigned>(i)] = -(1.0 + i);
  }
  const Solution s = solve(p);
  EXPECT_EQ(s.status, Status::kOptimal);
  EXPECT_NEAR(s.x(0), 0.75, 1e-14);
  EXPECT_NEAR(s.x(1), 0.25, 1e-14);
}

TEST(DualQp, RefusesWhatIsNotAConvexProblem) {
  Problem p = two_variables();
  p.H(1, 1) = -1.0;
  EXPECT_EQ(solve(p).status, Status::kNotConvex);
  Problem nan = two_variables();
  nan.g(3) = std::nan("");
  EXPECT_EQ(solve(nan).status, Status::kBadProblem);
  Problem rows = two_variables();
  rows.rows = kMaxRows + 1;
  EXPECT_EQ(solve(rows).status, Status::kBadProblem);
  Problem box = two_variables();
  box.lower(2) = 1.0;
  box.upper(2) = 0.0;
  EXPECT_EQ(solve(box).status, Status::kBadProblem);
  EXPECT_TRUE(solve(box).x.isZero());
}

/// A planner-like problem: the box, and rows through a moving point.
Problem moving(Random& rng, double phase) {
  Problem p;
  for (int i = 0; i < kNumJoints; ++i) {
    for (int j = 0; j < kNumJoints; ++j) p.H(i, j) = (i == j ? 2.0 : 0.3) + 0.1 * std::cos(i + j);
    p.g(i) = -std::sin(phase + i);
    p.lower(i) = -0.4;
    p.upper(i) = 0.4;
  }
  p.rows = 20;
  for (int r = 0; r < p.rows; ++r) {
    for (int j = 0; j < kNumJoints; ++j) p.a[static_cast<unsigned>(r)](j) = std::cos(1.7 * r + 0.9 * j + 0.2 * phase);
    p.b[static_cast<unsigned>(r)] = -0.2 + 0.01 * rng.uniform();
  }
  return p;
}

TEST(DualQp, WarmStartGivesTheSameOptimumInFewerChanges) {
  Random rng(7);
  Solution last;
  long cold_total = 0, warm_total = 0;
  for (int k = 0; k < 200; ++k) {
    Problem p = moving(rng, 0.02 * k);
    const Solution cold = solve(p);
    ASSERT_EQ(cold.status, Status::kOptimal);
    p.preferred = last.in_working_set;
    const Solution warm = solve(p);
    ASSERT_EQ(warm.status, Status::kOptimal);
    EXPECT_LT((warm.x - cold.x).cwiseAbs().maxCoeff(), 1e-12);
    cold_total += cold.iterations;
    warm_total += warm.iterations;
    last = warm;
  }
  std::printf("working-set changes over 200 slowly moving problems: cold %ld, warm %ld\n", cold_total, warm_total);
  EXPECT_LT(warm_total, cold_total);
}

TEST(DualQp, AProblemsRowsStartAtZero) {
  // Built over memory full of NaN bit patterns, as a stack slot may hold: a row filled only in
  // the joints' part must still read 0 in the slack's column.
  alignas(Problem) unsigned char storage[sizeof(Problem)];
  std::memset(storage, 0xff, sizeof storage);
  const Problem* p = new (storage) Problem;
  for (const Vector& row : p->a) EXPECT_TRUE(row.isZero()) << row.transpose();
  p->~Problem();
}

TEST(DualQp, IdenticalProblemsGiveIdenticalBits) {
  Random a(3), b(3);
  const Solution s = solve(moving(a, 0.5)), t = solve(moving(b, 0.5));
  for (int j = 0; j < kVariables; ++j) EXPECT_EQ(s.x(j), t.x(j));
}

}  // namespace
}  // namespace cfk::qp
