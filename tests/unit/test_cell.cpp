// A cell of several controllers (issue 7): the sphere broadcast's reassembly and trust levels
// (PeerLink), and two controllers that only exchange broadcasts avoiding each other's arms
// (reciprocally) where two controllers that ignore each other collide.

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "control/controller.hpp"
#include "node/peer_link.hpp"

namespace cfk {
namespace {

using control::WorldSphere;
using node::PeerLink;
using node::PeerStatus;
using node::PeerTiming;
using proto::DecodeStatus;

constexpr std::uint64_t kPeriodNs = 10'000'000;

std::array<WorldSphere, kMaxBroadcastSpheres> some_spheres(int n) {
  std::array<WorldSphere, kMaxBroadcastSpheres> s{};
  for (int i = 0; i < n; ++i) {
    s[static_cast<unsigned>(i)].center_m = Eigen::Vector3d(0.3 + 0.01 * i, -0.2 - 0.0013 * i, 0.1 + 0.0007 * i);
    s[static_cast<unsigned>(i)].velocity_mps = Eigen::Vector3d(0.1, -0.05 * (i % 3), 0.02);
    s[static_cast<unsigned>(i)].radius_m = 0.05 + 0.001 * i;
  }
  return s;
}

struct Broadcast {
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
  int count = 0;
};

Broadcast broadcast(int robot, int n, std::uint64_t cycle) {
  Broadcast b;
  const auto s = some_spheres(n);
  b.count = node::encode_broadcast(robot, s.data(), n, cycle, b.frames);
  return b;
}

PeerLink link_to(int robot) {
  PeerLink p;
  p.configure(robot, 3, PeerTiming{});
  return p;
}

TEST(Broadcast, FragmentsReassembleAndHoldTheTrueSpheres) {
  const int n = 9;
  const Broadcast b = broadcast(1, n, 7);
  ASSERT_EQ(b.count, 3);
  PeerLink p = link_to(1);
  // Fragments in reverse order: one broadcast is complete whatever order its frames come in.
  for (int i = b.count - 1; i >= 0; --i)
    EXPECT_EQ(p.on_frame(b.frames[static_cast<unsigned>(i)], 100), DecodeStatus::kOk);
  ASSERT_TRUE(p.has_set());
  EXPECT_EQ(p.set_size(), n);
  EXPECT_EQ(p.set_sequence(), 7);
  control::Inputs in;
  EXPECT_EQ(p.add_spheres(100, in), PeerStatus::kFresh);
  ASSERT_EQ(in.peer_spheres.size(), n);
  const auto truth = some_spheres(n);
  for (int i = 0; i < n; ++i) {
    const control::PeerSphere& got = in.peer_spheres[static_cast<unsigned>(i)];
    const WorldSphere& want = truth[static_cast<unsigned>(i)];
    EXPECT_TRUE(got.reciprocal);
    // The sent sphere encloses the true one: centre error + true radius <= sent radius.
    EXPECT_LE((got.center_m - want.center_m).norm() + want.radius_m, got.radius_m + 1e-12);
    EXPECT_LT(got.radius_m - want.radius_m, 1e-3);
    EXPECT_LT((got.velocity_mps - want.velocity_mps).cwiseAbs().maxCoeff(), 0.5e-3 + 1e-12);
  }
}

TEST(Broadcast, RefusesWhatItCannotSend) {
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
  auto s = some_spheres(kMaxBroadcastSpheres);
  EXPECT_EQ(node::encode_broadcast(0, s.data(), 0, 1, frames), 0);
  EXPECT_EQ(node::encode_broadcast(0, s.data(), kMaxBroadcastSpheres + 1, 1, frames), 0);
  EXPECT_EQ(node::encode_broadcast(0, s.data(), kMaxBroadcastSpheres, 1, frames), proto::kMaxSphereFragments);
  s[5].center_m.x() = std::nan("");
  EXPECT_EQ(node::encode_broadcast(0, s.data(), 8, 1, frames), 0);
  s[5].center_m.x() = 40.0;  // beyond the signal's +-32.767 m
  EXPECT_EQ(node::encode_broadcast(0, s.data(), 8, 1, frames), 0);
}

TEST(Broadcast, RepeatedFragmentsAndReplaysAreRejectedAndCounted) {
  const Broadcast b = broadcast(2, 10, 20);
  PeerLink p = link_to(2);
  EXPECT_EQ(p.on_frame(b.frames[0], 0), DecodeStatus::kOk);
  EXPECT_EQ(p.on_frame(b.frames[1], 0), DecodeStatus::kOk);
  EXPECT_EQ(p.on_frame(b.frames[1], 0), DecodeStatus::kDuplicate);  // same fragment again
  EXPECT_EQ(p.on_frame(b.frames[2], 0), DecodeStatus::kOk);
  EXPECT_EQ(p.counters().sets, 1U);
  EXPECT_EQ(p.on_frame(b.frames[2], 0), DecodeStatus::kDuplicate);  // a fragment of a complete set
  EXPECT_EQ(p.on_frame(b.frames[0], 0), DecodeStatus::kDuplicate);  // the first one: the sequence rule
  const Broadcast old = broadcast(2, 10, 19);
  EXPECT_EQ(p.on_frame(old.frames[0], 0), DecodeStatus::kStale);
  const Broadcast far = broadcast(2, 10, 24);  // 4 ahead: more than max_delta (3)
  EXPECT_EQ(p.on_frame(far.frames[0], 0), DecodeStatus::kSequenceJump);
  hal::CanFrame other = b.frames[0];
  other.id = proto::kSphereBase + 1;
  EXPECT_EQ(p.on_frame(other, 0), DecodeStatus::kWrongId);
  hal::CanFrame flipped = broadcast(2, 10, 21).frames[0];
  flipped.data[17] ^= 0x10;
  EXPECT_EQ(p.on_frame(flipped, 0), DecodeStatus::kBadCrc);
  EXPECT_EQ(p.counters().total_rejected(), 6U);
  EXPECT_EQ(p.set_sequence(), 20);
}

TEST(Broadcast, ALostFragmentLosesThatBroadcastOnly) {
  PeerLink p = link_to(1);
  const Broadcast a = broadcast(1, 12, 30), b = broadcast(1, 12, 31);
  EXPECT_EQ(p.on_frame(a.frames[0], 0), DecodeStatus::kOk);
  EXPECT_EQ(p.on_frame(a.frames[2], 0), DecodeStatus::kOk);  // fragment 1 lost
  for (int i = 0; i < b.count; ++i) EXPECT_EQ(p.on_frame(b.frames[static_cast<unsigned>(i)], 0), DecodeStatus::kOk);
  EXPECT_EQ(p.counters().incomplete_sets, 1U);
  EXPECT_EQ(p.counters().sets, 1U);
  EXPECT_EQ(p.set_sequence(), 31);
}

TEST(Broadcast, LockstepTakesThePreviousCyclesBroadcastEvenWhenTheNextHasCome) {
  PeerLink p = link_to(1);
  auto feed = [&p](std::uint64_t cycle, double dx) {
    auto s = some_spheres(3);
    for (auto& w : s) w.center_m.x() += dx;
    std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
    const int count = node::encode_broadcast(1, s.data(), 3, cycle, frames);
    for (int i = 0; i < count; ++i) ASSERT_EQ(p.on_frame(frames[static_cast<unsigned>(i)], 0), DecodeStatus::kOk);
  };
  feed(5, 0.0);
  feed(6, 0.1);
  const std::uint8_t four = 4, five = 5, seven = 7;
  control::Inputs a, b, c, d;
  (void)p.add_spheres(0, a, &five);
  (void)p.add_spheres(0, b);
  (void)p.add_spheres(0, c, &seven);  // 6 is the most recent not newer than 7
  EXPECT_NEAR(a.peer_spheres[0].center_m.x(), some_spheres(1)[0].center_m.x(), 1e-3);
  EXPECT_NEAR(b.peer_spheres[0].center_m.x(), some_spheres(1)[0].center_m.x() + 0.1, 1e-3);
  EXPECT_EQ(c.peer_spheres[0].center_m, b.peer_spheres[0].center_m);
  EXPECT_EQ(p.add_spheres(0, d, &four), PeerStatus::kNeverHeard) << "nothing from before cycle 5";
  EXPECT_EQ(d.peer_spheres.size(), 0);
}

TEST(Broadcast, LockstepSaysSilentOfAPeerLastHeardMoreCyclesAgoThanTheSequencePlaces) {
  // A peer cut off (hil.dds_partition) for 132 cycles and more: its last set's sequence is no longer
  // at or before the wanted cycle's (modulo 256); it was heard, and is silent, not never heard.
  PeerLink p = link_to(1);
  auto s = some_spheres(3);
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
  const int count = node::encode_broadcast(1, s.data(), 3, 5, frames);
  for (int i = 0; i < count; ++i) ASSERT_EQ(p.on_frame(frames[static_cast<unsigned>(i)], 0), DecodeStatus::kOk);
  const std::uint8_t later = 5 + 140;
  control::Inputs a, b;
  EXPECT_EQ(p.add_spheres(1'400'000'000, a, &later), PeerStatus::kSilent);
  EXPECT_EQ(a.peer_spheres.size(), 0);
  EXPECT_EQ(p.add_spheres(10'000'000, b, &later), PeerStatus::kNeverHeard) << "placed nowhere, and not old";
}

TEST(Broadcast, FreshThenStaleAndInflatedThenSilent) {
  const PeerTiming t;
  PeerLink p = link_to(1);
  control::Inputs in;
  EXPECT_EQ(p.add_spheres(0, in), PeerStatus::kNeverHeard);
  EXPECT_EQ(in.peer_spheres.size(), 0);
  const Broadcast b = broadcast(1, 5, 3);
  const std::uint64_t heard = 1'000'000'000;
  for (int i = 0; i < b.count; ++i) ASSERT_EQ(p.on_frame(b.frames[static_cast<unsigned>(i)], heard), DecodeStatus::kOk);
  EXPECT_EQ(p.status(heard + t.stale_after_ns), PeerStatus::kFresh);
  const std::uint64_t age_ns = t.stale_after_ns + kPeriodNs;
  in.peer_spheres.clear();
  EXPECT_EQ(p.add_spheres(heard + age_ns, in), PeerStatus::kStale);
  ASSERT_EQ(in.peer_spheres.size(), 5);
  control::Inputs fresh;
  ASSERT_EQ(p.add_spheres(heard, fresh), PeerStatus::kFresh);
  for (int i = 0; i < 5; ++i) {
    const control::PeerSphere& s = in.peer_spheres[static_cast<unsigned>(i)];
    EXPECT_FALSE(s.reciprocal);
    EXPECT_EQ(s.velocity_mps, Eigen::Vector3d::Zero());
    EXPECT_NEAR(s.radius_m - fresh.peer_spheres[static_cast<unsigned>(i)].radius_m,
                t.max_sphere_speed_mps * 1e-9 * static_cast<double>(age_ns), 1e-12);
  }
  in.peer_spheres.clear();
  EXPECT_EQ(p.add_spheres(heard + t.silent_after_ns + 1, in), PeerStatus::kSilent);
  EXPECT_EQ(in.peer_spheres.size(), 0);
  // A peer back after its silence (restarted: its cycles count from 0 again) is taken as it is.
  const Broadcast restarted = broadcast(1, 5, 0);
  const std::uint64_t later = heard + t.silent_after_ns + 2;
  for (int i = 0; i < restarted.count; ++i)
    EXPECT_EQ(p.on_frame(restarted.frames[static_cast<unsigned>(i)], later), DecodeStatus::kOk);
  EXPECT_EQ(p.status(later), PeerStatus::kFresh);
}

// --- two controllers, one robot each, that talk only through their broadcasts ---

JointVector spread(int side) {
  JointVector q;
  q << (side == 0 ? 0.6 : -0.6), -0.8, 0.0, 1.6, 0.0, 0.8, 0.0;
  return q;
}

/// Robot 0's right arm and robot 1's left arm (robot 1 faces robot 0 from 1.3 m) swap their tool
/// positions at the same height, each planned by its own controller; `talk`: each gives the other
/// its broadcast (through the codec and a PeerLink) every cycle. Returns the smallest gap between
/// the two arms' spheres over the run.
double swap_tools(bool talk, int cycles = 500) {
  control::Setup setup;
  setup.num_robots = 2;
  setup.robot_base[1] =
      Pose{Eigen::Matrix3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(1.3, 0, 0)};
  setup.parameters.period_s = 0.01;
  std::array<std::unique_ptr<control::Controller>, 2> c{std::make_unique<control::Controller>(),
                                                        std::make_unique<control::Controller>()};
  std::array<std::unique_ptr<control::Inputs>, 2> in{std::make_unique<control::Inputs>(),
                                                     std::make_unique<control::Inputs>()};
  control::Outputs out;
  std::array<PeerLink, 2> heard{link_to(1), link_to(0)};  // heard[r]: controller r's link to the other
  for (int r = 0; r < 2; ++r) {
    setup.planned_robots = static_cast<std::uint8_t>(1U << r);
    EXPECT_EQ(c[static_cast<unsigned>(r)]->configure(setup), control::SetupStatus::kOk);
    for (int a = 0; a < 4; ++a) in[static_cast<unsigned>(r)]->arms[static_cast<unsigned>(a)].q_rad = spread(a % 2);
  }
  const int arm_of[2] = {1, 2};  // robot 0's right arm, robot 1's left arm
  const Eigen::Vector3d p0(0.55, -0.35, 0.15), p1(0.70, -0.60, 0.15);
  const Eigen::Quaterniond down(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  double min_gap = 1e9;
  for (int k = 0; k < cycles; ++k) {
    const double s = std::min(1.0, k / 300.0);
    for (int r = 0; r < 2; ++r) {
      control::Inputs& i = *in[static_cast<unsigned>(r)];
      control::ArmInput& arm = i.arms[static_cast<unsigned>(arm_of[r])];
      arm.has_target = true;
      const Eigen::Vector3d from = r == 0 ? p0 : p1, to = r == 0 ? p1 : p0;
      arm.target = ik::Target{from + s * (to - from), down};
      i.peer_spheres.clear();
      if (talk) (void)heard[static_cast<unsigned>(r)].add_spheres(static_cast<std::uint64_t>(k) * kPeriodNs, i);
    }
    std::array<std::array<WorldSphere, kMaxBroadcastSpheres>, 2> planned{};
    std::array<int, 2> n{};
    for (int r = 0; r < 2; ++r) {
      control::Controller& cr = *c[static_cast<unsigned>(r)];
      cr.step(*in[static_cast<unsigned>(r)], out);
      n[static_cast<unsigned>(r)] = cr.planned_spheres(planned[static_cast<unsigned>(r)].data(), kMaxBroadcastSpheres);
      // Ideal plant, and both controllers measure both robots' joints (for the gap below).
      for (int a = 2 * r; a < 2 * r + 2; ++a) {
        for (auto& x : in) {
          x->arms[static_cast<unsigned>(a)].q_rad = out.arms[static_cast<unsigned>(a)].q_cmd_rad;
          x->arms[static_cast<unsigned>(a)].qd_radps = out.arms[static_cast<unsigned>(a)].qd_cmd_radps;
        }
      }
    }
    for (int r = 0; r < 2; ++r) {
      std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
      const int count = node::encode_broadcast(r, planned[static_cast<unsigned>(r)].data(), n[static_cast<unsigned>(r)],
                                               static_cast<std::uint64_t>(k), frames);
      EXPECT_GT(count, 0);
      for (int f = 0; f < count; ++f) {
        EXPECT_EQ(heard[static_cast<unsigned>(1 - r)].on_frame(frames[static_cast<unsigned>(f)],
                                                               static_cast<std::uint64_t>(k) * kPeriodNs),
                  DecodeStatus::kOk);
      }
    }
    control::ArmSpheres s0{}, s1{};
    const int n0 = c[0]->arm_spheres(1, in[0]->arms[1].q_rad, s0);
    const int n1 = c[1]->arm_spheres(2, in[1]->arms[2].q_rad, s1);
    for (int i = 0; i < n0; ++i) {
      for (int j = 0; j < n1; ++j) {
        const double gap = (s0[static_cast<unsigned>(i)].center_m - s1[static_cast<unsigned>(j)].center_m).norm() -
                           s0[static_cast<unsigned>(i)].radius_m - s1[static_cast<unsigned>(j)].radius_m;
        min_gap = std::min(min_gap, gap);
      }
    }
  }
  return min_gap;
}

TEST(Cell, ControllersThatIgnoreEachOtherCollide) { EXPECT_LT(swap_tools(false), -0.02); }

TEST(Cell, ControllersThatOnlyExchangeBroadcastsAvoidEachOther) { EXPECT_GT(swap_tools(true), 0.0); }

TEST(Cell, ARobotPlannedElsewhereIsNeitherPlannedNorBroadcast) {
  control::Setup setup;
  setup.num_robots = 2;
  setup.robot_base[1].p = Eigen::Vector3d(2.0, 0, 0);
  setup.planned_robots = 0x2;
  auto c = std::make_unique<control::Controller>();
  ASSERT_EQ(c->configure(setup), control::SetupStatus::kOk);
  control::Inputs in;
  for (auto& a : in.arms) a.q_rad = spread(0);
  in.arms[0].has_target = true;  // robot 0 is not ours: ignored
  control::Outputs out;
  c->step(in, out);
  EXPECT_EQ(out.arms[0].status, control::ArmStatus::kHolding);
  std::array<WorldSphere, kMaxBroadcastSpheres> s{};
  const int n = c->planned_spheres(s.data(), kMaxBroadcastSpheres);
  control::ArmSpheres one_arm;
  EXPECT_EQ(n, 2 * c->arm_spheres(2, spread(0), one_arm));  // robot 1's two arms only
  (void)c->planned_spheres(s.data(), kMaxBroadcastSpheres);
  for (int i = 0; i < n; ++i) EXPECT_GT(s[static_cast<unsigned>(i)].center_m.x(), 1.0);  // all at robot 1
}

TEST(Cell, BadPeerSpheresAreAnInputFault) {
  auto c = std::make_unique<control::Controller>();
  control::Setup setup;
  ASSERT_EQ(c->configure(setup), control::SetupStatus::kOk);
  auto run = [&](int count, double radius, const Eigen::Vector3d& v) {
    control::Inputs in;
    in.arms[1].q_rad = in.arms[0].q_rad = spread(0);
    EXPECT_TRUE(in.peer_spheres.resize(count));
    if (count > 0) in.peer_spheres[0] = control::PeerSphere{Eigen::Vector3d(1, 0, 0), radius, v, true};
    control::Outputs out;
    c->step(in, out);
    return out.arms[1].diagnostics.input_fault;
  };
  EXPECT_EQ(run(1, 0.1, Eigen::Vector3d::Zero()), control::InputFault::kNone);
  EXPECT_EQ(run(1, std::nan(""), Eigen::Vector3d::Zero()), control::InputFault::kBadPeerSphere);
  EXPECT_EQ(run(1, 0.0, Eigen::Vector3d::Zero()), control::InputFault::kBadPeerSphere);
  EXPECT_EQ(run(1, 0.1, Eigen::Vector3d(20, 0, 0)), control::InputFault::kBadPeerSphere);
}

}  // namespace
}  // namespace cfk
