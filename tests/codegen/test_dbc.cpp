// The checked-in DBC (codegen/cfk.dbc) describes the frames the codec writes: every message of
// the codec is in it with its id, length and format, and every signal read the DBC's way (start
// bit, length, sign, scale) from an encoded frame gives back the value that was encoded.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "proto/frames.hpp"

namespace cfk::proto {
namespace {

struct DbcSignal {
  int start, bits;
  bool is_signed;
  double scale;
};
struct DbcMessage {
  std::string name;
  int len = 0;
  bool fd = false;
  std::map<std::string, DbcSignal> signals;
};

std::map<std::uint32_t, DbcMessage> load_dbc() {
  std::ifstream in(std::string(CFK_SOURCE_DIR) + "/codegen/cfk.dbc");
  EXPECT_TRUE(in) << "codegen/cfk.dbc missing";
  std::map<std::uint32_t, DbcMessage> out;
  const std::regex bo(R"(^BO_ (\d+) (\w+): (\d+) \w+)");
  const std::regex sg(R"(^ SG_ (\w+) : (\d+)\|(\d+)@1([+-]) \(([^,]+),0\))");
  const std::regex fd(R"(^BA_ "VFrameFormat" BO_ (\d+) 14;)");
  std::string line;
  std::uint32_t current = 0;
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, bo)) {
      current = static_cast<std::uint32_t>(std::stoul(m[1]));
      out[current].name = m[2];
      out[current].len = std::stoi(m[3]);
    } else if (std::regex_search(line, m, sg)) {
      out[current].signals[m[1]] = DbcSignal{std::stoi(m[2]), std::stoi(m[3]), m[4] == "-", std::stod(m[5])};
    } else if (std::regex_search(line, m, fd)) {
      out[static_cast<std::uint32_t>(std::stoul(m[1]))].fd = true;
    }
  }
  return out;
}

/// A signal's physical value, read the way a DBC tool reads it (Intel byte order).
double read(const CanFrame& f, const DbcSignal& s) {
  std::uint64_t raw = 0;
  for (int b = 0; b < s.bits; ++b) {
    const int bit = s.start + b;
    raw |= static_cast<std::uint64_t>((f.data[static_cast<unsigned>(bit / 8)] >> (bit % 8)) & 1U) << b;
  }
  std::int64_t v = static_cast<std::int64_t>(raw);
  if (s.is_signed && (raw >> (s.bits - 1)) != 0U) v -= static_cast<std::int64_t>(1) << s.bits;
  return static_cast<double>(v) * s.scale;
}

void expect_message(const std::map<std::uint32_t, DbcMessage>& dbc, const CanFrame& f) {
  ASSERT_TRUE(dbc.count(f.id)) << "id 0x" << std::hex << f.id << " not in the DBC";
  const DbcMessage& m = dbc.at(f.id);
  EXPECT_EQ(m.len, f.len) << m.name;
  EXPECT_EQ(m.fd, (f.flags & hal::kFrameFd) != 0U) << m.name;
}

const char* kJoints[kNumJoints] = {"s0", "s1", "e0", "e1", "w0", "w1", "w2"};

TEST(Dbc, CommandSignalsReadBackWhatTheCodecWrote) {
  const auto dbc = load_dbc();
  ArmCommand c;
  c.position_rad << 0.5, -0.7, 1.2, 2.0, -2.5, 1.9, 3.0;
  c.velocity_radps << 0.1, -0.2, 0.3, -0.4, 2.0, -3.9, 0.0;
  c.control = kControlEnable | kControlHold;
  c.sequence = 201;
  for (int node = 1; node <= kMaxNodes; ++node) {
    CanFrame f;
    ASSERT_EQ(encode_command(node, c, f), EncodeStatus::kOk);
    expect_message(dbc, f);
    const auto& s = dbc.at(f.id).signals;
    for (int j = 0; j < kNumJoints; ++j) {
      EXPECT_NEAR(read(f, s.at(std::string("position_") + kJoints[j])), c.position_rad(j), 0.5e-4);
      EXPECT_NEAR(read(f, s.at(std::string("velocity_ff_") + kJoints[j])), c.velocity_radps(j), 1e-4);
    }
    EXPECT_EQ(read(f, s.at("control")), c.control);
    EXPECT_EQ(read(f, s.at("sequence")), c.sequence);
    EXPECT_EQ(read(f, s.at("crc")), frame_crc(f.id, f.data.data(), kCmdCrc));
  }
}

TEST(Dbc, StateSignalsReadBackWhatTheCodecWrote) {
  const auto dbc = load_dbc();
  ArmState st;
  st.position_rad << -0.5, 0.7, -1.2, 0.2, 2.5, -1.0, -3.0;
  st.velocity_radps << -0.1, 0.2, -0.3, 0.4, -2.0, 3.9, 0.5;
  st.effort_nm << 40, -40, 12.5, -12.5, 3.01, -14.99, 0;
  st.drive = DriveState::kHold;
  st.fault_mask = 0x41;
  st.applied = 17;
  st.counter = 250;
  CanFrame f;
  ASSERT_EQ(encode_state(3, st, f), EncodeStatus::kOk);
  expect_message(dbc, f);
  const auto& s = dbc.at(f.id).signals;
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(read(f, s.at(std::string("position_") + kJoints[j])), st.position_rad(j), 0.5e-4);
    EXPECT_NEAR(read(f, s.at(std::string("velocity_") + kJoints[j])), st.velocity_radps(j), 1e-4);
    EXPECT_NEAR(read(f, s.at(std::string("effort_") + kJoints[j])), st.effort_nm(j), 0.005);
  }
  EXPECT_EQ(read(f, s.at("drive_state")), 3);
  EXPECT_EQ(read(f, s.at("fault_mask")), 0x41);
  EXPECT_EQ(read(f, s.at("applied_sequence")), 17);
  EXPECT_EQ(read(f, s.at("tx_counter")), 250);
}

