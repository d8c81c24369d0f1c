// The firmware allocates nothing: FK and all Jacobians over 10,000 configurations, and IK in
// every mode and outcome, run under a counting allocator. A positive control proves the counter sees allocations.

#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "control/controller.hpp"
#include "ik/ik.hpp"
#include "linux/record/allocation_count.hpp"
#include "node/controller_node.hpp"
#include "support/fixtures.hpp"

namespace cfk {
namespace {

TEST(NoAllocation, CounterSeesAllocations) {
  record::CountingScope scope;
  std::vector<int>* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(record::allocations_counted(), 2u);
  if (record::counts_malloc()) {
    void* volatile p = std::malloc(16);
    std::free(p);
    EXPECT_GE(record::allocations_counted(), 3u);
  }
}

TEST(NoAllocation, KinematicsAllocatesNothing) {
  const ArmModel models[2] = {test::baxter_arm(0), test::baxter_arm(1)};
  std::mt19937_64 rng(5);
  std::vector<JointVector> configs;
  for (int i = 0; i < 10000; ++i) configs.push_back(test::random_within_limits(models[i % 2], rng));

  double sink = 0.0;
  {
    record::CountingScope scope;
    ArmData data;
    Jacobian6 J6;
    Jacobian3 J3;
    for (int i = 0; i < 10000; ++i) {
      const ArmModel& model = models[i % 2];
      forward_kinematics(model, data, configs[static_cast<std::size_t>(i)]);
      tool_jacobian(data, J6);
      if (point_jacobian(data, i % kNumJoints, Eigen::Vector3d(0.01, 0.02, 0.03), J3) != KinematicsStatus::kOk) {
        sink += 1e9;
      }
      sink += J6.sum() + J3.sum() + data.tool.p.sum();
    }
    EXPECT_EQ(record::allocations_counted(), 0u);
  }
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(NoAllocation, IkAllocatesNothingInAnyModeOrOutcome) {
  const ArmModel model = test::baxter_arm(1);
  std::mt19937_64 rng(6);
  std::vector<ik::Target> targets;
  for (int i = 0; i < 100; ++i) {
    ArmData data;
    forward_kinematics(model, data, test::random_within_limits(model, rng));
    targets.push_back({data.tool.p, Eigen::Quaterniond(data.tool.R)});
  }
  targets.push_back({Eigen::Vector3d(3.0, 0.0, 0.0), Eigen::Quaterniond::Identity()});    // unreachable
  targets.push_back({Eigen::Vector3d(0.5, 0.0, 0.0), Eigen::Quaterniond(2.0, 0, 0, 0)});  // invalid
  int solved = 0;
  {
    record::CountingScope scope;
    for (std::size_t i = 0; i < targets.size(); ++i) {
      ik::Options options;
      options.mode = i % 10 == 1 ? ik::Mode::kDistance : i % 10 == 2 ? ik::Mode::kManipulability : ik::Mode::kSpeed;
      solved += ik::solve(model, targets[i], joint_midpoint(model), options).status == ik::Status::kSolved;
    }
    EXPECT_EQ(record::allocations_counted(), 0u);
  }
  EXPECT_GE(solved, 95);
}

TEST(NoAllocation, ControlCycleAllocatesNothing) {
  for (control::Planner planner : {control::Planner::kPaper, control::Planner::kCfk}) {
    auto controller = std::make_unique<control::Controller>();
    control::Setup setup;
    setup.parameters.planner = planner;
    ASSERT_EQ(controller->configure(setup), control::SetupStatus::kOk);
    control::Inputs in;
    JointVector neutral;
    neutral << 0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0;
    in.arms[0].q_rad = in.arms[1].q_rad = neutral;
    for (int a = 0; a < 2; ++a) {
      ArmData data;
      forward_kinematics(controller->arm_model(a), data, neutral);
      in.arms[static_cast<unsigned>(a)].has_target = true;
      in.arms[static_cast<unsigned>(a)].target = {data.tool.p, Eigen::Quaterniond(data.tool.R)};
    }
    ASSERT_TRUE(in.obstacles.resize(3));
    control::Outputs out;
    record::CountingScope scope;
    for (int k = 0; k < 200; ++k) {
      for (int o = 0; o < 3; ++o) {
        in.obstacles[o] = {Eigen::Vector3d(1.2 - 0.004 * k, (o - 1) * 0.6, 0.3), 0.1, Eigen::Vector3d(-0.4, 0.0, 0.0)};
      }
      controller->step(in, out);
      for (int a = 0; a < 2; ++a) {
        in.arms[static_cast<unsigned>(a)].q_rad = out.arms[static_cast<unsigned>(a)].q_cmd_rad;
        in.arms[static_cast<unsigned>(a)].qd_radps = out.arms[static_cast<unsigned>(a)].qd_cmd_radps;
      }
    }
    EXPECT_EQ(record::allocations_counted(), 0u);
  }
}

/// A bus that swallows what is sent and hands out a fixed list (for the node's cycle).
class ListBus final : public hal::CanBus {
 public:
  hal::BusStatus send(const hal::CanFrame&) noexcept override { return hal::BusStatus::kOk; }
  hal::BusStatus receive(hal::CanFrame&) noexcept override { return hal::BusStatus::kEmpty; }
};

TEST(NoAllocation, CellNodeCycleAllocatesNothing) {
  // Robot 0 of a two-robot cell: its arms' states and robot 1's broadcast arrive, the node plans,
  // commands and broadcasts, 200 cycles.
  control::Setup setup;
  setup.num_robots = 2;
  setup.robot_base[1].p = Eigen::Vector3d(1.5, 0.0, 0.0);
  node::NodeConfig config;
  config.robot = 0;
  auto n = std::make_unique<node::ControllerNode>();
  ASSERT_EQ(n->configure(setup, config), control::SetupStatus::kOk);
  auto peer = std::make_unique<control::Controller>();
  setup.planned_robots = 0x2;
  ASSERT_EQ(peer->configure(setup), control::SetupStatus::kOk);
  JointVector neutral;
  neutral << 0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0;
  auto in = std::make_unique<control::Inputs>();
  auto peer_in = std::make_unique<control::Inputs>();
  control::Outputs out;
  for (auto& a : peer_in->arms) a.q_rad = neutral;
  ListBus bus;
  std::array<control::WorldSphere, kMaxBroadcastSpheres> spheres{};
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
  record::CountingScope scope;
  for (int k = 0; k < 200; ++k) {
    const auto now = static_cast<std::uint64_t>(k) * 10'000'000ULL;
    for (int a = 0; a < 2; ++a) {
      proto::ArmState st;
      st.position_rad = neutral;
      st.drive = proto::DriveState::kEnabled;
      st.counter = static_cast<std::uint8_t>(k + 1);
      hal::CanFrame f;
      ASSERT_EQ(proto::encode_state(proto::node_of_arm(a), st, f), proto::EncodeStatus::kOk);
      (void)n->on_frame(f, now);
    }
    peer->step(*peer_in, out);
    const int count =
        node::encode_broadcast(1, spheres.data(), peer->planned_spheres(spheres.data(), kMaxBroadcastSpheres),
                               static_cast<std::uint64_t>(k), frames);
    for (int i = 0; i < count; ++i) (void)n->on_frame(frames[static_cast<unsigned>(i)], now);
    // The targets and the tracker's list (three obstacles, measured 5 ms after the last SYNC) from the bus.
    for (int a = 0; a < 2; ++a) {
      ArmData data;
      forward_kinematics(n->controller().arm_model(a), data, neutral);
      const Eigen::Quaterniond q(data.tool.R);
      proto::TargetFrame t;
      t.position_m = {data.tool.p.x(), data.tool.p.y(), data.tool.p.z()};
      t.quaternion = {q.w(), q.x(), q.y(), q.z()};
      t.sequence = static_cast<std::uint8_t>(k);
      hal::CanFrame f;
      ASSERT_EQ(proto::encode_target(proto::node_of_arm(a), t, f), proto::EncodeStatus::kOk);
      (void)n->on_frame(f, now);
    }
    std::array<control::Obstacle, 3> obstacles{};
    for (int o = 0; o < 3; ++o)
      obstacles[static_cast<unsigned>(o)] = {Eigen::Vector3d(1.2 - 0.004 * k, (o - 1) * 0.6, 0.3), 0.1,
                                             Eigen::Vector3d(-0.4, 0.0, 0.0)};
    std::array<hal::CanFrame, proto::kMaxObstacleFragments> lists{};
    const int list_frames = node::encode_obstacle_list(obstacles.data(), 3, static_cast<std::uint8_t>(k),
                                                       proto::sync_counter_of(k > 0 ? k - 1 : 0), 0.005, lists);
    for (int i = 0; i < list_frames; ++i) (void)n->on_frame(lists[static_cast<unsigned>(i)], now);
    n->cycle(static_cast<std::uint64_t>(k), now, *in, out, bus);
    (void)n->send_sync(static_cast<std::uint64_t>(k), now, bus);
  }
  EXPECT_EQ(record::allocations_counted(), 0u);
  EXPECT_GT(n->counters().commands_sent, 300u);
  EXPECT_GT(n->counters().status_frames, 30u);
  EXPECT_EQ(n->peer_status(0), node::PeerStatus::kFresh);
  EXPECT_EQ(n->tracker_status(), node::TrackerStatus::kFresh);
  EXPECT_EQ(n->target_state(0), node::TargetState::kLive);
  EXPECT_EQ(in->obstacles.size(), 3);
}

}  // namespace
}  // namespace cfk
