// The plant's topics of a DDS cell (issue 21): a PoseStamped target on rt/<ns>/robot_<k>/<arm>/target,
// written by a plain Cyclone participant as a ROS 2 node would, becomes the arm's CAN target frame
// (normalised, numbered, a standing order); a target in another frame, non-finite or off unit length
// is refused and counted, never forwarded; an arm status frame the node sends is published as
// cfk_msgs ArmStatus in SI units; a target frame on the bus is ignored while targets come from DDS.

#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include <dds/dds.h>
#include <gtest/gtest.h>

#include "cfk_msgs/msg/ArmStatus.h"
#include "geometry_msgs/msg/PoseStamped.h"
#include "linux/dds/plant_port.hpp"
#include "linux/dds/sphere_exchange.hpp"
#include "node/target_link.hpp"

namespace cfk::dds {
namespace {

DdsSettings settings() {
  DdsSettings s;
  s.domain = 200 + static_cast<int>(::getpid() % 30);
  s.ros_namespace = "cfk_plant_test";
  s.targets_from_dds = true;
  return s;
}

std::vector<PlantArm> baxter_arms() {
  PlantArm left;
  left.cell_arm = 0;
  left.name = "left";
  PlantArm right;
  right.cell_arm = 1;
  right.name = "right";
  for (int j = 0; j < kNumJoints; ++j) {
    left.joints[static_cast<unsigned>(j)] = "left_j" + std::to_string(j);
    right.joints[static_cast<unsigned>(j)] = "right_j" + std::to_string(j);
  }
  return {left, right};
}

/// What a ROS 2 node of the plant holds: its own participant, a writer of an arm's targets and a
/// reader of its status.
struct PlantNode {
  dds_entity_t participant = 0, target_writer = 0, status_reader = 0;
  explicit PlantNode(const DdsSettings& s) {
    participant = dds_create_participant(static_cast<dds_domainid_t>(s.domain), nullptr, nullptr);
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    const dds_entity_t tt = dds_create_topic(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                             target_topic(s.ros_namespace, 0, "right").c_str(), nullptr, nullptr);
    target_writer = dds_create_writer(participant, tt, qos, nullptr);
    const dds_entity_t st = dds_create_topic(participant, &cfk_msgs_msg_dds__ArmStatus__desc,
                                             status_topic(s.ros_namespace, 0, "right").c_str(), nullptr, nullptr);
    status_reader = dds_create_reader(participant, st, qos, nullptr);
    dds_delete_qos(qos);
  }
  ~PlantNode() { dds_delete(participant); }
  PlantNode(const PlantNode&) = delete;
  PlantNode& operator=(const PlantNode&) = delete;

  void send(const char* frame_id, double x, double y, double z, double qx, double qy, double qz, double qw) const {
    geometry_msgs_msg_dds__PoseStamped_ p{};
    p.header.frame_id = const_cast<char*>(frame_id);
    p.pose.position = {x, y, z};
    p.pose.orientation = {qx, qy, qz, qw};
    ASSERT_EQ(dds_write(target_writer, &p), DDS_RETCODE_OK);
  }
  bool matched() const {
    dds_publication_matched_status_t pub{};
    dds_subscription_matched_status_t sub{};
    return dds_get_publication_matched_status(target_writer, &pub) == DDS_RETCODE_OK && pub.current_count > 0 &&
           dds_get_subscription_matched_status(status_reader, &sub) == DDS_RETCODE_OK && sub.current_count > 0;
  }
};

bool eventually(const std::function<bool()>& done) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

class PlantPortTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    exchange = SphereExchange::open(s, 0, 1, nullptr, error);
    ASSERT_TRUE(exchange) << error;
    port = PlantPort::open(s, exchange->participant(), 0, baxter_arms(), *node, error);
    ASSERT_TRUE(port) << error;
    plant = std::make_unique<PlantNode>(s);
    ASSERT_TRUE(eventually([&] { return plant->matched(); })) << "the plant node never matched the port";
  }
  DdsSettings s = settings();
  std::unique_ptr<node::ControllerNode> node = std::make_unique<node::ControllerNode>();
  std::unique_ptr<SphereExchange> exchange;
  std::unique_ptr<PlantPort> port;
  std::unique_ptr<PlantNode> plant;
};

TEST_F(PlantPortTest, APoseStampedTargetBecomesTheArmsTargetFrame) {
  // A ROS sender's quaternion, rounded to float: normalised, not refused.
  const double c = std::cos(0.25), sn = std::sin(0.25);
  plant->send("world", 0.6, -0.4, 0.3, 0.0, static_cast<float>(sn), 0.0, static_cast<float>(c));
  plant->send("", 0.61, -0.4, 0.3, 0.0, 0.0, 0.0, 1.0);
  std::vector<proto::TargetFrame> got;
  ASSERT_TRUE(eventually([&] {
    hal::CanFrame f;
    while (port->receive(f) == hal::BusStatus::kOk) {
      EXPECT_EQ(hal::standard_id(f), proto::kTargetBase + 2U);  // the right arm's node
      proto::TargetFrame t;
      const proto::SequenceRule any{};
      EXPECT_EQ(proto::decode_target(f, 2, any, t), proto::DecodeStatus::kOk);
      got.push_back(t);
    }
    return got.size() == 2;
  }));
  EXPECT_NEAR(got[0].position_m[0], 0.6, 1e-6);
  EXPECT_NEAR(got[0].position_m[1], -0.4, 1e-6);
  EXPECT_NEAR(got[0].quaternion[0], c, 1e-7);  // w first, as the frame carries it
  EXPECT_NEAR(got[0].quaternion[2], sn, 1e-7);
  EXPECT_FALSE(got[0].hold);
  EXPECT_GT(got[0].valid_for_s, 600.0);  // a standing order (the node caps it)
  EXPECT_EQ(got[0].sequence, 1);
  EXPECT_EQ(got[1].sequence, 2);
  EXPECT_EQ(port->counters().targets_received, 2U);
  EXPECT_EQ(port->counters().targets_refused, 0U);
}

