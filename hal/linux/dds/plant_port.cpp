#include "linux/dds/plant_port.hpp"

#include <cmath>
#include <cstring>
#include <ctime>

#include <dds/dds.h>

#include "cfk_msgs/msg/ArmStatus.h"
#include "control/input_checks.hpp"
#include "geometry_msgs/msg/PoseStamped.h"
#include "linux/clock.hpp"
#include "linux/record/allocation_count.hpp"
#include "sensor_msgs/msg/JointState.h"

namespace cfk::dds {

namespace {

using TargetSample = geometry_msgs_msg_dds__PoseStamped_;
using StatusSample = cfk_msgs_msg_dds__ArmStatus_;
using JointSample = sensor_msgs_msg_dds__JointState_;

/// The robot's topics: rt/<namespace>/robot_<k>/...
std::string robot_prefix(const std::string& ros_namespace, int robot) {
  return "rt/" + ros_namespace + "/robot_" + std::to_string(robot) + "/";
}

void stamp_now(builtin_interfaces_msg_dds__Time_& t) {
  const auto now = static_cast<std::uint64_t>(dds_time());
  t.sec = static_cast<std::int32_t>(now / 1'000'000'000ULL);
  t.nanosec = static_cast<std::uint32_t>(now % 1'000'000'000ULL);
}

}  // namespace

std::string target_topic(const std::string& ros_namespace, int robot, const std::string& arm) {
  return robot_prefix(ros_namespace, robot) + arm + "/target";
}
std::string status_topic(const std::string& ros_namespace, int robot, const std::string& arm) {
  return robot_prefix(ros_namespace, robot) + arm + "/status";
}
std::string joint_state_topic(const std::string& ros_namespace, int robot) {
  return robot_prefix(ros_namespace, robot) + "joint_states";
}

/// Cyclone's entities; per arm a target reader (its listener's context), a status writer and the
/// outgoing samples in fixed storage (their strings point into the port's PlantArm names).
struct PlantPort::Impl {
  struct Arm {
    PlantPort* owner = nullptr;
    std::size_t index = 0;
    dds_entity_t target_reader = 0, status_writer = 0;
    TargetSample target{};  ///< taken into (its frame_id is Cyclone's, allocated once and reused)
    StatusSample status{};
    std::array<char*, kNumJoints> names{};
    std::array<double, kNumJoints> position{}, velocity{}, effort{};
    JointSample joints{};
    Arm() = default;
    ~Arm() { dds_free(target.header.frame_id); }
    Arm(const Arm&) = delete;
    Arm& operator=(const Arm&) = delete;
  };
  dds_entity_t joint_writer = 0;
  std::vector<std::unique_ptr<Arm>> arms;

  static void on_data(dds_entity_t reader, void* arg) {
    auto* a = static_cast<Arm*>(arg);
    void* samples[1] = {&a->target};
    dds_sample_info_t info[1];
    for (;;) {
      if (dds_take(reader, samples, info, 1, 1) <= 0) return;
      if (!info[0].valid_data) continue;
      const auto& p = a->target.pose;
      a->owner->on_target(a->index, a->target.header.frame_id, {p.position.x, p.position.y, p.position.z},
                          {p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z});
    }
  }
};

namespace {

template <std::size_t N>
void fixed_sequence(dds_sequence_double& s, std::array<double, N>& storage) {
  s._buffer = storage.data();
  s._length = s._maximum = static_cast<std::uint32_t>(N);
  s._release = false;
}

}  // namespace

std::unique_ptr<PlantPort> PlantPort::open(const DdsSettings& settings, std::int32_t participant, int robot,
                                           const std::vector<PlantArm>& arms, const node::ControllerNode& node,
                                           std::string& error) {
  if (arms.empty() || arms.size() > static_cast<std::size_t>(kMaxArmsPerRobot)) {
    error = "DDS: robot " + std::to_string(robot) + " has no arm the plant's topics could serve";
    return nullptr;
  }
  std::unique_ptr<PlantPort> port(new PlantPort());
  PlantPort& pp = *port;
  pp.node_ = &node;
  pp.robot_ = robot;
  pp.targets_ = settings.targets_from_dds;
  pp.arms_ = arms;
  pp.impl_ = std::make_unique<Impl>();
  if (pp.queue_.event_fd() < 0) {
    error = std::string("DDS: eventfd: ") + std::strerror(errno);
    return nullptr;
  }
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const auto fail = [&](const std::string& what, dds_return_t rc) {
    if (error.empty()) error = "DDS: cannot create " + what + ": " + dds_strretcode(rc);
  };
  const std::string joints_name = joint_state_topic(settings.ros_namespace, robot);
  const dds_entity_t joints_topic =
      dds_create_topic(participant, &sensor_msgs_msg_dds__JointState__desc, joints_name.c_str(), nullptr, nullptr);
  if (joints_topic < 0) fail("topic " + joints_name, joints_topic);
  if (error.empty()) {
    pp.impl_->joint_writer = dds_create_writer(participant, joints_topic, qos, nullptr);
    if (pp.impl_->joint_writer < 0) fail("the joint state writer", pp.impl_->joint_writer);
  }
  for (std::size_t i = 0; i < pp.arms_.size() && error.empty(); ++i) {
    auto a = std::make_unique<Impl::Arm>();
    a->owner = &pp;
    a->index = i;
    PlantArm& arm = pp.arms_[i];
    const std::string status_name = status_topic(settings.ros_namespace, robot, arm.name);
    const dds_entity_t st =
        dds_create_topic(participant, &cfk_msgs_msg_dds__ArmStatus__desc, status_name.c_str(), nullptr, nullptr);
    if (st < 0) fail("topic " + status_name, st);
    a->status_writer = st < 0 ? st : dds_create_writer(participant, st, qos, nullptr);
    if (a->status_writer < 0) fail("the status writer of " + arm.name, a->status_writer);
    if (pp.targets_ && error.empty()) {
      const std::string target_name = target_topic(settings.ros_namespace, robot, arm.name);
      const dds_entity_t tt = dds_create_topic(participant, &geometry_msgs_msg_dds__PoseStamped__desc,
                                               target_name.c_str(), nullptr, nullptr);
      if (tt < 0) fail("topic " + target_name, tt);
      dds_listener_t* listener = dds_create_listener(a.get());
      dds_lset_data_available(listener, &Impl::on_data);
      a->target_reader = tt < 0 ? tt : dds_create_reader(participant, tt, qos, listener);
      dds_delete_listener(listener);
      if (a->target_reader < 0) fail("the target reader of " + arm.name, a->target_reader);
    }
    a->status.header.frame_id = const_cast<char*>("world");
    a->status.robot = static_cast<std::uint8_t>(robot);
    a->status.arm = arm.name.data();
    a->joints.header.frame_id = const_cast<char*>("");
    for (int j = 0; j < kNumJoints; ++j)
      a->names[static_cast<unsigned>(j)] = arm.joints[static_cast<unsigned>(j)].data();
    a->joints.name._buffer = a->names.data();
    a->joints.name._length = a->joints.name._maximum = kNumJoints;
    a->joints.name._release = false;
    fixed_sequence(a->joints.position, a->position);
    fixed_sequence(a->joints.velocity, a->velocity);
    fixed_sequence(a->joints.effort, a->effort);
    pp.impl_->arms.push_back(std::move(a));
  }
  dds_delete_qos(qos);
  if (!error.empty()) return nullptr;
  return port;
}

PlantPort::~PlantPort() {
  // The entities go with the participant (SphereExchange's); the readers' listeners first.
  if (!impl_) return;
  for (const auto& a : impl_->arms)
    if (a->target_reader > 0) dds_delete(a->target_reader);
}

void PlantPort::on_target(std::size_t index, const char* frame_id, const std::array<double, 3>& position,
                          const std::array<double, 4>& wxyz) noexcept {
  const bool frame_ok = frame_id == nullptr || frame_id[0] == '\0' || std::strcmp(frame_id, "world") == 0;
  bool pose_ok = frame_ok;
  for (const double x : position) pose_ok = pose_ok && std::isfinite(x) && std::fabs(x) <= proto::kMaxTargetDistance_m;
  double norm2 = 0.0;
  for (const double x : wxyz) norm2 += x * x;
  const double norm = std::sqrt(norm2);
  pose_ok = pose_ok && std::isfinite(norm) && std::fabs(norm - 1.0) <= kUnitTolerance;
  hal::CanFrame frame{};
  if (pose_ok) {
    proto::TargetFrame t;
    t.position_m = position;
    for (std::size_t k = 0; k < 4; ++k) t.quaternion[k] = wxyz[k] / norm;
    t.sequence = static_cast<std::uint8_t>(sequence_[index] + 1U);
    // A standing order as long as the frame can say (the node caps it at target_max_validity).
    t.valid_for_s = proto::kTargetValidityLsb_s * 65535.0;
    pose_ok = proto::encode_target(arms_[index].cell_arm + 1, t, frame) == proto::EncodeStatus::kOk;
  }
  const bool queued = pose_ok && queue_.push(&frame, 1, hal::linux_clock::read(CLOCK_MONOTONIC));
  // The number is spent only on a target the node will read: TargetLink takes the next one only
  // within max_sequence_delta of the last it accepted.
  if (queued) sequence_[index] = static_cast<std::uint8_t>(sequence_[index] + 1U);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!pose_ok) {
    ++counters_.targets_refused;
  } else if (!queued) {
    ++counters_.queue_full;
  } else {
    ++counters_.targets_received;
  }
}

bool PlantPort::takes_target(const hal::CanFrame& frame) noexcept {
  if (!targets_) return false;
  const std::uint32_t id = hal::standard_id(frame);
  for (const PlantArm& a : arms_) {
    if (id != proto::kTargetBase + static_cast<std::uint32_t>(a.cell_arm + 1)) continue;
    std::lock_guard<std::mutex> lock(mutex_);
    ++counters_.can_targets_ignored;
    return true;
  }
  return false;
}

void PlantPort::on_sent(const hal::CanFrame& frame) noexcept {
  const std::uint32_t id = hal::standard_id(frame);
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    const int cell_arm = arms_[i].cell_arm;
    if (id != proto::kArmStatusBase + static_cast<std::uint32_t>(cell_arm + 1)) continue;
    proto::StatusFrame f;
    if (proto::decode_arm_status(frame, cell_arm + 1, f) != proto::DecodeStatus::kOk) return;
    Impl::Arm& a = *impl_->arms[i];
    StatusSample& s = a.status;
    stamp_now(s.header.stamp);
    s.planner = const_cast<char*>(control::to_string(static_cast<control::ArmStatus>(f.planner)));
    s.fault = const_cast<char*>(control::to_string(static_cast<control::InputFault>(f.fault)));
    s.target_live = (f.flags & proto::kStatusTargetLive) != 0U;
    s.target_hold = (f.flags & proto::kStatusTargetHold) != 0U;
    s.tracker_fresh = (f.flags & proto::kStatusTrackerFresh) != 0U;
    s.tracker_stale = (f.flags & proto::kStatusTrackerStale) != 0U;
    s.stopping = (f.flags & proto::kStatusStopping) != 0U;
    s.drive_usable = (f.flags & proto::kStatusDriveUsable) != 0U;
    s.target_sequence = f.target_sequence;
    s.has_clearance = f.has_clearance;
    s.clearance = f.clearance_m;
    s.has_goal = f.has_goal;
    s.goal_distance = f.goal_distance_m;
    s.goal_angle = f.goal_angle_rad;
    s.counter = f.counter;
    const node::ArmLink& link = node_->link(cell_arm);
    bool joints = link.has_state();
    if (joints) {
      stamp_now(a.joints.header.stamp);
      const proto::ArmState& state = link.state();
      for (int j = 0; j < kNumJoints; ++j) {
        a.position[static_cast<unsigned>(j)] = state.position_rad[j];
        a.velocity[static_cast<unsigned>(j)] = state.velocity_radps[j];
        a.effort[static_cast<unsigned>(j)] = state.effort_nm[j];
      }
    }
    dds_return_t rs = 0, rj = DDS_RETCODE_OK;
    {
      const record::LibraryScope library;  // Cyclone's allocations are its own (counted apart)
      rs = dds_write(a.status_writer, &s);
      if (joints) rj = dds_write(impl_->joint_writer, &a.joints);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (rs == DDS_RETCODE_OK) ++counters_.status_published;
    if (joints && rj == DDS_RETCODE_OK) ++counters_.joint_states_published;
    counters_.publish_failures += (rs != DDS_RETCODE_OK ? 1U : 0U) + (rj != DDS_RETCODE_OK ? 1U : 0U);
    return;
  }
}

PlantCounters PlantPort::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

}  // namespace cfk::dds
