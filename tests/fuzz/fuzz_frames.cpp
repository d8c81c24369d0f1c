// libFuzzer target: any bytes as a CAN frame through every decoder. Invariants: no crash or UB
// (ASan/UBSan), a decoder that accepts leaves values within the signal's limits, and an accepted
// command, state, TIME or obstacle frame re-encodes to exactly the same bytes; an accepted target
// is finite, within range and of unit length.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "generated/baxter_model.hpp"
#include "proto/frames.hpp"
#include "require.hpp"
#include "robots/robot_types.hpp"

using namespace cfk;
using namespace cfk::proto;

namespace {

const ArmModel& model() {
  static ArmModel m = [] {
    ArmModel x;
    if (make_arm_model(generated::kBaxter.arms[1], x) != ModelStatus::kOk) std::abort();
    return x;
  }();
  return m;
}

/// The Panda's arm: its joint 6 reaches past the 16 bits, so its positions may come a turn round.
const ArmModel& panda() {
  static ArmModel m = [] {
    ArmModel x;
    if (make_arm_model(robot_model(RobotType::kPanda).robot->arms[0], x) != ModelStatus::kOk) std::abort();
    return x;
  }();
  return m;
}

/// Decoded against an arm's limits, a command or state lies within them and encodes (with the same
/// window) to the very bytes it came from.
void check_positions_round_trip(const CanFrame& f, const SequenceRule& rule, const ArmModel& arm) {
  const JointCounts cmd_limits = joint_counts(arm, 0.0, 1.0);
  ArmCommand c;
  if (decode_command(f, 2, cmd_limits, rule, c) == DecodeStatus::kOk) {
    for (int j = 0; j < kNumJoints; ++j) {
      require(c.position_rad(j) >= arm.lower_rad(j) - kPositionLsb_rad &&
              c.position_rad(j) <= arm.upper_rad(j) + kPositionLsb_rad);
    }
    CanFrame again;
    require(encode_command(2, c, cmd_limits, again) == EncodeStatus::kOk);
    require(std::memcmp(again.data.data(), f.data.data(), kCommandLen) == 0);
  }
  ArmState s;
  const JointCounts window = joint_counts(arm, kMeasuredSlack_rad, 1.5);
  if (decode_state(f, 2, window, rule, s) == DecodeStatus::kOk) {
    CanFrame again;
    require(encode_state(2, s, window, again) == EncodeStatus::kOk);
    require(std::memcmp(again.data.data(), f.data.data(), kStateLen) == 0);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 5) return 0;
  CanFrame f;
  // Bytes 0-1: identifier (a few ids of ours are made likely), 2: flags, 3: length, 4: sequence rule.
  const std::uint16_t raw_id = static_cast<std::uint16_t>(data[0] | (data[1] << 8));
  static const std::uint32_t kOurs[] = {
      kNmtId,          kSyncId, kCommandBase + 2, kStateBase + 2,  kEmcyBase + 2,     kHeartbeatBase + 2,
      kSphereBase + 1, kTimeId, kObstacleId,      kTargetBase + 2, kArmStatusBase + 2};
  f.id = (raw_id & 0x8000U) != 0U ? kOurs[raw_id % 11] : (raw_id & cfk::hal::kStandardIdMask);
  f.flags = static_cast<std::uint8_t>(data[2] & 0x1FU);
  f.len = static_cast<std::uint8_t>(data[3] % (hal::kMaxCanPayload + 1));
  SequenceRule rule{(data[4] & 1U) != 0U, static_cast<std::uint8_t>(data[4] >> 1U), 3};
  const std::size_t n = size - 5 < hal::kMaxCanPayload ? size - 5 : hal::kMaxCanPayload;
  std::memcpy(f.data.data(), data + 5, n);
  // A valid CRC now and then, so the checks after it are reached.
  if ((data[2] & 0x80U) != 0U && f.len >= 2) {
    const std::uint16_t crc = frame_crc(f.id, f.data.data(), f.len - 2);
    f.data[static_cast<std::size_t>(f.len - 2)] = static_cast<std::uint8_t>(crc & 0xFFU);
    f.data[static_cast<std::size_t>(f.len - 1)] = static_cast<std::uint8_t>(crc >> 8U);
  }

  const JointCounts cmd_limits = joint_counts(model(), 0.0, 1.0);
  ArmCommand c;
  if (decode_command(f, 2, cmd_limits, rule, c) == DecodeStatus::kOk) {
    for (int j = 0; j < kNumJoints; ++j) {
      require(std::isfinite(c.position_rad(j)) && c.position_rad(j) >= model().lower_rad(j) - kPositionLsb_rad &&
              c.position_rad(j) <= model().upper_rad(j) + kPositionLsb_rad);
      require(std::fabs(c.velocity_radps(j)) <= model().velocity_limit_radps(j) + kVelocityLsb_radps);
    }
    CanFrame again;
    require(encode_command(2, c, again) == EncodeStatus::kOk);
    require(std::memcmp(again.data.data(), f.data.data(), kCommandLen) == 0);
  }
  ArmState s;
  if (decode_state(f, 2, joint_counts(model(), 0.02, 1.5), rule, s) == DecodeStatus::kOk) {
    CanFrame again;
    require(encode_state(2, s, again) == EncodeStatus::kOk);
    require(std::memcmp(again.data.data(), f.data.data(), kStateLen) == 0);
  }
  check_positions_round_trip(f, rule, panda());
  SphereFrame sp;
  if (decode_sphere_frame(f, 1, rule, sp) == DecodeStatus::kOk) {
    require(sp.num_spheres >= 1 && sp.num_spheres <= kSpheresPerFrame && sp.fragment < sp.fragment_count);
    for (int i = 0; i < sp.num_spheres; ++i) require(sp.spheres[static_cast<std::size_t>(i)].radius_m > 0.0);
  }
  TimeFrame tf;
  if (decode_time(f, tf) == DecodeStatus::kOk) {
    CanFrame again;
    require(tf.period_s > 0.0 && encode_time(tf, again) == EncodeStatus::kOk);
    require(std::memcmp(again.data.data(), f.data.data(), kTimeLen) == 0);
  }
  ObstacleFrame of;
  if (decode_obstacle_frame(f, rule, of) == DecodeStatus::kOk) {
    require(of.num_obstacles >= 0 && of.num_obstacles <= kObstaclesPerFrame && of.fragment < of.fragment_count);
    require(of.sync_counter >= 1 && of.sync_counter <= kSyncCounterMax && std::isfinite(of.offset_s));
    for (int i = 0; i < of.num_obstacles; ++i) require(of.obstacles[static_cast<std::size_t>(i)].sphere.radius_m > 0.0);
    CanFrame again;
    require(encode_obstacle_frame(of, again) == EncodeStatus::kOk);
    require(std::memcmp(again.data.data(), f.data.data(), kObstacleLen) == 0);
  }
  TargetFrame tg;
  if (decode_target(f, 2, rule, tg) == DecodeStatus::kOk && !tg.hold) {
    // Accepted: a finite position within the frame's range and a unit quaternion.
    double norm2 = 0.0;
    for (double q : tg.quaternion) norm2 += q * q;
    require(std::fabs(norm2 - 1.0) < 1e-12);
    for (double p : tg.position_m) require(std::isfinite(p) && std::fabs(p) <= kMaxTargetDistance_m);
  }
  StatusFrame st;
  if (decode_arm_status(f, 2, st) == DecodeStatus::kOk) {
    require(st.planner < kStatusPlannerValues && st.fault < kStatusFaultValues);
    require(!st.has_goal || (st.goal_distance_m >= 0.0 && st.goal_angle_rad >= 0.0));
  }
  Emcy e;
  (void)decode_emcy(f, 2, e);
  NmtState h;
  (void)decode_heartbeat(f, 2, h);
  Nmt nmt;
  if (decode_nmt(f, nmt) == DecodeStatus::kOk) require(nmt.node <= kMaxNodes);
  std::uint8_t counter = 0;
  if (decode_sync(f, counter) == DecodeStatus::kOk) require(counter >= 1 && counter <= kSyncCounterMax);
  (void)frame_time_ns(f, 1e6, 5e6, (data[2] & 0x40U) != 0U);
  return 0;
}