TEST_F(PlantPortTest, ATargetInAnotherFrameNonFiniteOrOffUnitIsRefusedAndNeverForwarded) {
  plant->send("map", 0.6, -0.4, 0.3, 0.0, 0.0, 0.0, 1.0);
  plant->send("world", std::nan(""), -0.4, 0.3, 0.0, 0.0, 0.0, 1.0);
  plant->send("world", 0.6, -0.4, 0.3, 0.0, 0.0, 0.0, 0.99);
  plant->send("world", 11.0, -0.4, 0.3, 0.0, 0.0, 0.0, 1.0);  // beyond the target frame's 10 m
  ASSERT_TRUE(eventually([&] { return port->counters().targets_refused == 4; }))
      << port->counters().targets_refused << " refused";
  hal::CanFrame f;
  EXPECT_EQ(port->receive(f), hal::BusStatus::kEmpty);
  EXPECT_EQ(port->counters().targets_received, 0U);
}

TEST_F(PlantPortTest, TargetsDroppedOnAFullQueueSpendNoNumberTheNodeWouldMiss) {
  // A sender faster than the controller reads: the queue holds 4 frames, the rest are dropped
  // (counted). The next target the node reads must still follow the last it accepted.
  for (int i = 0; i < 8; ++i) plant->send("world", 0.6 + 0.01 * i, -0.4, 0.3, 0.0, 0.0, 0.0, 1.0);
  ASSERT_TRUE(eventually([&] {
    const PlantCounters c = port->counters();
    return c.targets_received + c.queue_full == 8;
  }));
  EXPECT_GT(port->counters().queue_full, 0U);
  node::TargetLink link;
  link.configure(2, 3, node::TargetTiming{});
  const auto drain = [&] {
    int accepted = 0;
    hal::CanFrame f;
    while (port->receive(f) == hal::BusStatus::kOk) accepted += link.on_frame(f, 1000) == proto::DecodeStatus::kOk;
    return accepted;
  };
  EXPECT_EQ(drain(), static_cast<int>(port->counters().targets_received));
  plant->send("world", 0.7, -0.4, 0.3, 0.0, 0.0, 0.0, 1.0);
  int accepted = 0;
  ASSERT_TRUE(eventually([&] { return (accepted += drain()) > 0 || port->counters().queue_full > 8; }));
  EXPECT_EQ(accepted, 1) << "the node refused the target after the drops";
  EXPECT_EQ(link.counters().total_rejected(), 0U);
}

TEST_F(PlantPortTest, TheArmsStatusFrameIsPublishedInSiUnits) {
  proto::StatusFrame st;
  st.planner = static_cast<std::uint8_t>(control::ArmStatus::kAvoiding);
  st.flags = proto::kStatusTargetLive | proto::kStatusTrackerFresh | proto::kStatusDriveUsable;
  st.target_sequence = 7;
  st.has_clearance = true;
  st.clearance_m = 0.0421;
  st.has_goal = true;
  st.goal_distance_m = 0.0123;
  st.goal_angle_rad = 0.004;
  hal::CanFrame frame{};
  ASSERT_EQ(proto::encode_arm_status(2, st, frame), proto::EncodeStatus::kOk);
  port->on_sent(frame);
  void* samples[1] = {nullptr};
  dds_sample_info_t info[1];
  ASSERT_TRUE(eventually([&] { return dds_take(plant->status_reader, samples, info, 1, 1) > 0; }));
  const auto* s = static_cast<const cfk_msgs_msg_dds__ArmStatus_*>(samples[0]);
  EXPECT_STREQ(s->arm, "right");
  EXPECT_STREQ(s->planner, "avoiding");
  EXPECT_STREQ(s->fault, "none");
  EXPECT_TRUE(s->target_live && s->tracker_fresh && s->drive_usable);
  EXPECT_FALSE(s->stopping || s->tracker_stale || s->target_hold);
  EXPECT_EQ(s->target_sequence, 7);
  EXPECT_NEAR(s->clearance, 0.0421, 1e-4);
  EXPECT_NEAR(s->goal_distance, 0.0123, 1e-4);
  EXPECT_NEAR(s->goal_angle, 0.004, 1e-3);
  dds_return_loan(plant->status_reader, samples, 1);
  EXPECT_EQ(port->counters().status_published, 1U);
  EXPECT_EQ(port->counters().joint_states_published, 0U);  // the node has no drive state yet
}

TEST_F(PlantPortTest, ATargetFrameOnTheBusIsIgnoredWhileTargetsComeFromDds) {
  proto::TargetFrame t;
  t.position_m = {0.5, 0.0, 0.2};
  hal::CanFrame f{};
  ASSERT_EQ(proto::encode_target(1, t, f), proto::EncodeStatus::kOk);
  EXPECT_TRUE(port->takes_target(f));
  ASSERT_EQ(proto::encode_target(3, t, f), proto::EncodeStatus::kOk);  // another robot's arm
  EXPECT_FALSE(port->takes_target(f));
  EXPECT_EQ(port->counters().can_targets_ignored, 1U);
}

}  // namespace
}  // namespace cfk::dds