TEST(Dbc, SmallFramesAndSpheres) {
  const auto dbc = load_dbc();
  CanFrame f;
  encode_nmt(Nmt{NmtCommand::kPreOperational, 4}, f);
  expect_message(dbc, f);
  EXPECT_EQ(read(f, dbc.at(f.id).signals.at("command")), 0x80);
  EXPECT_EQ(read(f, dbc.at(f.id).signals.at("node")), 4);
  encode_sync(77, f);
  expect_message(dbc, f);
  EXPECT_EQ(read(f, dbc.at(f.id).signals.at("counter")), 77);
  encode_emcy(5, Emcy{EmcyCode::kFollowingError, 1, 0x08, 1234567}, f);
  expect_message(dbc, f);
  EXPECT_EQ(read(f, dbc.at(f.id).signals.at("error_code")), 0x8611);
  EXPECT_EQ(read(f, dbc.at(f.id).signals.at("detail")), 1234567);
  encode_heartbeat(6, NmtState::kPreOperational, f);
  expect_message(dbc, f);
  EXPECT_EQ(read(f, dbc.at(f.id).signals.at("nmt_state")), 0x7F);
  SphereFrame sp;
  sp.num_spheres = kSpheresPerFrame;
  for (int i = 0; i < kSpheresPerFrame; ++i) {
    sp.spheres[static_cast<unsigned>(i)] =
        BroadcastSphere{{0.1 * i, -0.2 * i, 1.0}, {0.5, -0.5 * i, 0.0}, 0.05 + 0.01 * i};
  }
  ASSERT_EQ(encode_sphere_frame(2, sp, f), EncodeStatus::kOk);
  expect_message(dbc, f);
  const auto& s = dbc.at(f.id).signals;
  for (int i = 0; i < kSpheresPerFrame; ++i) {
    const std::string p = "s" + std::to_string(i) + "_";
    EXPECT_NEAR(read(f, s.at(p + "y")), -0.2 * i, 0.5e-3);
    EXPECT_NEAR(read(f, s.at(p + "vy")), -0.5 * i, 0.5e-3);
    EXPECT_NEAR(read(f, s.at(p + "radius")), 0.05 + 0.01 * i, 0.5e-4);
  }
}

TEST(Dbc, TimeObstaclesTargetsAndStatus) {
  const auto dbc = load_dbc();
  CanFrame f;
  ASSERT_EQ(encode_time(TimeFrame{123456, 0.01}, f), EncodeStatus::kOk);
  expect_message(dbc, f);
  EXPECT_EQ(read(f, dbc.at(f.id).signals.at("cycle")), 123456);
  EXPECT_NEAR(read(f, dbc.at(f.id).signals.at("period")), 0.01, 1e-9);
  ObstacleFrame o;
  o.num_obstacles = 2;
  o.sync_counter = 33;
  o.offset_s = -0.0312;
  o.obstacles[0] = TrackedSphere{BroadcastSphere{{0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, 0.1}, 4};
  o.obstacles[1] = TrackedSphere{BroadcastSphere{{0.4, -1.2, 0.9}, {0.0, 0.3, 0.0}, 0.15}, 201};
  ASSERT_EQ(encode_obstacle_frame(o, f), EncodeStatus::kOk);
  expect_message(dbc, f);
  EXPECT_NEAR(read(f, dbc.at(f.id).signals.at("offset")), -0.0312, 1e-9);
  EXPECT_NEAR(read(f, dbc.at(f.id).signals.at("o1_y")), -1.2, 0.5e-3);
  EXPECT_NEAR(read(f, dbc.at(f.id).signals.at("o1_radius")), 0.15, 0.5e-4);
  EXPECT_EQ(read(f, dbc.at(f.id).signals.at("o1_track")), 201);
  TargetFrame t;
  t.position_m = {0.7, -0.3, 0.25};
  t.quaternion = {0.0, 0.6, 0.8, 0.0};
  t.sequence = 44;
  t.valid_for_s = 30.0;
  ASSERT_EQ(encode_target(4, t, f), EncodeStatus::kOk);
  expect_message(dbc, f);
  EXPECT_NEAR(read(f, dbc.at(f.id).signals.at("position_y")), -0.3, 1e-6);
  EXPECT_NEAR(read(f, dbc.at(f.id).signals.at("qy")), 0.8, 1e-9);
  EXPECT_NEAR(read(f, dbc.at(f.id).signals.at("validity")), 30.0, 1e-9);
  StatusFrame st;
  st.planner = 1;
  st.has_clearance = true;
  st.clearance_m = 0.0123;
  st.has_goal = true;
  st.goal_distance_m = 0.25;
  st.goal_angle_rad = 0.1;
  ASSERT_EQ(encode_arm_status(4, st, f), EncodeStatus::kOk);
  expect_message(dbc, f);
  EXPECT_NEAR(read(f, dbc.at(f.id).signals.at("clearance")), 0.0123, 1e-9);
  EXPECT_NEAR(read(f, dbc.at(f.id).signals.at("goal_distance")), 0.25, 1e-9);
}

TEST(Dbc, DescribesNoMessageTheCodecDoesNotKnow) {
  const auto dbc = load_dbc();
  // NMT, SYNC, TIME, the obstacle list + 6 per node (command, state, EMCY, heartbeat, target,
  // status) + one sphere broadcast per robot
  EXPECT_EQ(dbc.size(), static_cast<std::size_t>(4 + 6 * kMaxNodes + kMaxRobots));
}

}  // namespace
}  // namespace cfk::proto
