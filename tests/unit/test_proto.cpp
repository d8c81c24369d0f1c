// The CAN codec byte for byte, one test per decode failure, the drive's state machine and
// watchdog, and the controller-side link.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "drive/drive_node.hpp"
#include "generated/baxter_model.hpp"
#include "node/arm_link.hpp"
#include "proto/frames.hpp"
#include "robots/robot_types.hpp"

namespace cfk::proto {
namespace {

using drive::CommandRefusal;
using drive::DriveConfig;
using drive::DriveNode;
using drive::FrameUse;
using node::ArmLink;

ArmModel right_arm() {
  ArmModel m;
  EXPECT_EQ(make_arm_model(generated::kBaxter.arms[1], m), ModelStatus::kOk);
  return m;
}

ArmCommand sample_command() {
  ArmCommand c;
  c.position_rad << 0.1, -0.2, 0.3, 0.4, 0.5, -0.6, 0.7;  // within the right arm's limits
  c.velocity_radps << 0.01, 0.02, -0.03, 0.0, 1.0, -1.0, 0.5;
  c.control = kControlEnable;
  c.sequence = 0x2A;
  return c;
}

/// A joint position as a command frame carries it (on the 1e-4 rad grid).
double as_sent(double q_rad) { return std::nearbyint(q_rad / kPositionLsb_rad) * kPositionLsb_rad; }

/// Rewrites the CRC after a test changed the payload on purpose.
void reseal(CanFrame& f, int crc_at) {
  const std::uint16_t crc = frame_crc(f.id, f.data.data(), crc_at);
  f.data[static_cast<unsigned>(crc_at)] = static_cast<std::uint8_t>(crc & 0xFFU);
  f.data[static_cast<unsigned>(crc_at + 1)] = static_cast<std::uint8_t>(crc >> 8U);
}

const JointCounts& limits() {
  static const JointCounts c = joint_counts(right_arm(), 0.0, 1.0);
  return c;
}

TEST(Crc, CheckValue) {
  const std::uint8_t text[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc16_ccitt(text, 9), 0x29B1);
}

TEST(Command, EncodesByteForByte) {
  CanFrame f;
  ASSERT_EQ(encode_command(2, sample_command(), f), EncodeStatus::kOk);
  // Expected bytes from an independent encoder (Python struct.pack and a bitwise CRC).
  const std::uint8_t expected[32] = {0xE8, 0x03, 0x30, 0xF8, 0xB8, 0x0B, 0xA0, 0x0F, 0x88, 0x13, 0x90,
                                     0xE8, 0x58, 0x1B, 0x32, 0x00, 0x64, 0x00, 0x6A, 0xFF, 0x00, 0x00,
                                     0x88, 0x13, 0x78, 0xEC, 0xC4, 0x09, 0x01, 0x2A, 0xE0, 0xB4};
  EXPECT_EQ(f.id, 0x202U);
  EXPECT_EQ(f.len, 32);
  EXPECT_EQ(f.flags, hal::kFrameFd | hal::kFrameBrs);
  for (int i = 0; i < 32; ++i) EXPECT_EQ(f.data[static_cast<unsigned>(i)], expected[i]) << "byte " << i;
}

TEST(Command, RoundTrips) {
  CanFrame f;
  ASSERT_EQ(encode_command(2, sample_command(), f), EncodeStatus::kOk);
  ArmCommand out;
  ASSERT_EQ(decode_command(f, 2, limits(), SequenceRule{}, out), DecodeStatus::kOk);
  EXPECT_LT((out.position_rad - sample_command().position_rad).cwiseAbs().maxCoeff(), 0.5 * kPositionLsb_rad);
  EXPECT_LT((out.velocity_radps - sample_command().velocity_radps).cwiseAbs().maxCoeff(), 0.5 * kVelocityLsb_radps);
  EXPECT_EQ(out.control, kControlEnable);
  EXPECT_EQ(out.sequence, 0x2A);
}

TEST(State, EncodesByteForByte) {
  ArmState s;
  s.position_rad << 0.01, -0.02, 0.03, -0.04, 0.05, -0.06, 0.07;
  s.velocity_radps << 0.002, -0.002, 0.004, -0.004, 0.006, -0.006, 0.0;
  s.effort_nm << 1.5, -1.5, 10.0, -10.0, 0.0, 0.05, -0.05;
  s.drive = DriveState::kEnabled;
  s.applied = 0x29;
  s.counter = 7;
  CanFrame f;
  ASSERT_EQ(encode_state(1, s, f), EncodeStatus::kOk);
  const std::uint8_t expected[48] = {0x64, 0x00, 0x38, 0xFF, 0x2C, 0x01, 0x70, 0xFE, 0xF4, 0x01, 0xA8, 0xFD,
                                     0xBC, 0x02, 0x0A, 0x00, 0xF6, 0xFF, 0x14, 0x00, 0xEC, 0xFF, 0x1E, 0x00,
                                     0xE2, 0xFF, 0x00, 0x00, 0x96, 0x00, 0x6A, 0xFF, 0xE8, 0x03, 0x18, 0xFC,
                                     0x00, 0x00, 0x05, 0x00, 0xFB, 0xFF, 0x02, 0x00, 0x29, 0x07, 0x06, 0xB4};
  EXPECT_EQ(f.id, 0x181U);
  ASSERT_EQ(f.len, 48);
  for (int i = 0; i < 48; ++i) EXPECT_EQ(f.data[static_cast<unsigned>(i)], expected[i]) << "byte " << i;
  ArmState out;
  ASSERT_EQ(decode_state(f, 1, joint_counts(right_arm(), 0.02, 1.5), SequenceRule{}, out), DecodeStatus::kOk);
  EXPECT_EQ(out.drive, DriveState::kEnabled);
  EXPECT_EQ(out.counter, 7);
  EXPECT_NEAR(out.effort_nm(2), 10.0, 1e-12);
}

TEST(SmallFrames, EncodeByteForByte) {
  CanFrame f;
  encode_nmt(Nmt{NmtCommand::kStart, 0}, f);
  EXPECT_EQ(f.id, 0x000U);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(f.flags, 0);
  EXPECT_EQ(f.data[0], 0x01);
  EXPECT_EQ(f.data[1], 0x00);
  encode_sync(240, f);
  EXPECT_EQ(f.id, 0x080U);
  EXPECT_EQ(f.len, 1);
  EXPECT_EQ(f.data[0], 240);
  encode_heartbeat(2, NmtState::kOperational, f);
  EXPECT_EQ(f.id, 0x702U);
  EXPECT_EQ(f.data[0], 0x05);
  encode_emcy(1, Emcy{EmcyCode::kCommandTimeout, 0x01, 0x04, 0x11223344}, f);
  const std::uint8_t emcy[8] = {0x50, 0x82, 0x01, 0x04, 0x44, 0x33, 0x22, 0x11};
  EXPECT_EQ(f.id, 0x081U);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(f.data[static_cast<unsigned>(i)], emcy[i]);
  Emcy e;
  ASSERT_EQ(decode_emcy(f, 1, e), DecodeStatus::kOk);
  EXPECT_EQ(e.code, EmcyCode::kCommandTimeout);
  EXPECT_EQ(e.detail, 0x11223344U);
}

TEST(SphereFrame, RoundTripsAndEncodes) {
  SphereFrame s;
  s.sequence = 9;
  s.fragment = 1;
  s.fragment_count = 3;
  s.num_spheres = 2;
  s.spheres[0] = BroadcastSphere{{1.0, -0.5, 0.25}, {0.1, 0.0, -0.1}, 0.08};
  s.spheres[1] = BroadcastSphere{{0.0, 0.0, 1.5}, {0.0, 0.0, 0.0}, 0.12};
  CanFrame f;
  ASSERT_EQ(encode_sphere_frame(1, s, f), EncodeStatus::kOk);
  EXPECT_EQ(f.id, 0x281U);
  EXPECT_EQ(f.len, 64);
  EXPECT_EQ(f.data[1], 0x13);
  EXPECT_EQ(f.data[4], 0xE8);  // 1000 mm
  EXPECT_EQ(f.data[5], 0x03);
  SphereFrame out;
  ASSERT_EQ(decode_sphere_frame(f, 1, SequenceRule{}, out), DecodeStatus::kOk);
  EXPECT_EQ(out.num_spheres, 2);
  EXPECT_NEAR(out.spheres[0].center_m[1], -0.5, 1e-12);
  EXPECT_NEAR(out.spheres[1].radius_m, 0.12, 1e-12);
  s.spheres[0].radius_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(encode_sphere_frame(1, s, f), EncodeStatus::kNonFinite);
}

// --- one test per decode failure ---------------------------------------------------------------

class CommandFailure : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(encode_command(2, sample_command(), frame_), EncodeStatus::kOk); }
  DecodeStatus decode(const SequenceRule& rule = SequenceRule{}) {
    ArmCommand out;
    out.sequence = 0x77;
    const DecodeStatus s = decode_command(frame_, 2, limits(), rule, out);
    if (s != DecodeStatus::kOk) EXPECT_EQ(out.sequence, 0x77) << "a rejected frame must not touch the output";
    return s;
  }
  CanFrame frame_;
};

