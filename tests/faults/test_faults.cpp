// Fault injection (issue 7, ctest label `faults`): the firmware's controller node and drive nodes
// on an in-memory bus (VirtualCell), each case one kind of fault with its stated expectation.
// Every case ends with the same checks (expect_sound): no setpoint was ever applied that a
// controller did not send, no arm moved further in a period than the drive's step check allows,
// and every frame delivered to a drive, a controller's arm link or a peer link is accounted for
// by that receiver's counters (used, or rejected with a reason).

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "faults/virtual_cell.hpp"
#include "kinematics/kinematics.hpp"

namespace cfk::test {
namespace {

using proto::DecodeStatus;

sim::Scenario scenario(const std::string& name) {
  return sim::load_scenario(std::string(CFK_SCENARIOS_DIR) + "/" + name + ".json");
}

constexpr int kRightArm = 1;   // node 2
constexpr int kFaultAt = 300;  // 3 s into pick_and_place_right: the right arm is moving

std::uint32_t id_of(const hal::CanFrame& f) { return hal::standard_id(f); }
bool is_command(const hal::CanFrame& f, int arm) {
  return id_of(f) == proto::kCommandBase + static_cast<std::uint32_t>(proto::node_of_arm(arm));
}
bool is_state(const hal::CanFrame& f, int arm) {
  return id_of(f) == proto::kStateBase + static_cast<std::uint32_t>(proto::node_of_arm(arm));
}

/// Counts the frames delivered to each kind of receiver, for the accounting check.
struct Tally {
  std::vector<std::uint32_t> commands, syncs, nmts;  // per drive: frames on its command id, SYNC, NMT
  std::vector<std::uint32_t> link_frames;            // per arm: state/EMCY/heartbeat frames of its node
  std::vector<std::uint32_t> sphere_frames;          // per robot: its broadcast frames
  std::vector<std::uint32_t> target_frames;          // per arm: frames on its target id
  std::uint32_t tracker_frames = 0;                  // frames on the tracker's id
};

/// Wraps a hook so that whatever it delivers is tallied.
FaultHook tallying(VirtualCell& cell, Tally& t, FaultHook inner) {
  const int arms = cell.num_arms();
  t.commands.assign(static_cast<std::size_t>(arms), 0);
  t.syncs.assign(static_cast<std::size_t>(arms), 0);
  t.nmts.assign(static_cast<std::size_t>(arms), 0);
  t.link_frames.assign(static_cast<std::size_t>(arms), 0);
  t.sphere_frames.assign(static_cast<std::size_t>(cell.num_robots()), 0);
  t.target_frames.assign(static_cast<std::size_t>(arms), 0);
  t.tracker_frames = 0;
  return [&t, inner, arms](std::uint64_t tick, const Sender& from, const hal::CanFrame& f, std::vector<Delivery>& out) {
    const std::size_t before = out.size();
    if (inner) {
      inner(tick, from, f, out);
    } else {
      out.push_back(Delivery{f, 0});
    }
    for (std::size_t i = before; i < out.size(); ++i) {
      const hal::CanFrame& d = out[i].frame;
      const std::uint32_t id = id_of(d);
      if ((d.flags & hal::kFrameError) != 0U) continue;
      for (int a = 0; a < arms; ++a) {
        const auto n = static_cast<std::uint32_t>(proto::node_of_arm(a));
        if (id == proto::kCommandBase + n) ++t.commands[static_cast<std::size_t>(a)];
        if (id == proto::kSyncId) ++t.syncs[static_cast<std::size_t>(a)];
        if (id == proto::kNmtId) ++t.nmts[static_cast<std::size_t>(a)];
        if (id == proto::kStateBase + n || id == proto::kEmcyBase + n || id == proto::kHeartbeatBase + n) {
          ++t.link_frames[static_cast<std::size_t>(a)];
        }
        if (id == proto::kTargetBase + n) ++t.target_frames[static_cast<std::size_t>(a)];
      }
      if (id == proto::kObstacleId) ++t.tracker_frames;
      for (std::size_t r = 0; r < t.sphere_frames.size(); ++r) {
        if (id == proto::kSphereBase + r) ++t.sphere_frames[r];
      }
    }
  };
}

std::uint32_t sum(const std::array<std::uint32_t, proto::kNumDecodeStatus>& a) {
  std::uint32_t n = 0;
  for (std::size_t i = 1; i < a.size(); ++i) n += a[i];
  return n;
}
std::uint32_t sum(const std::array<std::uint32_t, drive::kNumCommandRefusals>& a) {
  std::uint32_t n = 0;
  for (std::uint32_t x : a) n += x;
  return n;
}

/// The checks every case ends with (see the file comment). `tally` counts what was delivered
/// while the hook was installed (from the start).
void expect_sound(VirtualCell& cell, const Tally& t, double step_bound = 1.0) {
  cell.drain();
  EXPECT_EQ(cell.foreign_setpoints(), 0) << "a setpoint no controller sent was applied";
  EXPECT_LE(cell.step_ratio_max(), step_bound + 1e-9) << "an arm moved further in a period than allowed";
  for (int a = 0; a < cell.num_arms(); ++a) {
    const drive::DriveCounters& c = cell.drive(a).counters();
    EXPECT_EQ(c.commands_accepted + sum(c.command_rejected) + sum(c.command_refused),
              t.commands[static_cast<std::size_t>(a)])
        << "drive " << a << ": every command frame accepted, rejected or refused";
    EXPECT_EQ(c.syncs + sum(c.sync_rejected), t.syncs[static_cast<std::size_t>(a)]) << "drive " << a << ": SYNC frames";
  }
  for (int i = 0; i < cell.num_controllers(); ++i) {
    if (!cell.controller_alive[static_cast<std::size_t>(i)]) continue;  // killed: its counters stopped
    node::ControllerNode& n = cell.node(i);
    for (int a = 0; a < cell.num_arms(); ++a) {
      if (!n.commands_arm(a)) continue;
      const node::LinkCounters& l = n.link(a).counters();
      EXPECT_EQ(l.states + l.emcy + l.heartbeats + l.total_rejected(), t.link_frames[static_cast<std::size_t>(a)])
          << "controller " << i << ", arm " << a << ": every state, EMCY and heartbeat frame used or rejected";
      const node::TargetCounters& tc = n.target_link(a).counters();
      EXPECT_EQ(tc.accepted + tc.total_rejected(), t.target_frames[static_cast<std::size_t>(a)])
          << "controller " << i << ", arm " << a << ": every target frame used or rejected";
    }
    const node::TrackerCounters& tr = n.tracker().counters();
    EXPECT_EQ(tr.fragments + tr.total_rejected(), t.tracker_frames)
        << "controller " << i << ": every obstacle-list frame used or rejected";
    if (i > 0) {  // controller 0 sends the SYNC; the others hear every SYNC frame the drives hear
      EXPECT_EQ(n.counters().syncs_seen + n.counters().sync_rejected, t.syncs[0])
          << "controller " << i << ": SYNC frames";
    }
    for (int p = 0; p < n.num_peers(); ++p) {
      const node::PeerLink& pl = n.peer(p);
      EXPECT_EQ(pl.counters().fragments + pl.counters().total_rejected(),
                t.sphere_frames[static_cast<std::size_t>(pl.robot())])
          << "controller " << i << ", peer " << pl.robot() << ": every broadcast frame used or rejected";
    }
  }
}

/// pick_and_place_right with one controller, started, the hook installed (tallying).
struct OneArm {
  explicit OneArm(FaultHook inner = nullptr) : cell(scenario("pick_and_place_right"), false) {
    cell.hook = tallying(cell, tally, std::move(inner));
    EXPECT_TRUE(cell.start());
  }
  void run_to_end() {
    const int cycles = static_cast<int>(std::lround(cell.scenario().duration_s / cell.scenario().parameters.period_s));
    cell.run(cycles - cell.cycle());
  }
  const drive::DriveCounters& drive() { return cell.drive(kRightArm).counters(); }
  Tally tally;
  VirtualCell cell;
};

/// A hook that applies `f` to frames of cycles [from, to) only (tick 2k and 2k+1 are cycle k).
FaultHook during(int from, int to, std::function<void(const Sender&, const hal::CanFrame&, std::vector<Delivery>&)> f) {
  return [=](std::uint64_t tick, const Sender& s, const hal::CanFrame& frame, std::vector<Delivery>& out) {
    const long cycle = (static_cast<long>(tick) - 100) / 2;
    if (cycle >= from && cycle < to) {
      f(s, frame, out);
    } else {
      out.push_back(Delivery{frame, 0});
    }
  };
}

/// Drops the frames `which` selects during cycles [from, from + cycles).
FaultHook drop(int from, int cycles, std::function<bool(const hal::CanFrame&)> which) {
  return during(from, from + cycles, [which](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    if (!which(f)) out.push_back(Delivery{f, 0});
  });
}
bool right_command(const hal::CanFrame& f) { return is_command(f, kRightArm); }
bool right_state(const hal::CanFrame& f) { return is_state(f, kRightArm); }

// ---------------------------------------------------------------------------------------------

TEST(Faults, TheChecksSeeAForgedCommand) {
  // The checks themselves: a command whose positions were changed and whose CRC was recomputed
  // (a valid frame no controller sent) is applied by the drive, and expect_sound's check finds it.
  OneArm r(during(kFaultAt, kFaultAt + 1, [](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    hal::CanFrame g = f;
    if (is_command(f, kRightArm)) {
      g.data[proto::kCmdPosition] = static_cast<std::uint8_t>(g.data[proto::kCmdPosition] + 1);  // 1e-4 rad on joint 0
      const std::uint16_t crc = proto::frame_crc(g.id, g.data.data(), proto::kCmdCrc);
      g.data[proto::kCmdCrc] = static_cast<std::uint8_t>(crc & 0xFFU);
      g.data[proto::kCmdCrc + 1] = static_cast<std::uint8_t>(crc >> 8U);
    }
    out.push_back(Delivery{g, 0});
  }));
  r.cell.run(kFaultAt + 5);
  EXPECT_EQ(r.cell.foreign_setpoints(), 1);
}

TEST(Faults, NoFaultRunIsCleanAndReachesTheGoal) {
  OneArm r;
  r.run_to_end();
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  EXPECT_EQ(r.drive().timeouts, 0U);
  EXPECT_EQ(sum(r.drive().command_rejected), 0U);
  const node::LockstepCounters& l = r.cell.lockstep(0);
  EXPECT_EQ(l.states_timeouts + l.target_waits_given_up + l.peer_waits_given_up, 0U)
      << "the exchange never waited in vain";
  expect_sound(r.cell, r.tally);
}

TEST(Faults, CommandSilenceHoldsAfterTheTimeoutAndResumesWithoutAJump) {
  // 40 periods (0.4 s) without a command to the right arm, from mid-motion.
  OneArm r(drop(kFaultAt, 40, right_command));
  r.cell.run(kFaultAt + 20);
  EXPECT_EQ(r.cell.drive(kRightArm).state(), proto::DriveState::kHold) << "held 0.2 s after the last command";
  EXPECT_EQ(r.drive().timeouts, 1U);
  r.cell.drain();
  EXPECT_EQ(r.cell.node(0).link(kRightArm).last_emcy().code, proto::EmcyCode::kCommandTimeout)
      << "the controller heard why";
  const JointVector held = r.cell.q(kRightArm);
  r.cell.run(19);
  EXPECT_EQ(r.cell.q(kRightArm), held) << "no motion while holding";
  r.run_to_end();
  EXPECT_EQ(r.cell.drive(kRightArm).state(), proto::DriveState::kEnabled) << "resumed";
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  EXPECT_EQ(sum(r.drive().command_refused), 0U);
  expect_sound(r.cell, r.tally);
}

TEST(Faults, StateSilenceStopsTheControllerCommandingThatArmThenRecovers) {
  OneArm r(drop(kFaultAt, 40, right_state));
  r.cell.run(kFaultAt + 40);
  const node::NodeCounters& n = r.cell.node(0).counters();
  // Stale after 5 periods without a state: no target, no command for that arm (the controller's
  // fault reaction); the drive holds on its own once its watchdog expires.
  EXPECT_GE(n.stale_cycles, 30U);
  EXPECT_EQ(r.drive().timeouts, 1U);
  EXPECT_GE(r.cell.lockstep(0).states_timeouts, 30U) << "the exchange waited for each missing state, then went on";
  r.run_to_end();
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  expect_sound(r.cell, r.tally);
}

void delayed_commands(int delay_ticks, double step_bound) {
  OneArm r(
      during(kFaultAt, kFaultAt + 50, [delay_ticks](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
        out.push_back(Delivery{f, is_command(f, kRightArm) ? delay_ticks : 0});
      }));
  r.run_to_end();
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  EXPECT_EQ(sum(r.drive().command_refused), 0U) << "no setpoint beyond one period's travel was even offered";
  expect_sound(r.cell, r.tally, step_bound);
  std::printf("  delay %.1f periods: applied %u, superseded %u, syncs without command %u, rejected %u, timeouts %u\n",
              0.5 * delay_ticks, r.drive().commands_applied, r.drive().commands_superseded,
              r.drive().syncs_without_command, sum(r.drive().command_rejected), r.drive().timeouts);
}

// Half a period: every command arrives after its SYNC and is applied one period late.
TEST(Faults, CommandsDelayedHalfAPeriod) { delayed_commands(1, 1.0); }
// One period: a late command and the next arrive before the same SYNC; the newer one wins.
TEST(Faults, CommandsDelayedOnePeriod) { delayed_commands(2, 1.0); }
// 2.5 periods: applied three periods late. When the delay ends, the fresh commands are ahead of
// the last accepted by more than max_delta (rejected, counted) until the late ones have come.
TEST(Faults, CommandsDelayedTwoAndAHalfPeriods) { delayed_commands(5, 1.0); }

// The drive takes a command whose sequence is up to max_delta (3) ahead of the last: up to two
// lost in a row are bridged; from three on the stream counts as lost (each later command is a
// sequence jump, rejected) until the watchdog holds the arm and the sequence restarts.
TEST(Faults, DropBurstsAroundTheThreshold) {
  for (int n : {1, 2, 3}) {
    OneArm r(drop(kFaultAt, n, right_command));
    r.run_to_end();
    const drive::DriveCounters& c = r.drive();
    EXPECT_TRUE(r.cell.goal_reached(kRightArm)) << n;
    if (n <= 2) {
      EXPECT_EQ(c.timeouts, 0U) << n;
      EXPECT_EQ(sum(c.command_rejected), 0U) << n;
      EXPECT_EQ(c.syncs_without_command, static_cast<std::uint32_t>(n)) << n;
    } else {
      EXPECT_EQ(c.timeouts, 1U) << n;
      EXPECT_GT(c.command_rejected[static_cast<std::size_t>(DecodeStatus::kSequenceJump)], 0U) << n;
    }
    expect_sound(r.cell, r.tally);
  }
}

TEST(Faults, DuplicatedCommandsAreRejectedOnce) {
  OneArm r(during(kFaultAt, kFaultAt + 50, [](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    out.push_back(Delivery{f, 0});
    if (is_command(f, kRightArm)) out.push_back(Delivery{f, 0});
  }));
  r.run_to_end();
  EXPECT_EQ(r.drive().command_rejected[static_cast<std::size_t>(DecodeStatus::kDuplicate)], 50U);
  EXPECT_EQ(r.drive().timeouts, 0U);
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  expect_sound(r.cell, r.tally);
}

TEST(Faults, ReorderedCommandsTheOlderIsRejectedAsStale) {
  // Every other command is held back and sent right after the next one.
  auto held = std::make_shared<std::vector<hal::CanFrame>>();
  auto count = std::make_shared<int>(0);
  OneArm r(
      during(kFaultAt, kFaultAt + 40, [held, count](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
        if (!is_command(f, kRightArm)) {
          out.push_back(Delivery{f, 0});
        } else if ((*count)++ % 2 == 0) {
          held->push_back(f);
        } else {
          out.push_back(Delivery{f, 0});
          for (const auto& h : *held) out.push_back(Delivery{h, 0});
          held->clear();
        }
      }));
  r.run_to_end();
  EXPECT_EQ(r.drive().command_rejected[static_cast<std::size_t>(DecodeStatus::kStale)], 20U);
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  expect_sound(r.cell, r.tally);
}

TEST(Faults, ReplayedCommandsAreRejectedAsStale) {
  // Commands recorded around cycle 250 are replayed, verbatim, 100 cycles later.
  auto recorded = std::make_shared<std::vector<hal::CanFrame>>();
  OneArm r([recorded](std::uint64_t tick, const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    const long cycle = (static_cast<long>(tick) - 100) / 2;
    out.push_back(Delivery{f, 0});
    if (!is_command(f, kRightArm)) return;
    if (cycle >= 250 && cycle < 260) recorded->push_back(f);
    if (cycle >= 350 && cycle < 360) out.push_back(Delivery{(*recorded)[static_cast<std::size_t>(cycle - 350)], 0});
  });
  r.run_to_end();
  // 100 cycles back is (seq - last) mod 256 = 156: behind, so stale.
  EXPECT_EQ(r.drive().command_rejected[static_cast<std::size_t>(DecodeStatus::kStale)], 10U);
  expect_sound(r.cell, r.tally);
}

/// The command re-sealed with another sequence (so only the sequence is wrong).
hal::CanFrame with_sequence(const hal::CanFrame& f, std::uint8_t seq) {
  hal::CanFrame g = f;
  g.data[proto::kCmdSequence] = seq;
  const std::uint16_t crc = proto::frame_crc(g.id, g.data.data(), proto::kCmdCrc);
  g.data[proto::kCmdCrc] = static_cast<std::uint8_t>(crc & 0xFFU);
  g.data[proto::kCmdCrc + 1] = static_cast<std::uint8_t>(crc >> 8U);
  return g;
}

TEST(Faults, ASequenceJumpPastMaxDeltaIsRejected) {
  OneArm r(during(kFaultAt, kFaultAt + 1, [](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    out.push_back(Delivery{
        is_command(f, kRightArm) ? with_sequence(f, static_cast<std::uint8_t>(f.data[proto::kCmdSequence] + 4)) : f,
        0});
  }));
  r.run_to_end();
  EXPECT_EQ(r.drive().command_rejected[static_cast<std::size_t>(DecodeStatus::kSequenceJump)], 1U);
  EXPECT_EQ(r.drive().timeouts, 0U) << "the next command is two ahead of the last accepted: taken";
  expect_sound(r.cell, r.tally);
}

TEST(Faults, OneBitFlippedAtEveryBytePositionIsABadCrc) {
  // A corrupted copy of 32 commands (byte i, bit i mod 8), of 48 states (the controller's side),
  // each next to the intact frame: every copy is rejected by its CRC, the run is unchanged.
  OneArm r(during(kFaultAt, kFaultAt + 48, [](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    out.push_back(Delivery{f, 0});
    static int command_byte = 0, state_byte = 0;
    const bool command = is_command(f, kRightArm) && command_byte < proto::kCommandLen;
    const bool state = is_state(f, kRightArm) && state_byte < proto::kStateLen;
    if (!command && !state) return;
    int& byte = command ? command_byte : state_byte;
    hal::CanFrame g = f;
    g.data[static_cast<std::size_t>(byte)] ^= static_cast<std::uint8_t>(1U << (byte % 8));
    ++byte;
    out.push_back(Delivery{g, 0, true});
  }));
  r.run_to_end();
  EXPECT_EQ(r.drive().command_rejected[static_cast<std::size_t>(DecodeStatus::kBadCrc)],
            static_cast<std::uint32_t>(proto::kCommandLen));
  EXPECT_EQ(r.cell.node(0).link(kRightArm).counters().rejected[static_cast<std::size_t>(DecodeStatus::kBadCrc)],
            static_cast<std::uint32_t>(proto::kStateLen));
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  expect_sound(r.cell, r.tally);
}

TEST(Faults, WrongLengthsFormatsRtrAndExtendedIds) {
  // Beside one command: the same bytes as FD 24 and FD 48, as a classic frame of 8, as an RTR, and
  // on the extended id 0x202; each is rejected for its own reason.
  OneArm r(during(kFaultAt, kFaultAt + 1, [](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    out.push_back(Delivery{f, 0});
    if (!is_command(f, kRightArm)) return;
    hal::CanFrame short_fd = f, long_fd = f, classic = f, rtr = f, extended = f;
    short_fd.len = 24;
    long_fd.len = 48;
    classic.flags = 0;
    classic.len = 8;
    rtr.flags = hal::kFrameRtr;
    rtr.len = 0;
    extended.flags = static_cast<std::uint8_t>(f.flags | hal::kFrameExtended);
    for (const auto& g : {short_fd, long_fd, classic, rtr, extended}) out.push_back(Delivery{g, 0, true});
  }));
  r.run_to_end();
  EXPECT_EQ(r.drive().command_rejected[static_cast<std::size_t>(DecodeStatus::kWrongLength)], 2U);
  EXPECT_EQ(r.drive().command_rejected[static_cast<std::size_t>(DecodeStatus::kWrongFormat)], 3U);
  EXPECT_EQ(r.drive().timeouts, 0U);
  expect_sound(r.cell, r.tally);
}

TEST(Faults, AFloodOfRandomFramesChangesNothing) {
  // 20 random frames (any id, format and length, random bytes) beside every frame for 4 s, next to the
  // real traffic: the run goes on as without them, and every one on our ids is counted.
  auto rng = std::make_shared<std::mt19937>(2026);
  OneArm r(during(
      kFaultAt - 200, kFaultAt + 200, [rng](const Sender& s, const hal::CanFrame& f, std::vector<Delivery>& out) {
        out.push_back(Delivery{f, 0});
        (void)s;
        static const std::uint8_t fd_lengths[] = {0, 1, 8, 12, 16, 20, 24, 32, 48, 64};
        for (int i = 0; i < 20; ++i) {
          hal::CanFrame g;
          std::uniform_int_distribution<int> kind(0, 3), byte(0, 255);
          const int k = kind(*rng);
          // Half of them on the ids the controller and the drive read, so that they are tested.
          static const std::uint32_t ours[] = {0x000, 0x080, 0x082, 0x182, 0x202, 0x702, 0x100, 0x2C0, 0x302};
          g.id = (i % 2 == 0) ? ours[std::uniform_int_distribution<int>(0, 8)(*rng)]
                              : static_cast<std::uint32_t>(std::uniform_int_distribution<int>(
                                    0, static_cast<int>(hal::kStandardIdMask))(*rng));
          g.flags = k == 0   ? std::uint8_t{0}
                    : k == 1 ? static_cast<std::uint8_t>(hal::kFrameFd | hal::kFrameBrs)
                    : k == 2 ? std::uint8_t{hal::kFrameRtr}
                             : std::uint8_t{hal::kFrameExtended};
          g.len = k == 1 ? fd_lengths[std::uniform_int_distribution<int>(0, 9)(*rng)]
                         : static_cast<std::uint8_t>(std::uniform_int_distribution<int>(0, 8)(*rng));
          if (k == 2) g.len = 0;
          for (int b = 0; b < g.len; ++b) g.data[static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(byte(*rng));
          out.push_back(Delivery{g, 0, true});
        }
      }));
  OneArm clean;
  r.run_to_end();
  clean.run_to_end();
  EXPECT_EQ(r.cell.q(kRightArm), clean.cell.q(kRightArm)) << "the flood changed the run";
  EXPECT_GT(sum(r.drive().command_rejected) + sum(r.drive().sync_rejected) + sum(r.drive().nmt_rejected), 100U);
  EXPECT_GT(r.cell.node(0).link(kRightArm).counters().total_rejected(), 100U);
  expect_sound(r.cell, r.tally);
}

TEST(Faults, ENobufsOnSendIsCountedAndLooksLikeALoss) {
  OneArm r;
  int refused = 0;
  r.cell.refuse_send = [&refused](std::uint64_t tick, const Sender& s, const hal::CanFrame& f) {
    const long cycle = (static_cast<long>(tick) - 100) / 2;
    const bool refuse =
        s.controller && is_command(f, kRightArm) && cycle >= kFaultAt && cycle < kFaultAt + 60 && cycle % 3 == 0;
    refused += refuse ? 1 : 0;
    return refuse;
  };
  r.run_to_end();
  EXPECT_EQ(r.cell.node(0).counters().no_buffer, static_cast<std::uint64_t>(refused));
  EXPECT_EQ(r.drive().syncs_without_command, static_cast<std::uint32_t>(refused))
      << "each refused command is a lost period";
  EXPECT_EQ(r.drive().timeouts, 0U);
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  expect_sound(r.cell, r.tally);
}

TEST(Faults, DriveRestartWithAStalePoseDoesNotMoveUntilReArmed) {
  OneArm r;
  r.cell.run(kFaultAt);
  // The drive restarts (power cycle) and the arm is no longer where the controller last saw it.
  r.cell.reboot_drive(kRightArm);
  const std::uint32_t applied = r.drive().commands_applied;
  r.cell.run(50);
  EXPECT_EQ(r.cell.drive(kRightArm).state(), proto::DriveState::kDisabled);
  EXPECT_EQ(r.drive().commands_applied, applied) << "nothing applied without re-arming";
  EXPECT_EQ(sum(r.drive().command_rejected), 0U);
  EXPECT_GT(r.cell.node(0).counters().fault_cycles, 40U) << "the controller saw the drive disabled and sent nothing";
  expect_sound(r.cell, r.tally);
}

TEST(Faults, StateMachineMisuseIsRefused) {
  // The drive alone, with commands built the controller's way; its clock in ns.
  constexpr std::uint64_t kMs = 1'000'000;
  const sim::Scenario sc = scenario("pick_and_place_right");
  const ArmModel model = sim::world_arm_model(sc, kRightArm);
  drive::DriveNode d;
  drive::DriveConfig config;
  config.node = 2;
  d.configure(config, model);
  const JointVector q = sim::arm_task(sc, kRightArm).initial_rad;
  d.boot(q, 0 * kMs);
  node::ArmLink link;
  link.configure(2, model, 3);
  std::uint64_t cycle = 0;
  auto command = [&](std::uint8_t control) {
    hal::CanFrame f;
    EXPECT_EQ(link.command(q, JointVector::Zero(), control, cycle++, f), proto::EncodeStatus::kOk);
    return f;
  };
  auto nmt = [&](proto::NmtCommand c) {
    hal::CanFrame f;
    proto::encode_nmt(proto::Nmt{c, 0}, f);
    (void)d.on_frame(f, 0 * kMs);
  };
  using R = drive::CommandRefusal;
  auto refused = [&](R r) { return d.counters().command_refused[static_cast<std::size_t>(r)]; };
  EXPECT_EQ(d.on_frame(command(proto::kControlEnable), 0 * kMs), drive::FrameUse::kRejected);
  EXPECT_EQ(refused(R::kNotOperational), 1U) << "command while disabled";
  nmt(proto::NmtCommand::kStart);
  EXPECT_EQ(d.on_frame(command(proto::kControlEnable | proto::kControlFaultReset), 0 * kMs),
            drive::FrameUse::kRejected);
  EXPECT_EQ(refused(R::kResetWhileEnabled), 1U);
  EXPECT_EQ(d.on_frame(command(proto::kControlEnable), 0 * kMs), drive::FrameUse::kAccepted);
  hal::CanFrame sync;
  proto::encode_sync(1, sync);
  (void)d.on_frame(sync, 10 * kMs);
  EXPECT_EQ(d.state(), proto::DriveState::kEnabled);
  // A following error (the arm pushed 0.3 rad away) faults the drive.
  JointVector pushed = q;
  pushed(1) += 0.3;
  d.report(pushed, JointVector::Zero(), JointVector::Zero(), 20 * kMs);
  EXPECT_EQ(d.state(), proto::DriveState::kFault);
  EXPECT_EQ(d.on_frame(command(proto::kControlEnable), 20 * kMs), drive::FrameUse::kRejected);
  EXPECT_EQ(refused(R::kFaulted), 1U) << "enable without fault reset";
  // The drive holds where the arm was when it faulted; the arm is still being pushed away.
  JointVector further = pushed;
  further(1) += 0.3;
  d.report(further, JointVector::Zero(), JointVector::Zero(), 30 * kMs);
  EXPECT_EQ(d.on_frame(command(proto::kControlFaultReset), 30 * kMs), drive::FrameUse::kRejected);
  EXPECT_EQ(refused(R::kFaultPersists), 1U) << "fault reset while the arm is 0.3 rad from the held position";
  d.report(pushed, JointVector::Zero(), JointVector::Zero(), 30 * kMs);  // back where it faulted: the cause is gone
  EXPECT_EQ(d.on_frame(command(proto::kControlFaultReset), 30 * kMs), drive::FrameUse::kAccepted);
  EXPECT_EQ(d.state(), proto::DriveState::kReady);
}

TEST(Faults, OutOfRangeValuesAreRejectedAtEachLimitAndRefusedBeforeEncoding) {
  const sim::Scenario sc = scenario("pick_and_place_right");
  const ArmModel model = sim::world_arm_model(sc, kRightArm);
  const proto::JointCounts limits = proto::joint_counts(model, 0.0, 1.0);
  for (int j = 0; j < kNumJoints; ++j) {
    for (int side = 0; side < 2; ++side) {
      const std::int32_t at =
          side == 0 ? limits.position_lo[static_cast<std::size_t>(j)] : limits.position_hi[static_cast<std::size_t>(j)];
      for (int delta : {-1, 0, 1}) {
        hal::CanFrame f;
        proto::ArmCommand c;
        ASSERT_EQ(proto::encode_command(2, c, f), proto::EncodeStatus::kOk);
        const std::int32_t counts = at + delta;
        f.data[static_cast<std::size_t>(proto::kCmdPosition + 2 * j)] = static_cast<std::uint8_t>(counts & 0xFF);
        f.data[static_cast<std::size_t>(proto::kCmdPosition + 2 * j + 1)] =
            static_cast<std::uint8_t>((counts >> 8) & 0xFF);
        const std::uint16_t crc = proto::frame_crc(f.id, f.data.data(), proto::kCmdCrc);
        f.data[proto::kCmdCrc] = static_cast<std::uint8_t>(crc & 0xFFU);
        f.data[proto::kCmdCrc + 1] = static_cast<std::uint8_t>(crc >> 8U);
        proto::ArmCommand out;
        const bool beyond = side == 0 ? delta < 0 : delta > 0;
        EXPECT_EQ(proto::decode_command(f, 2, limits, proto::SequenceRule{}, out),
                  beyond ? DecodeStatus::kOutOfLimits : DecodeStatus::kOk)
            << "joint " << j << (side == 0 ? " lower" : " upper") << " limit " << delta << " LSB";
      }
    }
  }
  // Reserved values with a valid CRC.
  for (std::uint16_t reserved : {std::uint16_t{0x7FFF}, std::uint16_t{0x8000}}) {
    hal::CanFrame f;
    ASSERT_EQ(proto::encode_command(2, proto::ArmCommand{}, f), proto::EncodeStatus::kOk);
    f.data[proto::kCmdVelocity] = static_cast<std::uint8_t>(reserved & 0xFF);
    f.data[proto::kCmdVelocity + 1] = static_cast<std::uint8_t>(reserved >> 8);
    const std::uint16_t crc = proto::frame_crc(f.id, f.data.data(), proto::kCmdCrc);
    f.data[proto::kCmdCrc] = static_cast<std::uint8_t>(crc & 0xFFU);
    f.data[proto::kCmdCrc + 1] = static_cast<std::uint8_t>(crc >> 8U);
    proto::ArmCommand out;
    EXPECT_EQ(proto::decode_command(f, 2, limits, proto::SequenceRule{}, out), DecodeStatus::kReservedValue);
  }
  // NaN and infinity never reach the bus: the encoder refuses them and leaves the frame alone.
  for (double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    proto::ArmCommand c;
    c.position_rad(3) = bad;
    hal::CanFrame f;
    f.id = 0x123;
    EXPECT_EQ(proto::encode_command(2, c, f), proto::EncodeStatus::kNonFinite);
    EXPECT_EQ(f.id, 0x123U);
  }
}

// --- the cell: three controllers ---------------------------------------------------------------

int cell_cycles(const VirtualCell& cell) {
  return static_cast<int>(std::lround(cell.scenario().duration_s / cell.scenario().parameters.period_s));
}

TEST(Faults, CellWithoutFaultsReachesEveryGoalWithoutContact) {
  VirtualCell cell(scenario("cell_three_baxters"), true);
  Tally t;
  cell.hook = tallying(cell, t, nullptr);
  ASSERT_TRUE(cell.start());
  cell.run(cell_cycles(cell));
  for (int a = 0; a < cell.num_arms(); ++a) {
    const auto g =
        sim::goal_error(sim::arm_task(cell.scenario(), a), sim::world_arm_model(cell.scenario(), a), cell.q(a));
    EXPECT_TRUE(cell.goal_reached(a)) << "arm " << a << ": " << 1000 * g.position_m << " mm, " << g.orientation_rad
                                      << " rad";
  }
  EXPECT_GT(cell.min_robot_gap(), 0.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(cell.node(i).counters().peer_stop_cycles, 1U) << "only the first cycle: peers not yet heard";
    EXPECT_EQ(cell.lockstep(i).peer_waits_given_up, 0U) << "controller " << i << ": every broadcast came";
  }
  expect_sound(cell, t);
  std::printf("  cell: smallest gap between robots' spheres %.1f mm\n", 1000 * cell.min_robot_gap());
}

TEST(Faults, CellPeerKilledMidMotionTheOthersStop) {
  VirtualCell cell(scenario("cell_three_baxters"), true);
  Tally t;
  cell.hook = tallying(cell, t, nullptr);
  ASSERT_TRUE(cell.start());
  cell.run(kFaultAt);
  cell.controller_alive[1] = false;
  cell.run(1);
  for (int i : {0, 2}) {
    EXPECT_EQ(cell.lockstep(i).peer_waits_given_up, 1U) << "controller " << i << " waited for the killed peer once";
  }
  cell.run(2);
  EXPECT_EQ(cell.node(0).peer_status(0), node::PeerStatus::kFresh);
  cell.run(5);  // > stale_after (3 periods)
  EXPECT_EQ(cell.node(0).peer_status(0), node::PeerStatus::kStale) << "static, inflated spheres";
  cell.run(20);  // > silent_after (20 periods)
  EXPECT_EQ(cell.node(0).peer_status(0), node::PeerStatus::kSilent);
  cell.run(100);
  for (int a : {2, 3})
    EXPECT_EQ(cell.drive(a).state(), proto::DriveState::kHold) << "robot 1's drives hold on their own";
  // Robot 1's arms stay where its drives hold them; the others hold too (no target), and move
  // only to yield to what comes at them (an obstacle still sweeps the cell) or on their way back
  // to where they held.
  for (int k = 0; k < 10; ++k) {
    std::vector<JointVector> before;
    for (int a = 0; a < cell.num_arms(); ++a) before.push_back(cell.q(a));
    cell.run(1);
    for (int a = 0; a < cell.num_arms(); ++a) {
      const bool moved = cell.q(a) != before[static_cast<std::size_t>(a)];
      if (cell.robot_of(a) == 1) {
        EXPECT_FALSE(moved) << "arm " << a << " of the killed controller";
        continue;
      }
      const control::ArmOutput& o = cell.outputs().arms[static_cast<std::size_t>(a)];
      EXPECT_EQ(o.status, control::ArmStatus::kHolding) << "arm " << a;
      if (moved) {
        EXPECT_TRUE(o.diagnostics.active_rows > 0 || o.diagnostics.tracking_error > 0.0)
            << "arm " << a << " moved while neither yielding nor returning to where it held";
      }
    }
  }
  EXPECT_GT(cell.min_robot_gap(), 0.0);
  EXPECT_GT(cell.node(0).counters().stale_peer_cycles, 0U);
  EXPECT_GT(cell.node(2).counters().peer_stop_cycles, 100U);
  expect_sound(cell, t);
}

TEST(Faults, CellCorruptedAndLostBroadcastsAreCountedAndSafe) {
  // Robot 1's broadcasts: one fragment of every 7th lost, a bit flipped in a copy of every 5th
  // frame, every 11th fragment duplicated; the broadcast stays usable often enough that the
  // others never stop, and every bad frame is counted by both listeners.
  VirtualCell cell(scenario("cell_three_baxters"), true);
  Tally t;
  auto n = std::make_shared<int>(0);
  cell.hook = tallying(cell, t, [n](std::uint64_t, const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    if (id_of(f) != proto::kSphereBase + 1) {
      out.push_back(Delivery{f, 0});
      return;
    }
    const int i = (*n)++;
    if (i % 7 != 3) out.push_back(Delivery{f, 0});
    if (i % 5 == 0) {
      hal::CanFrame g = f;
      g.data[static_cast<std::size_t>(i % proto::kSphereLen)] ^= static_cast<std::uint8_t>(1U << (i % 8));
      out.push_back(Delivery{g, 0, true});
    }
    if (i % 11 == 0) out.push_back(Delivery{f, 0});
  });
  ASSERT_TRUE(cell.start());
  cell.run(cell_cycles(cell));
  EXPECT_GT(cell.min_robot_gap(), 0.0);
  for (int i : {0, 2}) {
    const node::PeerLink& p = cell.node(i).peer(i == 0 ? 0 : 1);
    ASSERT_EQ(p.robot(), 1);
    EXPECT_GT(p.counters().rejected[static_cast<std::size_t>(DecodeStatus::kBadCrc)], 0U);
    EXPECT_GT(p.counters().rejected[static_cast<std::size_t>(DecodeStatus::kDuplicate)], 0U);
    EXPECT_GT(p.counters().incomplete_sets, 0U);
  }
  expect_sound(cell, t);
}

// --- targets and obstacles from the bus (issue 14) ---------------------------------------------

bool right_target(const hal::CanFrame& f) { return id_of(f) == proto::kTargetBase + 2; }
bool obstacle_frame(const hal::CanFrame& f) { return id_of(f) == proto::kObstacleId; }
void reseal(hal::CanFrame& f, int crc_at) {
  const std::uint16_t crc = proto::frame_crc(f.id, f.data.data(), crc_at);
  f.data[static_cast<std::size_t>(crc_at)] = static_cast<std::uint8_t>(crc & 0xFFU);
  f.data[static_cast<std::size_t>(crc_at) + 1] = static_cast<std::uint8_t>(crc >> 8U);
}
std::uint32_t rejected(const std::array<std::uint32_t, proto::kNumDecodeStatus>& r, DecodeStatus s) {
  return r[static_cast<std::size_t>(s)];
}

/// Every fourth frame `which` selects in [from, to): corrupted (one bit), delayed 1.5 periods (it
/// arrives after a newer one: reordered), duplicated; the others as they are.
FaultHook mangle(int from, int to, std::function<bool(const hal::CanFrame&)> which) {
  auto n = std::make_shared<int>(0);
  return during(from, to, [n, which](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    if (!which(f)) {
      out.push_back(Delivery{f, 0});
      return;
    }
    const int i = (*n)++;
    if (i % 4 == 1) {
      hal::CanFrame g = f;
      g.data[static_cast<std::size_t>(i % (f.len - 2))] ^= static_cast<std::uint8_t>(1U << (i % 8));
      out.push_back(Delivery{g, 0});
      return;
    }
    out.push_back(Delivery{f, i % 4 == 2 ? 3 : 0});
    if (i % 4 == 3) out.push_back(Delivery{f, 0});
  });
}

TEST(Faults, TargetFramesCorruptedReorderedDuplicatedAreCountedAndTheTaskGoesOn) {
  OneArm r(mangle(kFaultAt - 100, kFaultAt + 100, right_target));
  r.run_to_end();
  const node::TargetCounters& c = r.cell.node(0).target_link(kRightArm).counters();
  EXPECT_GE(rejected(c.rejected, DecodeStatus::kBadCrc), 45U);
  EXPECT_GE(rejected(c.rejected, DecodeStatus::kStale), 45U);
  EXPECT_GE(rejected(c.rejected, DecodeStatus::kDuplicate), 45U);
  EXPECT_EQ(c.expired, 0U) << "a lost element is bridged by the one before (valid for 0.2 s)";
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  EXPECT_GT(r.cell.min_obstacle_gap(), 0.0);
  expect_sound(r.cell, r.tally);
}

TEST(Faults, OutOfRangeTargetsAreRefusedAndNeverFollowed) {
  // Four of the right arm's target frames replaced, each with a valid CRC and the stream's own
  // sequence: 20 m away (beyond the frame's range), a quaternion of length 1.1, a hold that
  // carries a pose, and a pose 3 m from the shoulder (a valid frame the controller refuses: out
  // of reach). The first three are rejected by the decoder; the fourth is taken and refused.
  auto k = std::make_shared<int>(0);
  // Every other frame is forged, so that a lost one is bridged by the sequence rule (max_delta 3).
  OneArm r(during(kFaultAt, kFaultAt + 8, [k](const Sender&, const hal::CanFrame& f, std::vector<Delivery>& out) {
    hal::CanFrame g = f;
    if (right_target(f) && (*k)++ % 2 == 0) {
      const int i = *k / 2;
      if (i == 0) {
        const std::int32_t far = 20'000'000;  // um
        std::memcpy(&g.data[proto::kTargetPosition], &far, sizeof far);
      } else if (i == 1) {
        for (int c = 0; c < 4; ++c) {
          std::int32_t q = 0;
          std::memcpy(&q, &g.data[static_cast<std::size_t>(proto::kTargetQuaternion + 4 * c)], sizeof q);
          q = static_cast<std::int32_t>(1.1 * q);
          std::memcpy(&g.data[static_cast<std::size_t>(proto::kTargetQuaternion + 4 * c)], &q, sizeof q);
        }
      } else if (i == 2) {
        g.data[proto::kTargetFlags] = static_cast<std::uint8_t>(proto::kTargetHold);
      } else {
        const std::int32_t x = 3'000'000;
        std::memcpy(&g.data[proto::kTargetPosition], &x, sizeof x);
      }
      reseal(g, proto::kTargetCrc);
    }
    out.push_back(Delivery{g, 0});
  }));
  r.cell.run(kFaultAt);
  int refused = 0;
  for (int i = 0; i < 12; ++i) {
    r.cell.run(1);
    const control::ArmInput& in = r.cell.inputs(0).arms[kRightArm];
    const control::ArmOutput& out = r.cell.outputs().arms[kRightArm];
    if (out.diagnostics.input_fault == control::InputFault::kTargetOutOfReach) {
      ++refused;
      EXPECT_EQ(out.status, control::ArmStatus::kInvalidInput) << "refused: the arm holds";
      continue;
    }
    EXPECT_TRUE(in.has_target);
    EXPECT_LT(in.target.position_m.norm(), 2.0) << "cycle " << r.cell.cycle() << ": only valid targets are followed";
    EXPECT_NE(out.status, control::ArmStatus::kInvalidInput);
  }
  EXPECT_EQ(refused, 1) << "the out-of-reach target, for the one cycle it was the latest";
  r.run_to_end();
  const node::TargetCounters& c = r.cell.node(0).target_link(kRightArm).counters();
  EXPECT_EQ(rejected(c.rejected, DecodeStatus::kOutOfLimits), 2U) << "20 m, and |q| = 1.1";
  EXPECT_EQ(rejected(c.rejected, DecodeStatus::kBadField), 1U) << "a hold with a pose";
  EXPECT_EQ(c.total_rejected(), 3U);
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  expect_sound(r.cell, r.tally);
}

TEST(Faults, TargetStreamStopsTheArmHoldsAfterTheStaleTimeAndResumes) {
  OneArm r;
  r.cell.run(kFaultAt);
  r.cell.task_alive = false;
  const std::uint64_t wall = r.cell.wall_ns();
  r.cell.run(1);
  EXPECT_EQ(r.cell.lockstep(0).target_waits_given_up, 1U) << "the lost stream waited for once";
  EXPECT_GE(r.cell.wall_ns() - wall, node::LockstepTiming{}.targets_ns) << "for the target wait";
  r.cell.run(14);
  EXPECT_EQ(r.cell.lockstep(0).target_waits_given_up, 1U) << "and not again until it is heard";
  EXPECT_EQ(r.cell.node(0).target_state(kRightArm), node::TargetState::kLive) << "0.15 s: the last target still holds";
  r.cell.run(10);
  EXPECT_EQ(r.cell.node(0).target_state(kRightArm), node::TargetState::kNone) << "0.25 s: stale";
  EXPECT_EQ(r.cell.outputs().arms[kRightArm].status, control::ArmStatus::kHolding);
  r.cell.run(40);
  const JointVector held = r.cell.q(kRightArm);
  r.cell.run(10);
  EXPECT_LT((r.cell.q(kRightArm) - held).cwiseAbs().maxCoeff(), 1e-3) << "stopped (within the acceleration limit)";
  EXPECT_EQ(r.cell.node(0).target_link(kRightArm).counters().expired, 1U);
  r.cell.task_alive = true;
  r.run_to_end();
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  expect_sound(r.cell, r.tally);
}

TEST(Faults, ObstacleFramesCorruptedReorderedDuplicatedAreCounted) {
  OneArm r(mangle(kFaultAt - 100, kFaultAt + 100, obstacle_frame));
  r.run_to_end();
  const node::TrackerCounters& c = r.cell.node(0).tracker().counters();
  EXPECT_GE(rejected(c.rejected, DecodeStatus::kBadCrc), 45U);
  EXPECT_GE(rejected(c.rejected, DecodeStatus::kStale), 45U);
  EXPECT_GE(rejected(c.rejected, DecodeStatus::kDuplicate), 45U);
  EXPECT_EQ(r.cell.node(0).counters().tracker_stop_cycles, 1U) << "only the first cycle (nothing heard yet)";
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  EXPECT_GT(r.cell.min_obstacle_gap(), 0.0);
  expect_sound(r.cell, r.tally);
}

TEST(Faults, TrackerSilentStopsTheArmsThenTheyResume) {
  OneArm r;
  r.cell.run(kFaultAt);
  r.cell.tracker_alive = false;
  r.cell.run(30);
  EXPECT_EQ(r.cell.node(0).tracker_status(), node::TrackerStatus::kStale) << "0.3 s: static, inflated";
  r.cell.run(30);
  EXPECT_EQ(r.cell.node(0).tracker_status(), node::TrackerStatus::kSilent) << "0.6 s: silent";
  r.cell.run(30);
  const JointVector held = r.cell.q(kRightArm);
  r.cell.run(10);
  EXPECT_LT((r.cell.q(kRightArm) - held).cwiseAbs().maxCoeff(), 1e-3) << "stopped";
  const node::NodeCounters& n = r.cell.node(0).counters();
  EXPECT_GT(n.tracker_stale_cycles, 30U);
  EXPECT_GT(n.tracker_stop_cycles, 40U);
  r.cell.tracker_alive = true;
  r.run_to_end();
  EXPECT_EQ(r.cell.node(0).tracker_status(), node::TrackerStatus::kFresh);
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  EXPECT_GT(r.cell.min_obstacle_gap(), 0.0);
  expect_sound(r.cell, r.tally);
}

TEST(Faults, LateObstacleListsAreUsedStaleAndInflated) {
  OneArm r;
  r.cell.tracker_latency_s = 0.2;  // every list older than the 0.15 s a fresh one may be
  r.cell.tracker_every = 3;
  r.run_to_end();
  const node::NodeCounters& n = r.cell.node(0).counters();
  EXPECT_GT(n.tracker_stale_cycles, 1000U);
  // The first 0.2 s: lists measured before the run's first SYNC cannot be placed (unplaced): stopped.
  EXPECT_LE(n.tracker_stop_cycles, 22U);
  EXPECT_GT(r.cell.node(0).tracker().counters().unplaced, 0U);
  EXPECT_GT(r.cell.min_obstacle_gap(), 0.0);
  expect_sound(r.cell, r.tally);
  std::printf("  lists 0.2 s late: stale for %lu cycles; smallest gap to the true obstacle %.1f mm; goal %s\n",
              static_cast<unsigned long>(n.tracker_stale_cycles), 1000 * r.cell.min_obstacle_gap(),
              r.cell.goal_reached(kRightArm) ? "reached" : "missed");
}

TEST(Faults, AFalseTrackIsAvoidedLikeARealOne) {
  // A sphere that is not there, 10 cm across, on the right arm's way (where its tool is at 3 s in
  // the clean run, 15 cm higher): the controller cannot tell it from a real one and keeps clear.
  OneArm clean;
  clean.cell.run(kFaultAt);
  ArmData d;
  forward_kinematics(clean.cell.node(0).controller().arm_model(kRightArm), d, clean.cell.q(kRightArm));
  const control::Obstacle phantom{d.tool.p + Eigen::Vector3d(0.0, 0.0, 0.15), 0.1, Eigen::Vector3d::Zero()};
  OneArm r;
  r.cell.false_tracks.push_back(phantom);
  double gap = 1e9;
  bool nearest = false;
  const int cycles =
      static_cast<int>(std::lround(r.cell.scenario().duration_s / r.cell.scenario().parameters.period_s));
  while (r.cell.cycle() < cycles) {
    r.cell.run(1);
    control::ArmSpheres s;
    const int n = r.cell.node(0).controller().arm_spheres(kRightArm, r.cell.q(kRightArm), s);
    for (int i = 0; i < n; ++i) {
      const auto& x = s[static_cast<std::size_t>(i)];
      gap = std::min(gap, (x.center_m - phantom.center_m).norm() - x.radius_m - phantom.radius_m);
    }
    const control::ArmDiagnostics& dg = r.cell.outputs().arms[kRightArm].diagnostics;
    nearest = nearest || (dg.pairs > 0 && dg.nearest_source == control::SphereSource::kObstacle &&
                          dg.nearest_index == static_cast<int>(r.cell.scenario().obstacles.size()));
  }
  EXPECT_TRUE(nearest) << "the false track shaped the arm's step";
  EXPECT_GT(gap, 0.0) << "the arm never entered it";
  expect_sound(r.cell, r.tally);
  std::printf("  false track: smallest gap %.1f mm; goal %s\n", 1000 * gap,
              r.cell.goal_reached(kRightArm) ? "reached" : "missed");
}

TEST(Faults, AnObstacleListLongerThanTheCapacityIsRefusedWhole) {
  OneArm r;
  r.cell.run(kFaultAt);
  for (int i = 0; i < kMaxObstacles; ++i)  // with the scenario's one: kMaxObstacles + 1
    r.cell.false_tracks.push_back({Eigen::Vector3d(3.0, i, 2.0), 0.1, Eigen::Vector3d::Zero()});
  r.cell.run(80);
  const node::TrackerCounters& c = r.cell.node(0).tracker().counters();
  EXPECT_GT(c.too_long, 70U);
  EXPECT_EQ(c.too_long, rejected(c.rejected, DecodeStatus::kOutOfLimits));
  EXPECT_EQ(r.cell.node(0).tracker_status(), node::TrackerStatus::kSilent) << "no list it can take: as silence";
  EXPECT_GT(r.cell.node(0).counters().tracker_stop_cycles, 20U);
  r.cell.false_tracks.clear();
  r.run_to_end();
  EXPECT_TRUE(r.cell.goal_reached(kRightArm));
  EXPECT_GT(r.cell.min_obstacle_gap(), 0.0);
  expect_sound(r.cell, r.tally);
}

}  // namespace
}  // namespace cfk::test
