// How a program beside the controller (cfk-tracker, cfk-task) follows the cell's time from TIME
// and SYNC (host_sim/sources/cycle_follower.hpp) across the wraps a controller left on for months
// meets: the SYNC counter's (every 240 cycles), TIME's 32-bit low word (2^32 cycles), and beyond
// TIME's 40 bits, where only SYNCs come; and with the scenario's epoch elsewhere than cycle 0.

#include <cstdint>

#include <gtest/gtest.h>

#include "proto/frames.hpp"
#include "sources/cycle_follower.hpp"

namespace cfk::sim {
namespace {

hal::CanFrame time_frame(std::uint64_t cycle) {
  hal::CanFrame f;
  EXPECT_EQ(proto::encode_time(proto::TimeFrame{cycle, 0.01}, f), proto::EncodeStatus::kOk);
  return f;
}

hal::CanFrame sync_frame(std::uint64_t cycle) {
  hal::CanFrame f;
  proto::encode_sync(proto::sync_counter_of(cycle), f);
  return f;
}

/// The first cycle at or after k whose SYNC TIME precedes.
std::uint64_t next_time(std::uint64_t k) {
  return (k + proto::kTimeEveryCycles - 1) / proto::kTimeEveryCycles * proto::kTimeEveryCycles;
}

/// The producer's traffic for cycles [from, to): TIME before every kTimeEveryCycles-th SYNC (while
/// the cycle fits 40 bits), then the SYNC; a follower that joins at `from` knows nothing until the
/// first TIME, then its cycle after each SYNC must be that cycle.
void follow(CycleFollower& c, std::uint64_t from, std::uint64_t to) {
  for (std::uint64_t k = from; k < next_time(from) && !c.known(); ++k) EXPECT_FALSE(c.on_frame(sync_frame(k)));
  for (std::uint64_t k = c.known() ? from : next_time(from); k < to; ++k) {
    if (k % proto::kTimeEveryCycles == 0 && k <= proto::kTimeCycleMax) EXPECT_FALSE(c.on_frame(time_frame(k)));
    ASSERT_TRUE(c.on_frame(sync_frame(k))) << k;
    ASSERT_EQ(c.cycle(), k);
  }
}

TEST(CycleFollower, FollowsAcrossTheThirtyTwoBitWrap) {
  CycleFollower c;
  const std::uint64_t wrap = 1ULL << 32U;
  // Joins at cycle wrap - 500 (a tracker started 497 days into the run), learns the time at the first TIME.
  follow(c, wrap - 503, wrap + 500);
  EXPECT_EQ(c.scenario_cycle(), wrap + 499);
  EXPECT_DOUBLE_EQ(c.period_s(), 0.01);
}

TEST(CycleFollower, JoinsAfterTheWrapAndBeyondFortyBitsCountsSyncsOn) {
  CycleFollower late;
  follow(late, (1ULL << 32U) + 10, (1ULL << 32U) + 300);  // joined after the wrap: TIME's high byte says so
  CycleFollower c;
  follow(c, proto::kTimeCycleMax - 9, proto::kTimeCycleMax + 600);  // no TIME past 2^40 - 1: SYNCs only
  EXPECT_EQ(c.cycle(), proto::kTimeCycleMax + 599);
}

TEST(CycleFollower, TheScenarioStartsAtItsEpoch) {
  const std::uint64_t epoch = (1ULL << 32U) - 500;
  CycleFollower c(epoch);
  EXPECT_FALSE(c.on_frame(time_frame(epoch - 10)));
  EXPECT_FALSE(c.on_frame(sync_frame(epoch - 10)));  // known, but before the scenario's time 0
  for (std::uint64_t k = epoch - 9; k < epoch; ++k) EXPECT_FALSE(c.on_frame(sync_frame(k)));
  ASSERT_TRUE(c.on_frame(sync_frame(epoch)));
  EXPECT_EQ(c.scenario_cycle(), 0U);
  follow(c, epoch + 1, epoch + 1000);
  EXPECT_EQ(c.scenario_cycle(), 999U);
}

}  // namespace
}  // namespace cfk::sim
