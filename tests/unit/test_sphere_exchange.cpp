// A cell over DDS (issue 21): the sphere broadcast through real Cyclone DDS on loopback. What one
// controller's node sends as CAN frames reaches the other as the same frames, byte for byte (the
// quantised values round-trip through the SI message); a peer's set is judged by PeerLink as a
// bus's is; a frame that is not this robot's broadcast is refused; the config's XML names the
// interface and no multicast.

#include <chrono>
#include <cstring>
#include <thread>

#include <dds/dds.h>
#include <gtest/gtest.h>

#include "cfk_msgs/msg/SphereSet.h"
#include "linux/clock.hpp"
#include "linux/dds/cell_bus.hpp"
#include "linux/dds/sphere_exchange.hpp"
#include "linux/dds/sphere_qos.hpp"
#include "linux/dds/sphere_set.hpp"
#include "node/peer_link.hpp"

namespace cfk::dds {
namespace {

std::array<control::WorldSphere, kMaxBroadcastSpheres> some_spheres(int n) {
  std::array<control::WorldSphere, kMaxBroadcastSpheres> s{};
  for (int i = 0; i < n; ++i) {
    s[static_cast<unsigned>(i)].center_m = Eigen::Vector3d(0.3 + 0.01 * i, -0.2 - 0.0013 * i, 0.1 + 0.0007 * i);
    s[static_cast<unsigned>(i)].velocity_mps = Eigen::Vector3d(0.1, -0.05 * (i % 3), 0.02);
    s[static_cast<unsigned>(i)].radius_m = 0.05 + 0.001 * i;
  }
  return s;
}

/// A domain of its own per test run, so parallel tests do not hear each other.
DdsSettings settings() {
  DdsSettings s;
  s.domain = 100 + static_cast<int>(::getpid() % 100);
  s.ros_namespace = "cfk_test";
  return s;
}

/// Frames from `x` until `n` have come or 10 s pass.
std::vector<hal::CanFrame> receive_frames(SphereExchange& x, std::size_t n) {
  std::vector<hal::CanFrame> out;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (out.size() < n && std::chrono::steady_clock::now() < until) {
    hal::CanFrame f;
    if (x.receive(f) == hal::BusStatus::kOk) {
      out.push_back(f);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  return out;
}

TEST(SphereExchange, TheCyclonesConfigurationNamesTheInterfaceAndNoMulticast) {
  DdsSettings s;
  s.interface = "veth1";
  s.peers = {"10.0.0.1", "10.0.0.2"};
  const std::string xml = cyclone_xml(s);
  EXPECT_NE(xml.find("<NetworkInterface name=\"veth1\"/>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<Peer address=\"10.0.0.2\"/>"), std::string::npos) << xml;
  EXPECT_EQ(sphere_topic("plant/cell_1", 3), "rt/plant/cell_1/robot_3/spheres");
  EXPECT_EQ(xml.find("<Security>"), std::string::npos) << xml;
}

TEST(SphereExchange, ASecuredCellsConfigurationNamesTheParticipantsOwnFiles) {
  DdsSettings s;
  s.security = "/etc/cfk/cell";
  const std::string xml = cyclone_xml(s, "robot_2");
  for (const char* part : {"<IdentityCA>file:/etc/cfk/cell/ca.cert.pem</IdentityCA>",
                           "<IdentityCertificate>file:/etc/cfk/cell/robot_2.cert.pem</IdentityCertificate>",
                           "<PrivateKey>file:/etc/cfk/cell/robot_2.key.pem</PrivateKey>",
                           "<PermissionsCA>file:/etc/cfk/cell/ca.cert.pem</PermissionsCA>",
                           "<Governance>file:/etc/cfk/cell/governance.p7s</Governance>",
                           "<Permissions>file:/etc/cfk/cell/robot_2.permissions.p7s</Permissions>"})
    EXPECT_NE(xml.find(part), std::string::npos) << part << " in " << xml;
  // A robot whose files are not there cannot join, and says which file it lacks.
  EXPECT_EQ(missing_security_file(s, "robot_2"), "/etc/cfk/cell/ca.cert.pem");
  std::string error;
  s.domain = 100 + static_cast<int>(::getpid() % 100);
  EXPECT_FALSE(SphereExchange::open(s, 2, 3, nullptr, error));
  EXPECT_NE(error.find("robot_2 cannot join the cell: no /etc/cfk/cell/ca.cert.pem"), std::string::npos) << error;
}

TEST(SphereExchange, ABroadcastArrivesAsTheSameFramesAndPeerLinkTakesIt) {
  std::string error;
  const node::PeerTiming timing{};
  auto robot0 = SphereExchange::open(settings(), 0, 2, &timing, error);
  ASSERT_TRUE(robot0) << error;
  auto robot1 = SphereExchange::open(settings(), 1, 2, &timing, error);
  ASSERT_TRUE(robot1) << error;

  // Discovery takes a moment: send until robot 1 has heard a set, then one more to compare.
  const auto spheres = some_spheres(kMaxBroadcastSpheres);
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
  std::vector<hal::CanFrame> got;
  std::uint64_t cycle = 1;
  for (; cycle < 2000 && got.empty(); ++cycle) {
    const int n = node::encode_broadcast(0, spheres.data(), kMaxBroadcastSpheres, cycle, frames);
    ASSERT_EQ(n, proto::kMaxSphereFragments);
    for (int i = 0; i < n; ++i) ASSERT_EQ(robot0->send(frames[static_cast<unsigned>(i)]), hal::BusStatus::kOk);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    hal::CanFrame f;
    if (robot1->receive(f) == hal::BusStatus::kOk) got.push_back(f);
  }
  ASSERT_FALSE(got.empty()) << "robot 1 never heard robot 0 over DDS";
  (void)receive_frames(*robot1, proto::kMaxSphereFragments - 1);  // the rest of the first set heard
  const int n = node::encode_broadcast(0, spheres.data(), kMaxBroadcastSpheres, cycle, frames);
  for (int i = 0; i < n; ++i) ASSERT_EQ(robot0->send(frames[static_cast<unsigned>(i)]), hal::BusStatus::kOk);
  const std::vector<hal::CanFrame> same = receive_frames(*robot1, static_cast<std::size_t>(n));
  ASSERT_EQ(same.size(), static_cast<std::size_t>(n));
  node::PeerLink link;
  link.configure(0, 3, timing);
  for (int i = 0; i < n; ++i) {
    const hal::CanFrame& a = frames[static_cast<unsigned>(i)];
    const hal::CanFrame& b = same[static_cast<unsigned>(i)];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.len, b.len);
    EXPECT_EQ(a.flags, b.flags);
    EXPECT_EQ(std::memcmp(a.data.data(), b.data.data(), a.len), 0) << "fragment " << i;
    EXPECT_EQ(link.on_frame(b, 1'000'000), proto::DecodeStatus::kOk);
  }
  EXPECT_TRUE(link.has_set());
  EXPECT_EQ(link.set_size(), kMaxBroadcastSpheres);
  EXPECT_EQ(link.status(1'000'000), node::PeerStatus::kFresh);
  const ExchangeCounters c0 = robot0->counters(), c1 = robot1->counters();
  EXPECT_EQ(c0.sets_published, cycle);
  EXPECT_EQ(c0.publish_failures, 0U);
  EXPECT_GE(c1.sets_received, 2U);
  EXPECT_EQ(c1.sets_refused, 0U);
  EXPECT_GE(robot1->latency_us().count(), 2U);
}

TEST(SphereExchange, InLockstepAPeersSetReachesAControllerWhoseReaderMatchedItAfterItWasSent) {
  // Discovery is not symmetric: a peer may find this controller's reader, start its first cycle and
  // send its set before this controller's reader has found the peer's writer (once in CI's
  // hil.dds_cell: 1,099 of 1,100 sets). The lockstep cell's writer keeps its last set for a reader
  // that comes late (transient-local); here the reader does not exist yet when the set is sent.
  std::string error;
  auto robot0 = SphereExchange::open(settings(), 0, 2, nullptr, error);
  ASSERT_TRUE(robot0) << error;
  const auto spheres = some_spheres(12);
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
  const int n = node::encode_broadcast(0, spheres.data(), 12, 1, frames);
  for (int i = 0; i < n; ++i) ASSERT_EQ(robot0->send(frames[static_cast<unsigned>(i)]), hal::BusStatus::kOk);
  ASSERT_EQ(robot0->counters().sets_published, 1U);

  auto robot1 = SphereExchange::open(settings(), 1, 2, nullptr, error);
  ASSERT_TRUE(robot1) << error;
  const std::vector<hal::CanFrame> got = receive_frames(*robot1, static_cast<std::size_t>(n));
  ASSERT_EQ(got.size(), static_cast<std::size_t>(n)) << "the set sent before robot 1 joined was lost";
  for (int i = 0; i < n; ++i)
    EXPECT_EQ(std::memcmp(got[static_cast<unsigned>(i)].data.data(), frames[static_cast<unsigned>(i)].data.data(),
                          frames[static_cast<unsigned>(i)].len),
              0)
        << "fragment " << i;
  EXPECT_EQ(robot1->counters().sets_received, 1U);
}

/// A set of robot 0's written by a plain Cyclone writer, stamped `age_ns` before now (negative: after).
void write_stamped(const DdsSettings& s, const std::array<control::WorldSphere, kMaxBroadcastSpheres>& spheres,
                   std::uint8_t counter, std::int64_t age_ns, dds_entity_t writer) {
  std::array<double, 8 * kValuesPerSphere> out{};
  for (unsigned i = 0; i < 8; ++i) put_sphere(node::broadcast_sphere_of(spheres[i]), out.data() + kValuesPerSphere * i);
  cfk_msgs_msg_dds__SphereSet_ sample{};
  sample.header.frame_id = const_cast<char*>("world");
  const std::int64_t stamp = dds_time() - age_ns;
  sample.header.stamp.sec = static_cast<std::int32_t>(stamp / 1'000'000'000);
  sample.header.stamp.nanosec = static_cast<std::uint32_t>(stamp % 1'000'000'000);
  sample.robot = 0;
  sample.counter = counter;
  sample.spheres._buffer = out.data();
  sample.spheres._length = sample.spheres._maximum = static_cast<std::uint32_t>(out.size());
  ASSERT_EQ(dds_write(writer, &sample), DDS_RETCODE_OK) << s.domain;
}

TEST(SphereExchange, ALateSetIsAsOldAsItsSendersStampAndPeerLinkUsesItStale) {
  // A slow peer (issue 21): its set arrives 100 ms after it was stamped. Its frames carry the time
  // it was sent, so PeerLink finds it stale (static, inflated by 3 m/s x its age), not fresh.
  std::string error;
  const node::PeerTiming timing{};
  const DdsSettings s = settings();
  auto robot1 = SphereExchange::open(s, 1, 2, &timing, error);
  ASSERT_TRUE(robot1) << error;
  const Qos qos = sphere_qos(&timing);  // robot 0's, as its controller would write
  const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(s.domain), nullptr, nullptr);
  const dds_entity_t topic = dds_create_topic(participant, &cfk_msgs_msg_dds__SphereSet__desc,
                                              sphere_topic(s.ros_namespace, 0).c_str(), nullptr, nullptr);
  const dds_entity_t writer = dds_create_writer(participant, topic, qos.get(), nullptr);
  ASSERT_GT(writer, 0);
  const auto matched = [&] {
    dds_publication_matched_status_t m{};
    return dds_get_publication_matched_status(writer, &m) == DDS_RETCODE_OK && m.current_count > 0;
  };
  for (int i = 0; i < 1000 && !matched(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(matched()) << "robot 1's reader never matched";

  const auto spheres = some_spheres(8);
  const auto heard = [&](std::uint8_t counter, std::int64_t age_ns) {
    write_stamped(s, spheres, counter, age_ns, writer);
    const std::vector<hal::CanFrame> f = receive_frames(*robot1, 2);
    const std::uint64_t now = hal::linux_clock::read(CLOCK_MONOTONIC);
    EXPECT_EQ(f.size(), 2U);
    node::PeerLink link;
    link.configure(0, 3, timing);
    for (const hal::CanFrame& x : f) EXPECT_EQ(link.on_frame(x, x.timestamp_ns), proto::DecodeStatus::kOk);
    return std::make_pair(f.empty() ? 0.0 : 1e-9 * static_cast<double>(now - f[0].timestamp_ns), link.status(now));
  };
  const auto [late_s, late] = heard(1, 100'000'000);
  EXPECT_GE(late_s, 0.100);
  EXPECT_LT(late_s, 0.500);
  EXPECT_EQ(late, node::PeerStatus::kStale);
  EXPECT_EQ(robot1->counters().sets_late, 1U);
  const auto [on_time_s, on_time] = heard(2, 0);
  EXPECT_LT(on_time_s, 0.025);
  EXPECT_EQ(on_time, node::PeerStatus::kFresh);
  const auto [future_s, future] = heard(3, -5'000'000'000);  // a clock ahead of this one: as of now
  EXPECT_LT(future_s, 0.025);
  EXPECT_EQ(future, node::PeerStatus::kFresh);
  const auto [old_s, old] = heard(4, 300'000'000);  // older than peer_silent: as good as none
  EXPECT_GE(old_s, 0.300);
  EXPECT_EQ(old, node::PeerStatus::kSilent);
  EXPECT_EQ(robot1->counters().sets_late, 2U);
  EXPECT_EQ(robot1->counters().sets_received, 4U);
  dds_delete(participant);
}

TEST(SphereExchange, ASampleThatIsNotAWholeSetOfThatRobotsIsRefusedOnReceipt) {
  // A peer's sample must hold 1..60 whole spheres (7 values each) and be the robot of its topic.
  std::string error;
  const node::PeerTiming timing{};
  const DdsSettings s = settings();
  auto robot1 = SphereExchange::open(s, 1, 2, &timing, error);
  ASSERT_TRUE(robot1) << error;
  const Qos qos = sphere_qos(&timing);
  const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(s.domain), nullptr, nullptr);
  const dds_entity_t topic = dds_create_topic(participant, &cfk_msgs_msg_dds__SphereSet__desc,
                                              sphere_topic(s.ros_namespace, 0).c_str(), nullptr, nullptr);
  const dds_entity_t writer = dds_create_writer(participant, topic, qos.get(), nullptr);
  ASSERT_GT(writer, 0);
  for (int i = 0; i < 1000; ++i) {
    dds_publication_matched_status_t m{};
    if (dds_get_publication_matched_status(writer, &m) == DDS_RETCODE_OK && m.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::array<double, 3 * kValuesPerSphere> values{};
  for (int i = 0; i < 3; ++i) put_sphere({{0.5, 0.1 * i, 0.2}, {0, 0, 0}, 0.05}, values.data() + kValuesPerSphere * i);
  const auto write = [&](std::uint8_t robot, std::uint32_t length) {
    cfk_msgs_msg_dds__SphereSet_ sample{};
    sample.header.frame_id = const_cast<char*>("world");
    const dds_time_t now = dds_time();
    sample.header.stamp.sec = static_cast<std::int32_t>(now / DDS_NSECS_IN_SEC);
    sample.header.stamp.nanosec = static_cast<std::uint32_t>(now % DDS_NSECS_IN_SEC);
    sample.robot = robot;
    sample.spheres._buffer = values.data();
    sample.spheres._length = length;
    sample.spheres._maximum = static_cast<std::uint32_t>(values.size());
    ASSERT_EQ(dds_write(writer, &sample), DDS_RETCODE_OK);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // one at a time (keep last 1)
  };
  write(0, 2 * kValuesPerSphere + 3);  // not whole spheres
  write(0, 0);                         // no sphere
  write(1, 2 * kValuesPerSphere);      // robot 1's own number on robot 0's topic
  write(0, 3 * kValuesPerSphere);      // a set
  const std::vector<hal::CanFrame> frames = receive_frames(*robot1, 1);
  ASSERT_EQ(frames.size(), 1U);  // three spheres: one fragment
  EXPECT_EQ(robot1->counters().sets_refused, 3U);
  EXPECT_EQ(robot1->counters().sets_received, 1U);
  hal::CanFrame extra;
  EXPECT_EQ(robot1->receive(extra), hal::BusStatus::kEmpty);
  dds_delete(participant);
}

TEST(SphereExchange, AFrameThatIsNotThisRobotsBroadcastIsRefused) {
  std::string error;
  auto robot0 = SphereExchange::open(settings(), 0, 2, nullptr, error);
  ASSERT_TRUE(robot0) << error;
  const auto spheres = some_spheres(8);
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
  // Robot 1's broadcast is not robot 0's to send; a fragment out of order sends nothing.
  ASSERT_EQ(node::encode_broadcast(1, spheres.data(), 8, 5, frames), 2);
  EXPECT_EQ(robot0->send(frames[0]), hal::BusStatus::kBadFrame);
  ASSERT_EQ(node::encode_broadcast(0, spheres.data(), 8, 5, frames), 2);
  EXPECT_EQ(robot0->send(frames[1]), hal::BusStatus::kBadFrame);
  hal::CanFrame corrupt = frames[0];
  corrupt.data[10] ^= 0x40U;  // the CRC no longer holds
  EXPECT_EQ(robot0->send(corrupt), hal::BusStatus::kBadFrame);
  EXPECT_EQ(robot0->counters().publish_failures, 3U);
  EXPECT_EQ(robot0->counters().sets_published, 0U);
  EXPECT_FALSE(SphereExchange::open(settings(), 2, 2, nullptr, error));
  EXPECT_NE(error.find("robot 2 of 2 is not in the cell"), std::string::npos) << error;
}

}  // namespace
}  // namespace cfk::dds
