// The firmware's own sin/cos/atan2 against the C library: within 1 ulp over the ranges the
// kinematics uses, and IEEE special cases.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "math/trig.hpp"

namespace {

/// Distance in units in the last place between two finite doubles.
std::int64_t ulps(double a, double b) {
  if (a == b) return 0;
  std::int64_t ia, ib;
  std::memcpy(&ia, &a, sizeof a);
  std::memcpy(&ib, &b, sizeof b);
  if (ia < 0) ia = std::numeric_limits<std::int64_t>::min() - ia;
  if (ib < 0) ib = std::numeric_limits<std::int64_t>::min() - ib;
  return ia > ib ? ia - ib : ib - ia;
}

TEST(Trig, SinCosWithinOneUlpOfLibm) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> small(-8.0, 8.0), large(-2000.0, 2000.0);
  std::int64_t worst = 0;
  double worst_abs = 0.0;
  for (int i = 0; i < 1000000; ++i) {
    const double x = i % 10 == 0 ? large(rng) : small(rng);
    double s, c;
    cfk::sin_cos(x, s, c);
    worst_abs = std::max({worst_abs, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
    // Near zeros of sin/cos a relative ulp count is meaningless; compare absolutely there.
    if (std::abs(std::sin(x)) > 1e-3) worst = std::max(worst, ulps(s, std::sin(x)));
    if (std::abs(std::cos(x)) > 1e-3) worst = std::max(worst, ulps(c, std::cos(x)));
  }
  EXPECT_LE(worst, 1);
  EXPECT_LT(worst_abs, 3e-16);
}

TEST(Trig, SinCosSpecialValues) {
  double s, c;
  cfk::sin_cos(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  cfk::sin_cos(-0.0, s, c);
  EXPECT_TRUE(std::signbit(s));
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), -1e7}) {
    cfk::sin_cos(bad, s, c);
    EXPECT_TRUE(std::isnan(s) && std::isnan(c)) << bad;
  }
  cfk::sin_cos(cfk::kTrigMaxArgument_rad, s, c);
  EXPECT_LE(ulps(s, std::sin(cfk::kTrigMaxArgument_rad)), 1);
}

TEST(Trig, Atan2WithinOneUlpOfLibm) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::uniform_real_distribution<double> e(-30.0, 30.0);
  std::int64_t worst = 0;
  for (int i = 0; i < 1000000; ++i) {
    const double y = u(rng) * std::pow(10.0, i % 4 == 0 ? e(rng) : 0.0);
    const double x = u(rng) * std::pow(10.0, i % 5 == 0 ? e(rng) : 0.0);
    worst = std::max(worst, ulps(cfk::atan2(y, x), std::atan2(y, x)));
  }
  EXPECT_LE(worst, 1);
}

TEST(Trig, Atan2SpecialValues) {
  const double inf = std::numeric_limits<double>::infinity();
  const double cases[][2] = {{0.0, 0.0},  {-0.0, 0.0},     {0.0, -0.0},     {-0.0, -0.0},     {1.0, 0.0},
                             {-1.0, 0.0}, {0.0, -1.0},     {-0.0, -1.0},    {inf, inf},       {-inf, inf},
                             {inf, -inf}, {-inf, -inf},    {1.0, inf},      {1.0, -inf},      {-1.0, -inf},
                             {inf, 1.0},  {1e308, 1e-308}, {1e-308, 1e308}, {-1e-308, -1e308}};
  for (const auto& c : cases) {
    const double ours = cfk::atan2(c[0], c[1]);
    const double ref = std::atan2(c[0], c[1]);
    EXPECT_EQ(ours, ref) << "atan2(" << c[0] << ", " << c[1] << ")";
    EXPECT_EQ(std::signbit(ours), std::signbit(ref)) << "atan2(" << c[0] << ", " << c[1] << ")";
  }
  EXPECT_TRUE(std::isnan(cfk::atan2(std::nan(""), 1.0)));
  EXPECT_TRUE(std::isnan(cfk::atan2(1.0, std::nan(""))));
}

}  // namespace
