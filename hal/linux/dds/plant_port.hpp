#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hal/can_bus.hpp"
#include "linux/dds/dds_settings.hpp"
#include "linux/dds/frame_queue.hpp"
#include "node/controller_node.hpp"

/// What a controller of a DDS cell shows the plant (README, "A cell over DDS": the topic table),
/// on ROS 2's conventions, so a ROS 2 node talks to cfk with no bridge:
///   rt/<ns>/robot_<k>/<arm>/target   geometry_msgs::msg::dds_::PoseStamped_  in, when the config's
///                                    "targets" is "dds": the arm's tool target (world frame)
///   rt/<ns>/robot_<k>/<arm>/status   cfk_msgs::msg::dds_::ArmStatus_        out, 10 Hz (the CAN arm status)
///   rt/<ns>/robot_<k>/joint_states   sensor_msgs::msg::dds_::JointState_    out, 10 Hz, one sample per arm
///
/// A target sample becomes the CAN target frame the node's TargetLink reads (a standing order,
/// valid for the node's target_max_validity unless another comes; numbered by this port), so the
/// firmware judges it as it judges cfk-task's and cfk-send's. Before that the port refuses
/// (counts, never forwards) a frame_id other than "world" or "" (cfk does not transform), a
/// non-finite or out-of-limits position, and an orientation that is not a unit quaternion within
/// kUnitTolerance (one within it is normalised: ROS senders round). A hold cannot be asked for
/// over DDS (yet): the arm holds when its target expires.
///
/// The status and joint state go out when the node sends the arm's status frame (CellBus hands
/// every sent frame to on_sent): the status is that frame's contents in SI units, the joint
/// state the arm's drive state the node last accepted. QoS: reliable, keep last 1, volatile —
/// a ROS 2 node's default QoS (reliable, volatile) and sensor-data QoS (best effort) both match.
///
/// Host code: allocates at open(); after that only Cyclone does, inside its calls.

namespace cfk::dds {

/// One arm of the controller's robot.
struct PlantArm {
  int cell_arm = 0;                              ///< the node's index of it (its CAN node is cell_arm + 1)
  std::string name;                              ///< the arm's name in its robot's model ("left", "right", "arm")
  std::array<std::string, kNumJoints> joints{};  ///< its URDF joint names
};

struct PlantCounters {
  std::uint64_t targets_received = 0;     ///< samples forwarded to the node as target frames
  std::uint64_t targets_refused = 0;      ///< samples refused here (frame, position, orientation)
  std::uint64_t queue_full = 0;           ///< targets dropped: the controller had not read the queue
  std::uint64_t can_targets_ignored = 0;  ///< target frames on the robot's bus while targets come from DDS
  std::uint64_t status_published = 0;
  std::uint64_t joint_states_published = 0;
  std::uint64_t publish_failures = 0;
};

[[nodiscard]] std::string target_topic(const std::string& ros_namespace, int robot, const std::string& arm);
[[nodiscard]] std::string status_topic(const std::string& ros_namespace, int robot, const std::string& arm);
[[nodiscard]] std::string joint_state_topic(const std::string& ros_namespace, int robot);

class PlantPort {
 public:
  /// How far a target's quaternion may be from unit length to be normalised, not refused.
  static constexpr double kUnitTolerance = 1e-3;

  /// The plant's topics of robot `robot` on `participant` (SphereExchange::participant()); the
  /// target readers only when settings.targets_from_dds. `node` is read for the joint states
  /// (it outlives the port). nullptr and `error` set when Cyclone refuses.
  static std::unique_ptr<PlantPort> open(const DdsSettings& settings, std::int32_t participant, int robot,
                                         const std::vector<PlantArm>& arms, const node::ControllerNode& node,
                                         std::string& error);
  ~PlantPort();
  PlantPort(const PlantPort&) = delete;
  PlantPort& operator=(const PlantPort&) = delete;

  /// A frame the controller sends: its arm's status frame is published (and the arm's joint state).
  void on_sent(const hal::CanFrame& frame) noexcept;
  /// The next target frame made from a sample (kEmpty when none waits).
  [[nodiscard]] hal::BusStatus receive(hal::CanFrame& frame) noexcept { return queue_.take(frame); }
  /// A target frame for one of this port's arms (CellBus ignores them on the bus, counted here).
  [[nodiscard]] bool takes_target(const hal::CanFrame& frame) noexcept;
  [[nodiscard]] int event_fd() const noexcept { return queue_.event_fd(); }
  [[nodiscard]] bool targets_from_dds() const noexcept { return targets_; }
  [[nodiscard]] PlantCounters counters() const;
  [[nodiscard]] const std::vector<PlantArm>& arms() const noexcept { return arms_; }

  struct Impl;  ///< Cyclone's entities and samples (plant_port.cpp)

 private:
  PlantPort() = default;
  friend struct Impl;
  /// A target sample of arm `index` (Cyclone's thread): refused, or queued as a frame.
  void on_target(std::size_t index, const char* frame_id, const std::array<double, 3>& position,
                 const std::array<double, 4>& wxyz) noexcept;

  std::unique_ptr<Impl> impl_;
  const node::ControllerNode* node_ = nullptr;
  int robot_ = 0;
  bool targets_ = false;
  std::vector<PlantArm> arms_;
  std::array<std::uint8_t, kMaxArmsPerRobot> sequence_{};  ///< the last target number given, per arm
  FrameQueue<2U * kMaxArmsPerRobot> queue_;
  mutable std::mutex mutex_;  ///< the counters
  PlantCounters counters_{};
};

}  // namespace cfk::dds
