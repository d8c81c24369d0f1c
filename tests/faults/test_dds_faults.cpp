// Faults of a cell over DDS (issue 21) that take other processes, on the host's loopback with
// real Cyclone DDS.
//
// A slow peer, in real time: robot 1's sets reach robot 0 only through cfk-dds-relay (its own process), which holds
// each one 100 ms, its stamp unchanged, while robot 0's go the other way at once. Both controllers' sides run at 100 Hz
// for 3 s, and each feeds what it hears to a PeerLink as cfk-controller does (at the frames' timestamps). Robot 0 finds
// robot 1 stale in every cycle once heard — never fresh (a set 100 ms old is not), never silent (100 ms is less than
// peer_silent) — and counts every set late; robot 1 finds robot 0 fresh. The planner's side of a stale peer (static,
// inflated) is faults.test_faults' and the HIL cases'; a realtime cell does not run in this machine's User-Mode Linux
// guest (README, "A cell over DDS").
//
// Participants DDS Security refuses (tools/cell-certs' files): one with no certificate, one of
// another cell (its CA's identity and permissions), one with this cell's identity of robot 2 and
// permissions another CA signed. Robot 0's exchange never matches a writer of theirs nor hears a
// set, and counts each refusal Cyclone logs once (see the test for which those are).

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "linux/clock.hpp"
#include "linux/dds/sphere_exchange.hpp"
#include "node/peer_link.hpp"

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

/// A program run with CYCLONEDDS_URI=`xml` for the test's length: stopped (SIGTERM, waited for)
/// by stop() or, when an assertion ends the test first, on the way out.
class Child {
 public:
  Child(const std::vector<std::string>& args, const std::string& xml) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const std::string uri = "CYCLONEDDS_URI=" + xml;
    char* envp[] = {const_cast<char*>(uri.c_str()), nullptr};
    if (posix_spawn(&pid_, argv[0], nullptr, nullptr, argv.data(), envp) != 0) pid_ = -1;
  }
  ~Child() { (void)stop(); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  [[nodiscard]] bool running() const { return pid_ > 0; }
  /// Its exit status (0 when it exited 0); -1 when it is not running.
  int stop() {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    int status = 0;
    const pid_t waited = waitpid(pid_, &status, 0);
    const pid_t pid = pid_;
    pid_ = -1;
    if (waited != pid) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  pid_t pid_ = -1;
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
  Child relay({CFK_DDS_RELAY, "--robot", "1", "--robots", "2", "--outer", "cfk_slow", "--inner", "cfk_slow_r1",
               "--domain", std::to_string(outer.domain), "--delay-ms", std::to_string(kDelayMs), "--mode", "realtime",
               "--summary", summary},
              cyclone_xml(outer));
  ASSERT_TRUE(relay.running());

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
  EXPECT_EQ(relay.stop(), 0) << "cfk-dds-relay's exit";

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
  // The other way: on time, fresh but where this loop or the machine (ctest runs two tests at
  // once) falls 20 ms behind, which its PeerLink then rightly finds stale: 5 % of the cycles.
  EXPECT_EQ(at1.silent, 0);
  EXPECT_GE(at1.fresh, kCycles * 95 / 100);
  EXPECT_LE(c1.sets_late, static_cast<std::uint64_t>(kCycles * 5 / 100));
}

TEST(DdsRefused, ParticipantsWithoutAValidCertificateOrPermissionsAreNeverMatchedAndCounted) {
  const std::string dir = ::testing::TempDir() + "dds_refused_" + std::to_string(::getpid());
  const std::string cell = dir + "/cell", other = dir + "/other_ca";
  for (const std::string& d : {cell, other}) {
    const std::string make = std::string(CFK_CELL_CERTS) + " " + d + " --robots 3 > /dev/null";
    ASSERT_EQ(std::system(make.c_str()), 0) << make;
  }
  DdsSettings s;
  s.domain = 200 + static_cast<int>(::getpid() % 30);  // a governance covers domains up to 230
  s.ros_namespace = "cfk";
  s.security = cell;
  // The XML of a participant of these files (Cyclone's built-in security plugins).
  const auto secured = [&](const std::string& identity_dir, const std::string& permissions_dir) {
    DdsSettings open = s;
    open.security.clear();
    std::string xml = cyclone_xml(open);
    const std::string id = "file:" + identity_dir + "/", pe = "file:" + permissions_dir + "/";
    xml.replace(xml.find("</Domain>"), 0,
                "<Security><Authentication><IdentityCA>" + id + "ca.cert.pem</IdentityCA><IdentityCertificate>" + id +
                    "robot_2.cert.pem</IdentityCertificate><PrivateKey>" + id +
                    "robot_2.key.pem</PrivateKey></Authentication><AccessControl><PermissionsCA>" + pe +
                    "ca.cert.pem</PermissionsCA><Governance>" + pe + "governance.p7s</Governance><Permissions>" + pe +
                    "robot_2.permissions.p7s</Permissions></AccessControl></Security>");
    return xml;
  };
  DdsSettings open = s;
  open.security.clear();
  // No certificate; another cell's identity and permissions; this cell's robot 2 identity with
  // permissions another CA signed.
  const std::vector<std::string> xmls = {cyclone_xml(open), secured(other, other), secured(cell, other)};
  const std::string domain = std::to_string(s.domain);
  std::vector<std::unique_ptr<Child>> rogues;
  for (const std::string& xml : xmls) {
    rogues.push_back(std::make_unique<Child>(
        std::vector<std::string>{CFK_DDS_ROGUE, "--robot", "1", "--domain", domain, "--duration", "60"}, xml));
    ASSERT_TRUE(rogues.back()->running());
  }

  std::string error;
  auto robot0 = SphereExchange::open(s, 0, 2, nullptr, error);
  ASSERT_TRUE(robot0) << error;
  // Counted in the process from its start: no test before this one meets a secured participant.
  for (int i = 0; i < 3000 && robot0->participants_refused() < 1; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::seconds(2));  // a second refusal of any would count now
  // Cyclone logs a refusal only where it finds one: permissions another CA signed, always (it
  // checks them once the identity is proven); a secure participant whose governance is not this
  // cell's, when it is found before the handshake gives up; no certificate, never (dropped at
  // discovery without a word). So the forged permissions, perhaps the other cell's, never the third.
  const std::uint64_t refused = robot0->participants_refused();
  std::printf("  participants refused and counted: %llu of 3 rogues\n", static_cast<unsigned long long>(refused));
  EXPECT_GE(refused, 1U) << "the rogue with permissions another CA signed";
  EXPECT_LE(refused, 2U) << "a refused participant counted twice, or one that is not refused";
  EXPECT_EQ(robot0->peer_writers_matched(), 0U) << "robot 1's topic: no writer of theirs ever matched";
  hal::CanFrame f;
  EXPECT_EQ(robot0->receive(f), hal::BusStatus::kEmpty) << "none of their sets reached robot 0";
  for (const auto& p : rogues) EXPECT_EQ(p->stop(), 0);
  (void)std::system(("rm -rf " + dir).c_str());
}

}  // namespace
}  // namespace cfk::dds