TEST_F(CommandFailure, WrongId) {
  frame_.id = 0x201;
  EXPECT_EQ(decode(), DecodeStatus::kWrongId);
}
TEST_F(CommandFailure, ClassicFrameOnAnFdId) {
  frame_.flags = 0;
  EXPECT_EQ(decode(), DecodeStatus::kWrongFormat);
}
TEST_F(CommandFailure, RemoteRequest) {
  frame_.flags = hal::kFrameRtr;
  EXPECT_EQ(decode(), DecodeStatus::kWrongFormat);
}
TEST_F(CommandFailure, ExtendedId) {
  frame_.flags = static_cast<std::uint8_t>(frame_.flags | hal::kFrameExtended);
  EXPECT_EQ(decode(), DecodeStatus::kWrongFormat);
}
TEST_F(CommandFailure, WrongLength) {
  frame_.len = 24;
  EXPECT_EQ(decode(), DecodeStatus::kWrongLength);
}
TEST_F(CommandFailure, EverySingleBitFlipIsABadCrc) {
  const CanFrame good = frame_;
  for (int byte = 0; byte < kCommandLen; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      frame_ = good;
      frame_.data[static_cast<unsigned>(byte)] =
          static_cast<std::uint8_t>(frame_.data[static_cast<unsigned>(byte)] ^ (1U << static_cast<unsigned>(bit)));
      EXPECT_EQ(decode(), DecodeStatus::kBadCrc) << "byte " << byte << " bit " << bit;
    }
  }
}
TEST_F(CommandFailure, ReservedValue) {
  frame_.data[kCmdVelocity + 4] = 0xFF;  // velocity[2] = 0x7FFF
  frame_.data[kCmdVelocity + 5] = 0x7F;
  reseal(frame_, kCmdCrc);
  EXPECT_EQ(decode(), DecodeStatus::kReservedValue);
  frame_.data[kCmdVelocity + 4] = 0x00;  // -0x8000
  frame_.data[kCmdVelocity + 5] = 0x80;
  reseal(frame_, kCmdCrc);
  EXPECT_EQ(decode(), DecodeStatus::kReservedValue);
}
TEST_F(CommandFailure, PositionOneCountBeyondTheLimit) {
  const std::int32_t hi = limits().position_hi[3];
  for (const std::int32_t counts : {hi, hi + 1}) {
    frame_.data[kCmdPosition + 6] = static_cast<std::uint8_t>(counts & 0xFF);
    frame_.data[kCmdPosition + 7] = static_cast<std::uint8_t>((counts >> 8) & 0xFF);
    reseal(frame_, kCmdCrc);
    EXPECT_EQ(decode(), counts == hi ? DecodeStatus::kOk : DecodeStatus::kOutOfLimits) << counts;
  }
}
TEST_F(CommandFailure, VelocityBeyondTheLimit) {
  ArmCommand c = sample_command();
  c.velocity_radps(0) = 1.5 * right_arm().velocity_limit_radps(0);
  ASSERT_EQ(encode_command(2, c, frame_), EncodeStatus::kOk);
  EXPECT_EQ(decode(), DecodeStatus::kOutOfLimits);
}
TEST_F(CommandFailure, ReservedControlBitsOrMode) {
  frame_.data[kCmdControl] = kControlEnable | kControlReserved3;
  reseal(frame_, kCmdCrc);
  EXPECT_EQ(decode(), DecodeStatus::kBadField);
  frame_.data[kCmdControl] = static_cast<std::uint8_t>(kControlEnable | (1U << kControlModeShift));
  reseal(frame_, kCmdCrc);
  EXPECT_EQ(decode(), DecodeStatus::kBadField);
}
TEST_F(CommandFailure, Duplicate) { EXPECT_EQ(decode(SequenceRule{true, 0x2A, 3}), DecodeStatus::kDuplicate); }
TEST_F(CommandFailure, StaleOrReplayed) { EXPECT_EQ(decode(SequenceRule{true, 0x2B, 3}), DecodeStatus::kStale); }
TEST_F(CommandFailure, JumpPastMaxDelta) {
  EXPECT_EQ(decode(SequenceRule{true, 0x27, 3}), DecodeStatus::kOk);            // delta 3: accepted
  EXPECT_EQ(decode(SequenceRule{true, 0x26, 3}), DecodeStatus::kSequenceJump);  // delta 4
}
TEST(Sequence, WrapsModulo256) {
  EXPECT_EQ(check_sequence(SequenceRule{true, 0xFF, 3}, 0x00), DecodeStatus::kOk);
  EXPECT_EQ(check_sequence(SequenceRule{true, 0xFE, 3}, 0x01), DecodeStatus::kOk);
  EXPECT_EQ(check_sequence(SequenceRule{true, 0xFE, 3}, 0x02), DecodeStatus::kSequenceJump);
  EXPECT_EQ(check_sequence(SequenceRule{true, 0x01, 3}, 0xFF), DecodeStatus::kStale);
}
TEST(Encode, RefusesNonFiniteAndUnrepresentable) {
  CanFrame f;
  f.id = 0x555;
  ArmCommand c = sample_command();
  c.position_rad(4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(encode_command(2, c, f), EncodeStatus::kNonFinite);
  c.position_rad(4) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(encode_command(2, c, f), EncodeStatus::kNonFinite);
  c.position_rad(4) = 3.2767;  // would be 0x7FFF, the reserved value; without a window it is not turned
  EXPECT_EQ(encode_command(2, c, f), EncodeStatus::kOutOfRange);
  // With the arm's window a value beyond the bits is turned only within the limits: a Baxter wrist
  // at 3.3 rad (beyond its 3.059) would land at -2.98 rad within them, and is refused.
  EXPECT_EQ(encode_command(2, c, limits(), f), EncodeStatus::kOutOfRange);
  c.position_rad(4) = 3.3;
  EXPECT_EQ(encode_command(2, c, limits(), f), EncodeStatus::kOutOfRange);
  EXPECT_EQ(f.id, 0x555U) << "nothing encoded";
}
// A position beyond the 16 bits (the Panda's joint 6 up to 3.7525 rad) goes one turn round and
// comes back exactly where the receiver knows the joint's limits; where they do not reach it (a
// Baxter's wrist), the same frame is out of limits.
TEST(Command, APositionBeyondTheBitsGoesOneTurnRound) {
  ArmModel panda;
  ASSERT_EQ(make_arm_model(cfk::robot_model(cfk::RobotType::kPanda).robot->arms[0], panda), ModelStatus::kOk);
  ArmCommand c;
  c.position_rad << 0.0, -0.785, 0.0, -2.356, 0.0, 3.7, 0.785;
  c.control = kControlEnable;
  CanFrame f;
  EXPECT_EQ(encode_command(3, c, f), EncodeStatus::kOutOfRange) << "no window: not turned";
  ASSERT_EQ(encode_command(3, c, joint_counts(panda, 0.0, 1.0), f), EncodeStatus::kOk);
  const auto raw = static_cast<std::int16_t>(f.data[10] | (f.data[11] << 8));
  EXPECT_EQ(raw, 37000 - kPositionTurnCounts) << "joint 6 sent one turn round";
  ArmCommand out;
  ASSERT_EQ(decode_command(f, 3, joint_counts(panda, 0.0, 1.0), SequenceRule{}, out), DecodeStatus::kOk);
  EXPECT_EQ(out.position_rad(5), 37000 * kPositionLsb_rad);
  EXPECT_EQ(out.position_rad(3), -23560 * kPositionLsb_rad) << "the others as they were";
  ArmCommand baxter_out;
  f.id = kCommandBase + 2U;
  reseal(f, kCmdCrc);
  EXPECT_EQ(decode_command(f, 2, limits(), SequenceRule{}, baxter_out), DecodeStatus::kOutOfLimits);
  // A position the 16 bits can hold, sent a turn round, is not how the encoder writes it: refused
  // (found by fuzzing: a Baxter wrist's 3.03 rad sent as -32500 counts decoded, and re-encoded
  // differently). Here joint 6 at 3.2 rad, which the bits hold, sent as 32000 - 62832 counts.
  f.data[10] = static_cast<std::uint8_t>((32000 - kPositionTurnCounts) & 0xFF);
  f.data[11] = static_cast<std::uint8_t>(((32000 - kPositionTurnCounts) >> 8) & 0xFF);
  f.id = kCommandBase + 3U;
  reseal(f, kCmdCrc);
  EXPECT_EQ(decode_command(f, 3, joint_counts(panda, 0.0, 1.0), SequenceRule{}, out), DecodeStatus::kOutOfLimits);
  // The state frame the same way.
  ArmState st;
  st.position_rad = c.position_rad;
  st.position_rad(5) = 3.7525;
  ASSERT_EQ(encode_state(3, st, joint_counts(panda, kMeasuredSlack_rad, 1.0), f), EncodeStatus::kOk);
  ArmState back;
  ASSERT_EQ(decode_state(f, 3, joint_counts(panda, kMeasuredSlack_rad, 1.5), SequenceRule{}, back), DecodeStatus::kOk);
  EXPECT_EQ(back.position_rad(5), 37525 * kPositionLsb_rad);
  // The other way round: a joint reaching below -3.2767 rad (the Panda's joint 6 mirrored, made up
  // for the test) is sent a turn up and comes back down.
  ArmModel mirrored = panda;
  mirrored.lower_rad(5) = -3.7525;
  mirrored.upper_rad(5) = 0.0175;
  st.position_rad(5) = -3.7;
  ASSERT_EQ(encode_state(3, st, joint_counts(mirrored, kMeasuredSlack_rad, 1.0), f), EncodeStatus::kOk);
  EXPECT_EQ(static_cast<std::int16_t>(f.data[10] | (f.data[11] << 8)), -37000 + kPositionTurnCounts);
  ASSERT_EQ(decode_state(f, 3, joint_counts(mirrored, kMeasuredSlack_rad, 1.5), SequenceRule{}, back),
            DecodeStatus::kOk);
  EXPECT_EQ(back.position_rad(5), -37000 * kPositionLsb_rad);
}

TEST(SmallFrames, EachFailure) {
  CanFrame f;
  Nmt n;
  encode_nmt(Nmt{NmtCommand::kStop, 1}, f);
  f.data[0] = 0x03;
  EXPECT_EQ(decode_nmt(f, n), DecodeStatus::kBadField);
  f.data[0] = 0x01;
  f.data[1] = kMaxNodes + 1;
  EXPECT_EQ(decode_nmt(f, n), DecodeStatus::kBadField);
  f.len = 3;
  EXPECT_EQ(decode_nmt(f, n), DecodeStatus::kWrongLength);
  std::uint8_t counter = 0;
  encode_sync(0, f);
  EXPECT_EQ(decode_sync(f, counter), DecodeStatus::kBadField);
  encode_sync(241, f);
  EXPECT_EQ(decode_sync(f, counter), DecodeStatus::kBadField);
  encode_sync(1, f);
  f.flags = hal::kFrameFd;
  EXPECT_EQ(decode_sync(f, counter), DecodeStatus::kWrongFormat);
  NmtState h;
  encode_heartbeat(1, NmtState::kOperational, f);
  f.data[0] = 0x06;
  EXPECT_EQ(decode_heartbeat(f, 1, h), DecodeStatus::kBadField);
  Emcy e;
  encode_emcy(1, Emcy{}, f);
  f.data[0] = 0x34;
  EXPECT_EQ(decode_emcy(f, 1, e), DecodeStatus::kBadField);
}
TEST(StateFailure, BadDriveStateAndEffortBeyondLimits) {
  ArmState s;
  CanFrame f;
  ASSERT_EQ(encode_state(2, s, f), EncodeStatus::kOk);
  f.data[kStateDrive] = kNumDriveStates;
  reseal(f, kStateCrc);
  ArmState out;
  const JointCounts c = joint_counts(right_arm(), 0.02, 1.5);
  EXPECT_EQ(decode_state(f, 2, c, SequenceRule{}, out), DecodeStatus::kBadField);
  s.effort_nm(0) = 2.5 * right_arm().effort_limit_nm(0);
  ASSERT_EQ(encode_state(2, s, f), EncodeStatus::kOk);
  EXPECT_EQ(decode_state(f, 2, c, SequenceRule{}, out), DecodeStatus::kOutOfLimits);
}
TEST(SphereFailure, BadFragmentAndReservedRadius) {
  SphereFrame s;
  s.num_spheres = 1;
  s.spheres[0].radius_m = 0.1;
  CanFrame f;
  ASSERT_EQ(encode_sphere_frame(0, s, f), EncodeStatus::kOk);
  SphereFrame out;
  CanFrame g = f;
  g.data[kSphereFragment] = 0x11;  // fragment 1 of 1
  reseal(g, kSphereCrc);
  EXPECT_EQ(decode_sphere_frame(g, 0, SequenceRule{}, out), DecodeStatus::kBadField);
  g = f;
  g.data[kSphereFirst + 12] = 0;  // radius 0
  g.data[kSphereFirst + 13] = 0;
  reseal(g, kSphereCrc);
  EXPECT_EQ(decode_sphere_frame(g, 0, SequenceRule{}, out), DecodeStatus::kReservedValue);
}

TEST(BusLoad, FrameTimesAtTheDesignRates) {
  CanFrame cmd, state, sync;
  ASSERT_EQ(encode_command(1, sample_command(), cmd), EncodeStatus::kOk);
  ASSERT_EQ(encode_state(1, ArmState{}, state), EncodeStatus::kOk);
  encode_sync(1, sync);
  // Classic 1-byte frame: 47 + 8 bits without stuffing, at 1 Mbit/s.
  EXPECT_DOUBLE_EQ(frame_time_ns(sync, 1e6, 5e6, false), 55000.0);
  // FD 32 bytes with BRS: 30 bits nominal + (5 + 256 + 4 + 21 + 7 fixed stuff) at 5 Mbit/s.
  EXPECT_DOUBLE_EQ(frame_time_ns(cmd, 1e6, 5e6, false), 30000.0 + 293 * 200.0);
  // Two arms at 1 kHz: about 46 % of the bus (firmware/DESIGN.md §4).
  const double per_cycle = 2 * frame_time_ns(cmd, 1e6, 5e6, false) + 2 * frame_time_ns(state, 1e6, 5e6, false) +
                           frame_time_ns(sync, 1e6, 5e6, false);
  EXPECT_NEAR(per_cycle / 1e6, 0.46, 0.01);
}

// --- the drive ----------------------------------------------------------------------------------

class Drive : public ::testing::Test {
 protected:
  void SetUp() override {
    DriveConfig cfg;
    cfg.node = 2;
    cfg.period_ns = kPeriod_ns;
    drive_.configure(cfg, right_arm());
    drive_.boot(q0_, std::uint64_t{0});
    drain();
  }
  int drain() {
    int n = 0;
    CanFrame f;
    while (drive_.pop(f)) {
      last_ = f;
      ++n;
    }
    return n;
  }
  FrameUse nmt(NmtCommand c) {
    CanFrame f;
    encode_nmt(Nmt{c, 0}, f);
    return drive_.on_frame(f, t_);
  }
  FrameUse command(const JointVector& q, std::uint8_t control) {
    ArmCommand c;
    c.position_rad = q;
    c.control = control;
    c.sequence = seq_++;
    CanFrame f;
    EXPECT_EQ(encode_command(2, c, f), EncodeStatus::kOk);
    return drive_.on_frame(f, t_);
  }
  void sync() {
    CanFrame f;
    encode_sync(1, f);
    EXPECT_EQ(drive_.on_frame(f, t_), FrameUse::kAccepted);
    t_ += kPeriod_ns;
    drive_.report(drive_.setpoint().q_to, JointVector::Zero(), JointVector::Zero(), t_);
  }
  DriveNode drive_;
  JointVector q0_ = JointVector::Constant(0.1);
  static constexpr std::uint64_t kPeriod_ns = 10'000'000;
  std::uint64_t t_ = 0;  ///< the drive's clock (ns)
  std::uint8_t seq_ = 0;
  CanFrame last_;
};

TEST_F(Drive, CommandsWhileDisabledAreRefused) {
  EXPECT_EQ(command(q0_, kControlEnable), FrameUse::kRejected);
  EXPECT_EQ(drive_.counters().command_refused[static_cast<unsigned>(CommandRefusal::kNotOperational)], 1U);
  EXPECT_EQ(drive_.state(), DriveState::kDisabled);
}

TEST_F(Drive, EnablesAtSyncAndFollows) {
  EXPECT_EQ(nmt(NmtCommand::kStart), FrameUse::kAccepted);
  EXPECT_EQ(drive_.state(), DriveState::kReady);
  JointVector q = q0_;
  q(0) += 0.01;
  EXPECT_EQ(command(q, kControlEnable), FrameUse::kAccepted);
  EXPECT_EQ(drive_.state(), DriveState::kReady) << "nothing applies before SYNC";
  sync();
  EXPECT_EQ(drive_.state(), DriveState::kEnabled);
  EXPECT_TRUE(drive_.setpoint().moving);
  EXPECT_DOUBLE_EQ(drive_.setpoint().q_to(0), as_sent(q(0)));
  EXPECT_EQ(drive_.counters().commands_applied, 1U);
}

TEST_F(Drive, RefusesASetpointBeyondOnePeriodsTravel) {
  nmt(NmtCommand::kStart);
  JointVector q = q0_;
  q(1) += 1.5 * right_arm().velocity_limit_radps(1) * 0.01 + 0.001;
  EXPECT_EQ(command(q, kControlEnable), FrameUse::kRejected);
  EXPECT_EQ(drive_.counters().command_refused[static_cast<unsigned>(CommandRefusal::kStepTooLarge)], 1U);
  sync();
  EXPECT_EQ(drive_.state(), DriveState::kReady);
  EXPECT_DOUBLE_EQ(drive_.setpoint().q_to(1), q0_(1));
}

TEST_F(Drive, HoldsWhenCommandsStopForTheTimeout) {
  nmt(NmtCommand::kStart);
  JointVector q = q0_;
  for (int k = 0; k < 10; ++k) {
    q(0) += 0.01;
    ASSERT_EQ(command(q, kControlEnable), FrameUse::kAccepted);
    sync();
  }
  const std::uint64_t last = t_ - kPeriod_ns;
  while (drive_.state() == DriveState::kEnabled && t_ < 1'000'000'000U) {
    drive_.idle(t_);
    t_ += kPeriod_ns;
  }
  EXPECT_EQ(drive_.state(), DriveState::kHold);
  EXPECT_EQ(t_ - kPeriod_ns - last, 200'000'000U) << "hold exactly at the timeout";
  EXPECT_DOUBLE_EQ(drive_.setpoint().q_to(0), as_sent(q(0))) << "holds the last setpoint: no jump";
  EXPECT_EQ(drive_.counters().timeouts, 1U);
  // The stream restarts: a command far ahead in sequence re-arms the drive, within one step.
  seq_ = static_cast<std::uint8_t>(seq_ + 50);
  EXPECT_EQ(command(q, kControlEnable), FrameUse::kAccepted);
  sync();
  EXPECT_EQ(drive_.state(), DriveState::kEnabled);
}

TEST_F(Drive, InvalidFramesDoNotFeedTheWatchdog) {
  nmt(NmtCommand::kStart);
  ASSERT_EQ(command(q0_, kControlEnable), FrameUse::kAccepted);
  sync();
  for (int k = 0; k < 30; ++k) {
    ArmCommand c;
    c.position_rad = q0_;
    c.control = kControlEnable;
    c.sequence = seq_++;
    CanFrame f;
    ASSERT_EQ(encode_command(2, c, f), EncodeStatus::kOk);
    f.data[3] ^= 0x10;  // corrupted
    EXPECT_EQ(drive_.on_frame(f, t_), FrameUse::kRejected);
    sync();
  }
  EXPECT_EQ(drive_.state(), DriveState::kHold);
  EXPECT_EQ(drive_.counters().command_rejected[static_cast<unsigned>(DecodeStatus::kBadCrc)], 30U);
  EXPECT_EQ(drive_.counters().rejected(), 30U);
}

TEST_F(Drive, FollowingErrorFaultsAndResetNeedsTheCauseGone) {
  nmt(NmtCommand::kStart);
  ASSERT_EQ(command(q0_, kControlEnable), FrameUse::kAccepted);
  CanFrame s;
  encode_sync(1, s);
  drive_.on_frame(s, t_);
  JointVector far = q0_;
  far(2) += 0.5;  // the arm was pushed away
  drive_.report(far, JointVector::Zero(), JointVector::Zero(), t_);
  EXPECT_EQ(drive_.state(), DriveState::kFault);
  EXPECT_EQ(command(far, kControlEnable), FrameUse::kRejected);
  EXPECT_EQ(command(far, kControlFaultReset | kControlEnable), FrameUse::kRejected);
  EXPECT_EQ(command(far, kControlFaultReset), FrameUse::kAccepted) << "the fault holds where the arm is: cause gone";
  EXPECT_EQ(drive_.state(), DriveState::kReady);
  EXPECT_EQ(drive_.counters().faults, 1U);
}

TEST_F(Drive, HeartbeatEvery100ms) {
  nmt(NmtCommand::kStart);
  drain();
  int heartbeats = 0;
  for (int k = 0; k <= 100; ++k) {  // 0 .. 1 s
    drive_.idle(t_);
    CanFrame f;
    while (drive_.pop(f)) heartbeats += f.id == kHeartbeatBase + 2;
    t_ += kPeriod_ns;
  }
  EXPECT_EQ(heartbeats, 10);
}

TEST(Link, KeepsTheLastValidStateAndCountsTheRest) {
  ArmLink link;
  link.configure(2, right_arm(), 3);
  ArmState s;
  s.counter = 5;
  CanFrame f;
  ASSERT_EQ(encode_state(2, s, f), EncodeStatus::kOk);
  EXPECT_EQ(link.on_frame(f, 100), DecodeStatus::kOk);
  EXPECT_EQ(link.on_frame(f, 200), DecodeStatus::kDuplicate);
  f.data[0] ^= 1;
  EXPECT_EQ(link.on_frame(f, 300), DecodeStatus::kBadCrc);
  EXPECT_EQ(link.state_time_ns(), 100U);
  EXPECT_EQ(link.counters().total_rejected(), 2U);
  CanFrame other;
  encode_sync(1, other);
  EXPECT_EQ(link.on_frame(other, 400), DecodeStatus::kWrongId);
  EXPECT_TRUE(link.fresh(150, 100));
  EXPECT_FALSE(link.fresh(250, 100));
}

}  // namespace
}  // namespace cfk::proto
