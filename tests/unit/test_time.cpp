// hal::ns_of and seconds_of: the one conversion between a config's seconds and the firmware's
// integer nanoseconds. Periods add up exactly; what cannot be a span (negative, NaN) is 0, and
// what is too long for one (+Inf, 1e300 s) is clamped so that a clock reading plus it cannot wrap.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "hal/time.hpp"

namespace cfk::hal {
namespace {

TEST(Time, NsOfRoundsToTheNearestNanosecond) {
  EXPECT_EQ(ns_of(0.01), 10'000'000U);
  EXPECT_EQ(ns_of(0.001), 1'000'000U);
  EXPECT_EQ(ns_of(1.4e-9), 1U);
  EXPECT_EQ(ns_of(1.6e-9), 2U);
  EXPECT_EQ(ns_of(3.0), 3 * kNsPerSecond);
}

TEST(Time, PeriodsAddUpExactly) {
  // 0.01 s summed 100 times in double is not 1 s; 100 periods of ns_of(0.01) are.
  double sum = 0.0;
  for (int i = 0; i < 100; ++i) sum += 0.01;
  EXPECT_NE(sum, 1.0);
  EXPECT_EQ(100 * ns_of(0.01), kNsPerSecond);
}

TEST(Time, NoSpanIsZero) {
  EXPECT_EQ(ns_of(0.0), 0U);
  EXPECT_EQ(ns_of(-0.0), 0U);
  EXPECT_EQ(ns_of(-1.0), 0U);
  EXPECT_EQ(ns_of(-std::numeric_limits<double>::infinity()), 0U);
  EXPECT_EQ(ns_of(std::numeric_limits<double>::quiet_NaN()), 0U);
}

TEST(Time, TooLongIsClampedSoThatAClockPlusItCannotWrap) {
  EXPECT_EQ(ns_of(std::numeric_limits<double>::infinity()), kMaxSpanNs);
  EXPECT_EQ(ns_of(1e300), kMaxSpanNs);
  EXPECT_EQ(ns_of(1e10), kMaxSpanNs);  // 317 years: beyond 2^62 ns
  EXPECT_LT(ns_of(4e9), kMaxSpanNs);   // 127 years: still a span
  const std::uint64_t late_clock = std::numeric_limits<std::uint64_t>::max() / 2;
  EXPECT_GT(late_clock + ns_of(std::numeric_limits<double>::infinity()), late_clock);
}

TEST(Time, SecondsOfIsTheInverse) {
  EXPECT_DOUBLE_EQ(seconds_of(ns_of(0.01)), 0.01);
  EXPECT_DOUBLE_EQ(seconds_of(ns_of(2.5)), 2.5);
  EXPECT_EQ(seconds_of(0), 0.0);
}

}  // namespace
}  // namespace cfk::hal
