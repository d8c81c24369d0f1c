// A slow peer over DDS (issue 21), in real time on the host's loopback with real Cyclone DDS:
// robot 1's sets reach robot 0 only through cfk-dds-relay (its own process), which holds each one
// 100 ms, its stamp unchanged, while robot 0's go the other way at once. Both controllers' sides
// run at 100 Hz for 3 s, and each feeds what it hears to a PeerLink as cfk-controller does (at
// the frames' timestamps). Robot 0 finds robot 1 stale in every cycle once heard — never fresh (a
// set 100 ms old is not), never silent (100 ms is less than peer_silent) — and counts every set
// late; robot 1 finds robot 0 fresh. The planner's side of a stale peer (static, inflated) is
// faults.test_faults' and the HIL cases'; a realtime cell does not run in this machine's
// User-Mode Linux guest (README, "A cell over DDS").

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "linux/clock.hpp"
#include "linux/dds/sphere_exchange.hpp"
#include "node/peer_link.hpp"

extern char** environ;

namespace cfk::dds {
namespace {

constexpr std::int64_t kPeriodNs = 10'000'000;
constexpr int kCycles = 300;
constexpr int kDelayMs = 100;

struct Tally {
  int fresh = 0, stale = 0, silent = 0, never = 0;
  void add(node::PeerStatus s) {
    fresh += s == node::PeerStatus::kFresh ? 1 : 0;
    stale += s == node::PeerStatus::kStale ? 1 : 0;
    silent += s == node::PeerStatus::kSilent ? 1 : 0;
    never += s == node::PeerStatus::kNeverHeard ? 1 : 0;
  }
};

/// Every frame waiting in `x`, to `link` at its own timestamp; the link's status now.
node::PeerStatus hear(SphereExchange& x, node::PeerLink& link) {
  hal::CanFrame f;
  while (x.receive(f) == hal::BusStatus::kOk) EXPECT_EQ(link.on_frame(f, f.timestamp_ns), proto::DecodeStatus::kOk);
  return link.status(hal::linux_clock::read(CLOCK_MONOTONIC));
}

TEST(DdsSlowPeer, ASetHeld100msIsUsedStaleNeverFreshNeverSilent) {
  DdsSettings outer;
  outer.domain = 150 + static_cast<int>(::getpid() % 50);
  outer.ros_namespace = "cfk_slow";
  DdsSettings inner = outer;
  inner.ros_namespace = "cfk_slow_r1";
  const std::string summary = ::testing::TempDir() + "dds_slow_peer_relay.json";
  const std::string uri = "CYCLONEDDS_URI=" + cyclone_xml(outer);
  const std::string domain = std::to_string(outer.domain), delay = std::to_string(kDelayMs);
  const char* argv[] = {CFK_DDS_RELAY,  "--robot",       "1",           "--robots",    "2",
                        "--outer",      "cfk_slow",      "--inner",     "cfk_slow_r1", "--domain",
                        domain.c_str(), "--delay-ms",    delay.c_str(), "--mode",      "realtime",
                        "--summary",    summary.c_str(), nullptr};
  const char* envp[] = {uri.c_str(), nullptr};
  pid_t relay = 0;
  ASSERT_EQ(posix_spawn(&relay, CFK_DDS_RELAY, nullptr, nullptr, const_cast<char**>(argv), const_cast<char**>(envp)),
            0);

  std::string error;
  const node::PeerTiming timing{};
  auto robot0 = SphereExchange::open(outer, 0, 2, &timing, error);
  ASSERT_TRUE(robot0) << error;
  auto robot1 = SphereExchange::open(inner, 1, 2, &timing, error);
  ASSERT_TRUE(robot1) << error;
  for (int i = 0; i < 2000 && !(robot0->peers_matched() && robot1->peers_matched()); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(robot0->peers_matched() && robot1->peers_matched()) << "the relay never matched both sides";

  std::array<control::WorldSphere, kMaxBroadcastSpheres> spheres{};
  for (int i = 0; i < 12; ++i) {
    spheres[static_cast<unsigned>(i)].center_m = Eigen::Vector3d(0.5, 0.1 * i, 0.3);
    spheres[static_cast<unsigned>(i)].radius_m = 0.06;
  }
  node::PeerLink robot1_at_0, robot0_at_1;
  robot1_at_0.configure(1, 3, timing);
  robot0_at_1.configure(0, 3, timing);
  Tally at0, at1;
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
  auto next = std::chrono::steady_clock::now();
  for (int k = 1; k <= kCycles; ++k) {
    next += std::chrono::nanoseconds(kPeriodNs);
    std::this_thread::sleep_until(next);
    for (int robot : {0, 1}) {
      const int n = node::encode_broadcast(robot, spheres.data(), 12, static_cast<std::uint64_t>(k), frames);
      ASSERT_EQ(n, 3);
      SphereExchange& x = robot == 0 ? *robot0 : *robot1;
      for (int i = 0; i < n; ++i) ASSERT_EQ(x.send(frames[static_cast<unsigned>(i)]), hal::BusStatus::kOk);
    }
    at0.add(hear(*robot0, robot1_at_0));
    at1.add(hear(*robot1, robot0_at_1));
  }
  ::kill(relay, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(relay, &status, 0), relay);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "cfk-dds-relay's exit " << status;

  const ExchangeCounters c0 = robot0->counters(), c1 = robot1->counters();
  const record::Histogram latency = robot0->latency_us();
  std::printf(
      "  robot 0 hears robot 1 (held %d ms): fresh %d, stale %d, silent %d, not yet %d cycles; %llu sets, "
      "%llu late, latency p50 %.1f ms, p99 %.1f ms\n",
      kDelayMs, at0.fresh, at0.stale, at0.silent, at0.never, static_cast<unsigned long long>(c0.sets_received),
      static_cast<unsigned long long>(c0.sets_late), 1e-3 * latency.quantile(0.5), 1e-3 * latency.quantile(0.99));
  std::printf("  robot 1 hears robot 0 (at once): fresh %d, stale %d, silent %d, not yet %d cycles; %llu late\n",
              at1.fresh, at1.stale, at1.silent, at1.never, static_cast<unsigned long long>(c1.sets_late));
  // Robot 1's first set reaches robot 0 100 ms after it was sent: 10 cycles never heard, then stale.
  EXPECT_EQ(at0.fresh, 0);
  EXPECT_EQ(at0.silent, 0);
  EXPECT_GE(at0.never, kDelayMs / 10);
  EXPECT_EQ(at0.stale + at0.never, kCycles);
  EXPECT_GE(c0.sets_received, static_cast<std::uint64_t>(kCycles - 2 * kDelayMs / 10));
  EXPECT_EQ(c0.sets_late, c0.sets_received);
  EXPECT_GE(latency.quantile(0.5), 1000.0 * kDelayMs);
  EXPECT_LT(latency.quantile(0.5), 1000.0 * (kDelayMs + 30));
  // The other way: on time.
  EXPECT_EQ(at1.silent, 0);
  EXPECT_GE(at1.fresh, kCycles - 5);
  EXPECT_LE(c1.sets_late, 2U);
}

}  // namespace
}  // namespace cfk::dds
