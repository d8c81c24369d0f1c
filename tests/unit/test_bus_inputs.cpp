// Issue 14: the frames that bring targets and obstacles in and arm status out — byte layout,
// round trips and every rejection — and the links that keep them (TargetLink: streams, standing
// orders, expiry; TrackerLink: reassembly, measurement time against SYNC, fresh / stale / silent).
#include <random>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "node/target_link.hpp"
#include "node/tracker_link.hpp"
#include "proto/frames.hpp"

namespace cfk::node {
namespace {

using proto::CanFrame;
using proto::DecodeStatus;
using proto::EncodeStatus;
using proto::SequenceRule;

void reseal(CanFrame& f, int crc_at) {
  const std::uint16_t crc = proto::frame_crc(f.id, f.data.data(), crc_at);
  f.data[static_cast<unsigned>(crc_at)] = static_cast<std::uint8_t>(crc & 0xFFU);
  f.data[static_cast<unsigned>(crc_at + 1)] = static_cast<std::uint8_t>(crc >> 8U);
}

proto::TargetFrame sample_target(std::uint8_t sequence = 7) {
  proto::TargetFrame t;
  t.position_m = {0.7, -0.25, 0.1};
  const double s = std::sqrt(0.5);
  t.quaternion = {0.0, s, s, 0.0};
  t.sequence = sequence;
  return t;
}

CanFrame target_frame(const proto::TargetFrame& t, int node = 2) {
  CanFrame f;
  EXPECT_EQ(proto::encode_target(node, t, f), EncodeStatus::kOk);
  return f;
}

// --- TIME --------------------------------------------------------------------------------------

TEST(Time, EncodesAndRoundTrips) {
  CanFrame f;
  ASSERT_EQ(proto::encode_time(proto::TimeFrame{1234567, 0.01}, f), EncodeStatus::kOk);
  EXPECT_EQ(f.id, proto::kTimeId);
  EXPECT_EQ(f.len, proto::kTimeLen);
  EXPECT_EQ(f.flags & hal::kFrameFd, 0);
  EXPECT_EQ(f.data[0], 0x87);  // 1234567 = 0x0012D687, little-endian
  EXPECT_EQ(f.data[4], proto::sync_counter_of(1234567));
  EXPECT_EQ(f.data[5] | (f.data[6] << 8), 1000);  // 10 ms in 10 us
  proto::TimeFrame t;
  ASSERT_EQ(proto::decode_time(f, t), DecodeStatus::kOk);
  EXPECT_EQ(t.cycle, 1234567U);
  EXPECT_DOUBLE_EQ(t.period_s, 0.01);
}

TEST(Time, Rejections) {
  CanFrame f;
  ASSERT_EQ(proto::encode_time(proto::TimeFrame{10, 0.01}, f), EncodeStatus::kOk);
  proto::TimeFrame t;
  CanFrame g = f;
  g.data[4] ^= 1U;  // the SYNC counter does not belong to the cycle
  EXPECT_EQ(proto::decode_time(g, t), DecodeStatus::kBadField);
  g = f;
  g.data[5] = g.data[6] = 0;  // no period
  EXPECT_EQ(proto::decode_time(g, t), DecodeStatus::kBadField);
  g = f;
  g.len = 6;
  EXPECT_EQ(proto::decode_time(g, t), DecodeStatus::kWrongLength);
  EXPECT_EQ(proto::encode_time(proto::TimeFrame{1, 0.0}, f), EncodeStatus::kOutOfRange);
  EXPECT_EQ(proto::encode_time(proto::TimeFrame{1, std::nan("")}, f), EncodeStatus::kNonFinite);
}

TEST(Time, CarriesFortyBitsOfCycleAcrossTheThirtyTwoBitWrap) {
  // Below 2^32 the frame is what it always was (byte 7 zero); from 2^32 on byte 7 holds bits 32..39.
  CanFrame f;
  ASSERT_EQ(proto::encode_time(proto::TimeFrame{0xFFFFFFFFULL, 0.001}, f), EncodeStatus::kOk);
  EXPECT_EQ(f.data[proto::kTimeCycleHigh], 0);
  proto::TimeFrame t;
  ASSERT_EQ(proto::decode_time(f, t), DecodeStatus::kOk);
  EXPECT_EQ(t.cycle, 0xFFFFFFFFULL);
  for (const std::uint64_t cycle : std::initializer_list<std::uint64_t>{(1ULL << 32U), (1ULL << 32U) + 7U,
                                                                        1'000'000'000'000ULL, proto::kTimeCycleMax}) {
    ASSERT_EQ(proto::encode_time(proto::TimeFrame{cycle, 0.001}, f), EncodeStatus::kOk) << cycle;
    EXPECT_EQ(f.data[proto::kTimeCycleHigh], cycle >> 32U);
    EXPECT_EQ(f.data[proto::kTimeSyncCounter], proto::sync_counter_of(cycle));
    ASSERT_EQ(proto::decode_time(f, t), DecodeStatus::kOk);
    EXPECT_EQ(t.cycle, cycle);
  }
  // Beyond 40 bits there is no TIME (the followers count SYNCs on).
  EXPECT_EQ(proto::encode_time(proto::TimeFrame{proto::kTimeCycleMax + 1U, 0.001}, f), EncodeStatus::kOutOfRange);
  // The high byte is part of the cycle the SYNC counter must match.
  ASSERT_EQ(proto::encode_time(proto::TimeFrame{(1ULL << 32U) + 7U, 0.001}, f), EncodeStatus::kOk);
  f.data[proto::kTimeCycleHigh] = 2;  // 2^33 + 7: another SYNC counter (2^32 = 16 mod 240)
  EXPECT_EQ(proto::decode_time(f, t), DecodeStatus::kBadField);
}

// --- target ------------------------------------------------------------------------------------

TEST(Target, EncodesByteForByteAndRoundTrips) {
  const CanFrame f = target_frame(sample_target());
  EXPECT_EQ(f.id, proto::kTargetBase + 2);
  EXPECT_EQ(f.len, proto::kTargetLen);
  EXPECT_NE(f.flags & hal::kFrameFd, 0);
  std::int32_t x = 0;
  std::memcpy(&x, &f.data[proto::kTargetPosition], sizeof x);
  EXPECT_EQ(x, 700000);  // um
  std::int32_t qx = 0;
  std::memcpy(&qx, &f.data[proto::kTargetQuaternion + 4], sizeof qx);
  EXPECT_EQ(qx, static_cast<std::int32_t>(std::nearbyint(std::sqrt(0.5) * 1073741824.0)));
  EXPECT_EQ(f.data[proto::kTargetSequence], 7);
  proto::TargetFrame t;
  ASSERT_EQ(proto::decode_target(f, 2, SequenceRule{}, t), DecodeStatus::kOk);
  EXPECT_NEAR(t.position_m[1], -0.25, 1e-12);
  EXPECT_NEAR(t.quaternion[2], std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(t.quaternion[0] * t.quaternion[0] + t.quaternion[1] * t.quaternion[1] +
                  t.quaternion[2] * t.quaternion[2] + t.quaternion[3] * t.quaternion[3],
              1.0, 1e-15);
  EXPECT_FALSE(t.hold);
  EXPECT_EQ(t.valid_for_s, 0.0);
}

TEST(Target, EachRejection) {
  const CanFrame good = target_frame(sample_target());
  proto::TargetFrame out;
  CanFrame f = good;
  f.data[3] ^= 0x10U;
  EXPECT_EQ(proto::decode_target(f, 2, SequenceRule{}, out), DecodeStatus::kBadCrc);
  f = good;
  const std::int32_t far = 10'000'001;  // 1 um beyond 10 m
  std::memcpy(&f.data[proto::kTargetPosition + 8], &far, sizeof far);
  reseal(f, proto::kTargetCrc);
  EXPECT_EQ(proto::decode_target(f, 2, SequenceRule{}, out), DecodeStatus::kOutOfLimits);
  f = good;
  std::int32_t w = 0;
  std::memcpy(&w, &f.data[proto::kTargetQuaternion + 4], sizeof w);
  w += 2000;  // |q| off 1 by ~1.3e-6
  std::memcpy(&f.data[proto::kTargetQuaternion + 4], &w, sizeof w);
  reseal(f, proto::kTargetCrc);
  EXPECT_EQ(proto::decode_target(f, 2, SequenceRule{}, out), DecodeStatus::kOutOfLimits);
  f = good;
  f.data[proto::kTargetFlags] = 0x02;  // a reserved flag
  reseal(f, proto::kTargetCrc);
  EXPECT_EQ(proto::decode_target(f, 2, SequenceRule{}, out), DecodeStatus::kBadField);
  f = good;
  f.data[proto::kTargetFlags] = static_cast<std::uint8_t>(proto::kTargetHold);  // a hold carrying a pose
  reseal(f, proto::kTargetCrc);
  EXPECT_EQ(proto::decode_target(f, 2, SequenceRule{}, out), DecodeStatus::kBadField);
  f = good;
  f.data[proto::kTargetCrc - 1] = 1;  // reserved byte
  reseal(f, proto::kTargetCrc);
  EXPECT_EQ(proto::decode_target(f, 2, SequenceRule{}, out), DecodeStatus::kBadField);
  EXPECT_EQ(proto::decode_target(good, 1, SequenceRule{}, out), DecodeStatus::kWrongId);
  EXPECT_EQ(proto::decode_target(good, 2, SequenceRule{true, 7, 3}, out), DecodeStatus::kDuplicate);
  EXPECT_EQ(proto::decode_target(good, 2, SequenceRule{true, 8, 3}, out), DecodeStatus::kStale);
  EXPECT_EQ(proto::decode_target(good, 2, SequenceRule{true, 2, 3}, out), DecodeStatus::kSequenceJump);
  f = good;
  f.len = 32;
  EXPECT_EQ(proto::decode_target(f, 2, SequenceRule{}, out), DecodeStatus::kWrongLength);
  // Nothing was written by any of them.
  EXPECT_EQ(out.position_m[0], 0.0);
}

TEST(Target, EncoderRefusesWhatItCannotSend) {
  CanFrame f;
  f.id = 0x123;
  proto::TargetFrame t = sample_target();
  t.position_m[0] = std::nan("");
  EXPECT_EQ(proto::encode_target(2, t, f), EncodeStatus::kNonFinite);
  t = sample_target();
  t.position_m[2] = 11.0;
  EXPECT_EQ(proto::encode_target(2, t, f), EncodeStatus::kOutOfRange);
  t = sample_target();
  t.quaternion = {1.0, 0.1, 0.0, 0.0};  // not unit
  EXPECT_EQ(proto::encode_target(2, t, f), EncodeStatus::kOutOfRange);
  t = sample_target();
  t.valid_for_s = 700.0;
  EXPECT_EQ(proto::encode_target(2, t, f), EncodeStatus::kOutOfRange);
  EXPECT_EQ(proto::encode_target(0, sample_target(), f), EncodeStatus::kOutOfRange);
  EXPECT_EQ(f.id, 0x123U);
  proto::TargetFrame hold;
  hold.hold = true;
  hold.position_m = {99.0, 0.0, 0.0};  // ignored: a hold carries no pose
  ASSERT_EQ(proto::encode_target(2, hold, f), EncodeStatus::kOk);
  proto::TargetFrame out;
  ASSERT_EQ(proto::decode_target(f, 2, SequenceRule{}, out), DecodeStatus::kOk);
  EXPECT_TRUE(out.hold);
}

// --- arm status --------------------------------------------------------------------------------

TEST(ArmStatus, RoundTripsAndSaysNone) {
  proto::StatusFrame s;
  s.planner = 1;
  s.fault = 0;
  s.flags =
      static_cast<std::uint8_t>(proto::kStatusTargetLive | proto::kStatusTrackerFresh | proto::kStatusDriveUsable);
  s.target_sequence = 200;
  s.has_clearance = true;
  s.clearance_m = -0.0123;
  s.has_goal = true;
  s.goal_distance_m = 0.4567;
  s.goal_angle_rad = 0.25;
  s.counter = 9;
  CanFrame f;
  ASSERT_EQ(proto::encode_arm_status(2, s, f), EncodeStatus::kOk);
  EXPECT_EQ(f.id, proto::kArmStatusBase + 2);
  proto::StatusFrame out;
  ASSERT_EQ(proto::decode_arm_status(f, 2, out), DecodeStatus::kOk);
  EXPECT_EQ(out.flags, s.flags);
  EXPECT_NEAR(out.clearance_m, -0.0123, 1e-12);
  EXPECT_NEAR(out.goal_distance_m, 0.4567, 1e-12);
  EXPECT_NEAR(out.goal_angle_rad, 0.25, 1e-12);
  proto::StatusFrame none;
  ASSERT_EQ(proto::encode_arm_status(2, none, f), EncodeStatus::kOk);
  ASSERT_EQ(proto::decode_arm_status(f, 2, out), DecodeStatus::kOk);
  EXPECT_FALSE(out.has_clearance);
  EXPECT_FALSE(out.has_goal);
  CanFrame g = f;
  g.data[proto::kStatusPlanner] = proto::kStatusPlannerValues;
  reseal(g, proto::kStatusCrc);
  EXPECT_EQ(proto::decode_arm_status(g, 2, out), DecodeStatus::kBadField);
  g = f;
  g.data[proto::kStatusFlags] = 0x40;
  reseal(g, proto::kStatusCrc);
  EXPECT_EQ(proto::decode_arm_status(g, 2, out), DecodeStatus::kBadField);
  g = f;
  g.data[proto::kStatusGoalDistance] = 0;  // a distance without an angle
  reseal(g, proto::kStatusCrc);
  EXPECT_EQ(proto::decode_arm_status(g, 2, out), DecodeStatus::kBadField);
  g = f;
  g.data[proto::kStatusClearance] = 0x00;
  g.data[proto::kStatusClearance + 1] = 0x80;  // -0x8000: reserved
  reseal(g, proto::kStatusCrc);
  EXPECT_EQ(proto::decode_arm_status(g, 2, out), DecodeStatus::kReservedValue);
  s.goal_distance_m = std::nan("");
  EXPECT_EQ(proto::encode_arm_status(2, s, f), EncodeStatus::kNonFinite);
}

// --- obstacle list -----------------------------------------------------------------------------

control::Obstacle obstacle(double x, double r = 0.1, double vx = 0.0) {
  return control::Obstacle{Eigen::Vector3d(x, 0.2, 0.3), r, Eigen::Vector3d(vx, 0.0, 0.0)};
}

TEST(ObstacleList, FragmentsAndTheEmptyList) {
  std::array<control::Obstacle, 6> obs{};
  for (int i = 0; i < 6; ++i) obs[static_cast<unsigned>(i)] = obstacle(0.1 * i);
  std::array<CanFrame, proto::kMaxObstacleFragments> frames;
  const std::array<std::uint8_t, 6> tracks{10, 11, 12, 13, 14, 200};
  ASSERT_EQ(encode_obstacle_list(obs.data(), 6, 5, 17, -0.03, frames, tracks.data()), 2);
  proto::ObstacleFrame o;
  ASSERT_EQ(proto::decode_obstacle_frame(frames[1], SequenceRule{}, o), DecodeStatus::kOk);
  EXPECT_EQ(o.fragment, 1);
  EXPECT_EQ(o.fragment_count, 2);
  EXPECT_EQ(o.num_obstacles, 3);
  EXPECT_EQ(o.sync_counter, 17);
  EXPECT_NEAR(o.offset_s, -0.03, 1e-12);
  EXPECT_NEAR(o.obstacles[1].sphere.center_m[0], 0.4, 1e-12);
  EXPECT_GE(o.obstacles[1].sphere.radius_m, 0.1 + 0.5 * std::sqrt(3.0) * 1e-3) << "grown to hold the quantised centre";
  EXPECT_EQ(o.obstacles[1].track, 14) << "each obstacle's track identity travels with it";
  EXPECT_EQ(o.obstacles[2].track, 200);
  ASSERT_EQ(encode_obstacle_list(obs.data(), 6, 5, 17, -0.03, frames), 2);
  ASSERT_EQ(proto::decode_obstacle_frame(frames[0], SequenceRule{}, o), DecodeStatus::kOk);
  EXPECT_EQ(o.obstacles[0].track, proto::kNoTrack) << "no identities given: none";
  ASSERT_EQ(encode_obstacle_list(obs.data(), 0, 6, 17, 0.0, frames), 1) << "nothing seen: one empty frame";
  ASSERT_EQ(proto::decode_obstacle_frame(frames[0], SequenceRule{}, o), DecodeStatus::kOk);
  EXPECT_EQ(o.num_obstacles, 0);
  CanFrame g = frames[0];
  g.data[proto::kObstacleFragment] = 0x02;  // empty but claims two fragments
  reseal(g, proto::kObstacleCrc);
  EXPECT_EQ(proto::decode_obstacle_frame(g, SequenceRule{}, o), DecodeStatus::kBadField);
  g = frames[0];
  g.data[proto::kObstacleSync] = 0;  // no SYNC counter is 0
  reseal(g, proto::kObstacleCrc);
  EXPECT_EQ(proto::decode_obstacle_frame(g, SequenceRule{}, o), DecodeStatus::kBadField);
  g = frames[0];
  g.data[proto::kObstacleFirst] = 1;  // a byte beyond the last obstacle
  reseal(g, proto::kObstacleCrc);
  EXPECT_EQ(proto::decode_obstacle_frame(g, SequenceRule{}, o), DecodeStatus::kBadField);
  g = frames[0];
  g.data[proto::kObstacleOffset] = 0xFF;
  g.data[proto::kObstacleOffset + 1] = 0x7F;  // reserved offset
  reseal(g, proto::kObstacleCrc);
  EXPECT_EQ(proto::decode_obstacle_frame(g, SequenceRule{}, o), DecodeStatus::kReservedValue);
}

// --- TrackerLink -------------------------------------------------------------------------------

constexpr std::uint64_t kMs = 1'000'000;

struct Tracker : ::testing::Test {
  TrackerLink link;
  SyncClock clock;
  std::uint8_t sequence = 0;
  void SetUp() override {
    link.configure(3, TrackerTiming{});
    clock.seen = true;
    clock.counter = 10;
    clock.ns = 1000 * kMs;
    clock.period_ns = 10 * kMs;
  }
  /// A list of `n` obstacles measured `offset_s` after SYNC 10, received at `now_ns`.
  DecodeStatus send(int n, double offset_s, std::uint64_t now_ns, double vx = 0.5) {
    std::array<control::Obstacle, 12> obs{};
    for (int i = 0; i < n; ++i) obs[static_cast<unsigned>(i)] = obstacle(0.2 * i, 0.1, vx);
    std::array<CanFrame, proto::kMaxObstacleFragments> frames;
    const int count = encode_obstacle_list(obs.data(), n, sequence++, 10, offset_s, frames);
    DecodeStatus last = DecodeStatus::kOk;
    for (int i = 0; i < count; ++i) last = link.on_frame(frames[static_cast<unsigned>(i)], now_ns, clock);
    return last;
  }
};

TEST_F(Tracker, FreshObstaclesAreExtrapolatedByTheirAge) {
  ASSERT_EQ(send(3, -0.03, 1005 * kMs), DecodeStatus::kOk);  // measured at 970 ms
  control::Inputs in;
  EXPECT_EQ(link.set_obstacles(1010 * kMs, in), TrackerStatus::kFresh);
  ASSERT_EQ(in.obstacles.size(), 3);
  EXPECT_NEAR(in.obstacles[1].center_m.x(), 0.2 + 0.5 * 0.040, 1e-3);  // 40 ms old at 0.5 m/s
  EXPECT_NEAR(in.obstacles[1].velocity_mps.x(), 0.5, 1e-12);
  EXPECT_GT(in.obstacles[1].radius_m, 0.1 + TrackerTiming{}.inflation_m);
  EXPECT_EQ(link.counters().lists, 1U);
}

TEST_F(Tracker, StaleObstaclesAreStaticAndGrowThenSilenceStops) {
  ASSERT_EQ(send(2, 0.0, 1000 * kMs), DecodeStatus::kOk);
  control::Inputs in;
  EXPECT_EQ(link.set_obstacles(1200 * kMs, in), TrackerStatus::kStale);
  ASSERT_EQ(in.obstacles.size(), 2);
  EXPECT_NEAR(in.obstacles[0].center_m.x(), 0.0, 1e-3) << "where it was last measured";
  EXPECT_EQ(in.obstacles[0].velocity_mps.norm(), 0.0);
  EXPECT_NEAR(in.obstacles[0].radius_m, 0.1 + TrackerTiming{}.inflation_m + 2.0 * 0.2, 2e-3)
      << "grown by max_speed x age";
  EXPECT_EQ(link.set_obstacles(1501 * kMs, in), TrackerStatus::kSilent);
  EXPECT_TRUE(in.obstacles.empty());
}

TEST_F(Tracker, TheEmptyListIsValidNeverHeardIsNot) {
  control::Inputs in;
  EXPECT_EQ(link.set_obstacles(1000 * kMs, in), TrackerStatus::kNeverHeard);
  ASSERT_EQ(send(0, 0.0, 1000 * kMs), DecodeStatus::kOk);
  EXPECT_EQ(link.set_obstacles(1010 * kMs, in), TrackerStatus::kFresh);
  EXPECT_TRUE(in.obstacles.empty());
  EXPECT_EQ(link.counters().empty_lists, 1U);
}

TEST_F(Tracker, AListLongerThanTheCapacityIsRefusedWhole) {
  ASSERT_EQ(send(2, 0.0, 1000 * kMs), DecodeStatus::kOk);
  // Nine obstacles come in three fragments of three: the first two might still belong to a list that
  // fits, the third cannot (items 7..9 of 8).
  EXPECT_EQ(send(kMaxObstacles + 1, 0.0, 1010 * kMs), DecodeStatus::kOutOfLimits);
  EXPECT_EQ(link.counters().too_long, 1U) << "its last fragment";
  // Twelve in four: even the first says the list holds at least 10.
  EXPECT_EQ(send(12, 0.0, 1015 * kMs), DecodeStatus::kOutOfLimits);
  EXPECT_EQ(link.counters().too_long, 5U) << "and each of the four";
  control::Inputs in;
  EXPECT_EQ(link.set_obstacles(1020 * kMs, in), TrackerStatus::kFresh);
  EXPECT_EQ(in.obstacles.size(), 2) << "the last list it could take";
}

TEST_F(Tracker, AMeasurementItCannotPlaceIsRefused) {
  SyncClock unknown;  // no SYNC seen
  std::array<control::Obstacle, 1> obs{obstacle(0.0)};
  std::array<CanFrame, proto::kMaxObstacleFragments> frames;
  ASSERT_EQ(encode_obstacle_list(obs.data(), 1, 0, 10, 0.0, frames), 1);
  EXPECT_EQ(link.on_frame(frames[0], 1000 * kMs, unknown), DecodeStatus::kStale);
  ASSERT_EQ(encode_obstacle_list(obs.data(), 1, 1, 10, 0.5, frames), 1);  // 0.5 s in the future
  EXPECT_EQ(link.on_frame(frames[0], 1000 * kMs, clock), DecodeStatus::kStale);
  EXPECT_EQ(link.counters().unplaced, 2U);
  control::Inputs in;
  EXPECT_EQ(link.set_obstacles(1000 * kMs, in), TrackerStatus::kNeverHeard);
}

TEST_F(Tracker, FragmentsInAnyOrderAndACompleteListRepeated) {
  std::array<control::Obstacle, 6> obs{};
  std::array<CanFrame, proto::kMaxObstacleFragments> frames;
  ASSERT_EQ(encode_obstacle_list(obs.data(), 0, 0, 10, 0.0, frames), 1);
  for (int i = 0; i < 6; ++i) obs[static_cast<unsigned>(i)] = obstacle(0.1 * i);
  ASSERT_EQ(encode_obstacle_list(obs.data(), 6, 0, 10, 0.0, frames), 2);
  EXPECT_EQ(link.on_frame(frames[1], 1000 * kMs, clock), DecodeStatus::kOk);
  EXPECT_EQ(link.on_frame(frames[1], 1000 * kMs, clock), DecodeStatus::kDuplicate);
  EXPECT_EQ(link.on_frame(frames[0], 1000 * kMs, clock), DecodeStatus::kOk);
  EXPECT_EQ(link.list_size(), 6);
  EXPECT_EQ(link.on_frame(frames[0], 1000 * kMs, clock), DecodeStatus::kDuplicate);
}

/// A tracked object at 1 m/s along x, measured every 1/30 s with 5 mm of noise on each axis (the
/// simulated tracker's), through a link with or without its track identity.
struct NoisyTrack {
  double rms_error_m = 0.0, largest_jump_m = 0.0, velocity_error_mps = 0.0;
};
NoisyTrack follow(bool tracked) {
  TrackerLink link;
  link.configure(3, TrackerTiming{});
  SyncClock clock{true, 10, 1000 * kMs, 10 * kMs};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.005);
  NoisyTrack out;
  double sum = 0.0, last_x = 0.0;
  int n = 0;
  for (int k = 0; k < 60; ++k) {
    const double t = 0.01 + k / 30.0;  // after SYNC 10
    const double truth = t;            // x = 1 m/s x t
    std::array<control::Obstacle, 1> obs{control::Obstacle{
        Eigen::Vector3d(truth + noise(rng), 0.2 + noise(rng), 0.3 + noise(rng)), 0.1, Eigen::Vector3d(1.0, 0.0, 0.0)}};
    const std::uint8_t id = 7;
    std::array<CanFrame, proto::kMaxObstacleFragments> frames;
    if (encode_obstacle_list(obs.data(), 1, static_cast<std::uint8_t>(k), 10, t, frames, tracked ? &id : nullptr) !=
        1) {
      ADD_FAILURE() << "list " << k << " could not be encoded";
      out.rms_error_m = out.largest_jump_m = out.velocity_error_mps = 1e9;
      return out;
    }
    const auto now = 1000 * kMs + static_cast<std::uint64_t>(t * 1e9) + 5 * kMs;
    EXPECT_EQ(link.on_frame(frames[0], now, clock), DecodeStatus::kOk);
    control::Inputs in;
    EXPECT_EQ(link.set_obstacles(now, in), TrackerStatus::kFresh);
    const double x = in.obstacles[0].center_m.x(), expected = truth + 0.005;
    if (k >= 15) {  // once the filter has settled
      sum +=
          (x - expected) * (x - expected) + (in.obstacles[0].center_m.y() - 0.2) * (in.obstacles[0].center_m.y() - 0.2);
      ++n;
      out.largest_jump_m = std::max(out.largest_jump_m, std::abs((x - last_x) - 1.0 / 30.0));
      out.velocity_error_mps = std::max(out.velocity_error_mps, std::abs(in.obstacles[0].velocity_mps.x() - 1.0));
    }
    last_x = x;
  }
  EXPECT_EQ(n, 45) << "every list from the 15th on was measured";
  out.rms_error_m = n > 0 ? std::sqrt(sum / n) : 1e9;
  return out;
}

TEST(TrackFilter, ATrackedObjectIsSteadierThanItsMeasurements) {
  const NoisyTrack raw = follow(false), filtered = follow(true);
  std::printf("raw: rms %.2f mm, jump %.2f mm; filtered: rms %.2f mm, jump %.2f mm, velocity error %.3f m/s\n",
              1e3 * raw.rms_error_m, 1e3 * raw.largest_jump_m, 1e3 * filtered.rms_error_m,
              1e3 * filtered.largest_jump_m, filtered.velocity_error_mps);
  EXPECT_GT(raw.rms_error_m, 0.004) << "the measurements are as noisy as said";
  EXPECT_LT(filtered.rms_error_m, 0.6 * raw.rms_error_m);
  EXPECT_LT(filtered.largest_jump_m, 0.5 * raw.largest_jump_m) << "list to list, the obstacle jumps less";
  EXPECT_LT(filtered.velocity_error_mps, 0.05);
}

TEST(TrackFilter, NoisesThatMakeNoFilterAreRefused) {
  TrackFilters f;
  EXPECT_TRUE(f.configure(TrackNoise{}));
  TrackNoise zero;
  zero.position_sigma_m = 0.0;  // S could be singular
  EXPECT_FALSE(f.configure(zero));
  TrackNoise nan;
  nan.velocity_sigma_mps = std::nan("");
  EXPECT_FALSE(f.configure(nan));
}

TEST_F(Tracker, AnOlderListLeavesATrackAsItIs) {
  const std::uint8_t id = 4;
  std::array<CanFrame, proto::kMaxObstacleFragments> frames;
  std::array<control::Obstacle, 1> obs{obstacle(0.3, 0.1, 0.0)};
  ASSERT_EQ(encode_obstacle_list(obs.data(), 1, 0, 10, 0.05, frames, &id), 1);
  ASSERT_EQ(link.on_frame(frames[0], 1060 * kMs, clock), DecodeStatus::kOk);
  obs[0] = obstacle(0.34, 0.1, 0.0);  // measured before the first, delivered after it
  ASSERT_EQ(encode_obstacle_list(obs.data(), 1, 1, 10, 0.02, frames, &id), 1);
  ASSERT_EQ(link.on_frame(frames[0], 1061 * kMs, clock), DecodeStatus::kOk);
  control::Inputs in;
  ASSERT_EQ(link.set_obstacles(1062 * kMs, in), TrackerStatus::kFresh);
  EXPECT_NEAR(in.obstacles[0].center_m.x(), 0.3, 1e-3) << "the newer measurement stands";
}

TEST_F(Tracker, OneIdentityForTwoObstaclesRefusesTheList) {
  std::array<control::Obstacle, 2> obs{obstacle(0.0), obstacle(0.5)};
  const std::array<std::uint8_t, 2> same{3, 3};
  std::array<CanFrame, proto::kMaxObstacleFragments> frames;
  ASSERT_EQ(encode_obstacle_list(obs.data(), 2, 0, 10, 0.0, frames, same.data()), 1);
  EXPECT_EQ(link.on_frame(frames[0], 1000 * kMs, clock), DecodeStatus::kBadField);
  EXPECT_EQ(link.counters().duplicate_tracks, 1U);
  control::Inputs in;
  EXPECT_EQ(link.set_obstacles(1000 * kMs, in), TrackerStatus::kNeverHeard);
}

TEST_F(Tracker, AnIdentityThatJumpsStartsItsTrackAgain) {
  const std::uint8_t id = 9;
  std::array<CanFrame, proto::kMaxObstacleFragments> frames;
  for (int k = 0; k < 2; ++k) {
    // The same identity a metre away from where it was: another object, not a fast one.
    std::array<control::Obstacle, 1> obs{obstacle(k == 0 ? 0.0 : 1.0, 0.1, 0.0)};
    ASSERT_EQ(encode_obstacle_list(obs.data(), 1, static_cast<std::uint8_t>(k), 10, 0.01 * k, frames, &id), 1);
    ASSERT_EQ(link.on_frame(frames[0], (1001 + 10 * k) * kMs, clock), DecodeStatus::kOk);
  }
  control::Inputs in;
  EXPECT_EQ(link.set_obstacles(1011 * kMs, in), TrackerStatus::kFresh);
  EXPECT_NEAR(in.obstacles[0].center_m.x(), 1.0, 1e-3);
  EXPECT_NEAR(in.obstacles[0].velocity_mps.norm(), 0.0, 1e-9);
}

TEST(SyncClock, PlacesCountersAroundTheWrap) {
  SyncClock c{true, 239, 5000 * kMs, 10 * kMs};
  std::uint64_t t = 0;
  ASSERT_TRUE(c.time_of(1, t));  // two SYNCs later (239, 240, 1)
  EXPECT_EQ(t, 5020 * kMs);
  ASSERT_TRUE(c.time_of(230, t));
  EXPECT_EQ(t, 4910 * kMs);
  EXPECT_FALSE(c.time_of(0, t));
  EXPECT_FALSE(SyncClock{}.time_of(1, t));
}

// --- TargetLink --------------------------------------------------------------------------------

TEST(TargetLinkTest, AStreamExpiresAfterTheStaleTime) {
  TargetLink link;
  link.configure(2, 3, TargetTiming{});
  control::ArmInput in;
  EXPECT_EQ(link.apply(0, in), TargetState::kNone);
  EXPECT_FALSE(in.has_target);
  ASSERT_EQ(link.on_frame(target_frame(sample_target(7)), 100 * kMs), DecodeStatus::kOk);
  EXPECT_EQ(link.apply(299 * kMs, in), TargetState::kLive);
  EXPECT_TRUE(in.has_target);
  EXPECT_NEAR(in.target.position_m.x(), 0.7, 1e-12);
  EXPECT_NEAR(in.target.orientation.norm(), 1.0, 1e-12);
  EXPECT_EQ(link.apply(300 * kMs, in), TargetState::kNone);
  EXPECT_FALSE(in.has_target);
  EXPECT_EQ(link.counters().expired, 1U);
  // Nothing live: a source may begin with any sequence.
  EXPECT_EQ(link.on_frame(target_frame(sample_target(200)), 400 * kMs), DecodeStatus::kOk);
  // While live, the sequence rule holds.
  EXPECT_EQ(link.on_frame(target_frame(sample_target(100)), 410 * kMs), DecodeStatus::kStale);
  EXPECT_EQ(link.on_frame(target_frame(sample_target(201)), 420 * kMs), DecodeStatus::kOk);
}

TEST(TargetLinkTest, AStandingOrderAndHold) {
  TargetLink link;
  link.configure(2, 3, TargetTiming{});
  proto::TargetFrame t = sample_target(1);
  t.valid_for_s = 5.0;
  ASSERT_EQ(link.on_frame(target_frame(t), 0), DecodeStatus::kOk);
  control::ArmInput in;
  EXPECT_EQ(link.apply(4900 * kMs, in), TargetState::kLive);
  EXPECT_FALSE(link.streaming(4900 * kMs));
  EXPECT_EQ(link.apply(5000 * kMs, in), TargetState::kNone);
  proto::TargetFrame hold;
  hold.hold = true;
  hold.sequence = 9;
  ASSERT_EQ(link.on_frame(target_frame(hold), 6000 * kMs), DecodeStatus::kOk);
  EXPECT_EQ(link.apply(6010 * kMs, in), TargetState::kHold);
  EXPECT_FALSE(in.has_target);
  EXPECT_TRUE(link.streaming(6010 * kMs));
  proto::TargetFrame bad = sample_target(10);
  CanFrame f = target_frame(bad);
  f.data[5] ^= 1U;
  EXPECT_EQ(link.on_frame(f, 6020 * kMs), DecodeStatus::kBadCrc);
  EXPECT_EQ(link.counters().rejected[static_cast<unsigned>(DecodeStatus::kBadCrc)], 1U);
  EXPECT_EQ(link.on_frame(target_frame(sample_target(10), 1), 6030 * kMs), DecodeStatus::kWrongId);
}

}  // namespace
}  // namespace cfk::node
