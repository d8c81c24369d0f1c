#pragma once

#include <array>
#include <cstdint>

#include "control/controller.hpp"
#include "hal/can_bus.hpp"
#include "node/arm_link.hpp"
#include "node/peer_link.hpp"
#include "node/target_link.hpp"
#include "node/tracker_link.hpp"

/// The controller as a CAN node: the control cycle (control::Controller) between the bus and the
/// task. It owns one ArmLink per arm it commands and one PeerLink per other robot of the cell, and
/// decides each cycle what may move:
///
///   - an arm whose drive state is stale, or whose drive is disabled or faulted, gets no target
///     and no command (the drive's own watchdog holds it);
///   - while any peer robot is silent (or was never heard), every arm of this controller is
///     brought to a stop (no target: it decelerates within the acceleration limit and holds);
///   - fresh peers' spheres are reciprocal agents, stale ones static and inflated (PeerLink);
///   - each arm follows the latest valid target of its target stream (TargetLink; none or expired:
///     it holds, and still yields), the obstacles are the tracker's latest list (TrackerLink: fresh
///     ones extrapolated to the cycle, stale ones static and inflated); while the tracker is
///     silent (or was never heard) every arm is brought to a stop.
///
/// After the cycle it sends each usable arm's command and, in a cell, this robot's sphere
/// broadcast, and every kStatusEveryCycles cycles each commanded arm's status (0x380 + n). SYNC
/// (with TIME before it every kTimeEveryCycles cycles) is sent by the caller (send_sync) when the cell's timing allows:
/// in lockstep the SYNC producer waits for every peer's broadcast first, so every command of the cycle is on the bus
/// before the drives apply them. No heap, no OS: times are the caller's clock (ns).

namespace cfk::node {

struct NodeConfig {
  int robot = -1;                             ///< -1: plans every robot of the setup; k: only robot k (a cell)
  std::uint64_t state_fresh_ns = 50'000'000;  ///< an arm state older than this is stale
  std::uint8_t max_sequence_delta = 3;
  node::PeerTiming peers{};
  /// Lockstep: cycle k plans with each peer's broadcast of cycle k - 1 (when it has it), whatever
  /// else has already arrived, so a cell run is deterministic.
  bool lockstep = false;
  /// Targets and obstacles come from the bus (target frames, the tracker's list) and replace what
  /// the caller put in Inputs. false: the caller's (in-process runs that give them directly).
  bool inputs_from_bus = true;
  node::TargetTiming targets{};
  node::TrackerTiming tracker{};
};

enum class LinkUse : std::uint8_t { kUsable, kStale, kNotEnabled, kNotOurs };

struct NodeCounters {
  std::uint64_t frames_in = 0;      ///< data frames handed to on_frame
  std::uint64_t syncs_seen = 0;     ///< valid SYNC frames from the cell's producer
  std::uint64_t sync_rejected = 0;  ///< frames on the SYNC id that are no valid SYNC, or any once this node produces it
  std::uint64_t other_frames = 0;   ///< frames no link of this node reads
  std::uint64_t commands_sent = 0;
  std::uint64_t no_buffer = 0;             ///< sends refused with ENOBUFS (dropped, never retried in a loop)
  std::uint64_t encode_failures = 0;       ///< commands not sent: non-finite or unrepresentable
  std::uint64_t stale_cycles = 0;          ///< arm-cycles without a command: the drive's state was stale
  std::uint64_t fault_cycles = 0;          ///< arm-cycles without a command: the drive disabled or faulted
  std::uint64_t peer_stop_cycles = 0;      ///< cycles this controller's arms were stopping: a peer silent
  std::uint64_t stale_peer_cycles = 0;     ///< peer-cycles a peer's spheres were stale (static, inflated)
  std::uint64_t tracker_stop_cycles = 0;   ///< cycles this controller's arms were stopping: the tracker silent
  std::uint64_t tracker_stale_cycles = 0;  ///< cycles the obstacles were stale (static, inflated)
  std::uint64_t untargeted_cycles = 0;     ///< arm-cycles without a live target (none, expired or hold)
  std::uint64_t status_frames = 0;
  std::uint64_t broadcast_frames = 0;
  std::uint64_t broadcast_failures = 0;  ///< cycles whose broadcast could not be encoded (nothing sent)
  control::ArmStatusCounts arm_status{};
};

class ControllerNode {
 public:
  static constexpr int kMaxPeers = kMaxRobots - 1;

  [[nodiscard]] control::SetupStatus configure(const control::Setup& setup, const NodeConfig& config) noexcept;

  /// One received data frame; returns true when a link of this node read it (valid or not).
  bool on_frame(const hal::CanFrame& frame, std::uint64_t now_ns) noexcept;

  /// Every drive of this node reports ready (after NMT start).
  [[nodiscard]] bool drives_ready() const noexcept;
  /// NMT to this node's drives (every node when it plans every robot).
  int send_nmt(proto::NmtCommand command, hal::CanBus& bus) noexcept;

  /// One control cycle at `now_ns`: see the file comment. The caller has set the targets of the
  /// arms this node plans and the obstacles; peer spheres are the node's to fill.
  void cycle(std::uint64_t cycle, std::uint64_t now_ns, control::Inputs& inputs, control::Outputs& outputs,
             hal::CanBus& bus) noexcept;
  /// SYNC of `cycle` at `now_ns` (this node's clock), TIME before it every kTimeEveryCycles cycles.
  hal::BusStatus send_sync(std::uint64_t cycle, std::uint64_t now_ns, hal::CanBus& bus) noexcept;

  /// Lockstep: the SYNC of `cycle` has been on the bus (sent here, or seen from the cell's SYNC
  /// producer) and every arm of this node has reported a state since.
  [[nodiscard]] bool states_arrived(std::uint64_t cycle) const noexcept;
  /// Lockstep: a peer still awaited has not completed its broadcast of `cycle`.
  [[nodiscard]] bool awaiting_peers(std::uint64_t cycle) const noexcept;
  /// Stop waiting for the peers that have not broadcast `cycle` (until they are heard again).
  void give_up_on_peers(std::uint64_t cycle) noexcept;
  /// Lockstep: an arm's target stream is live and its next element (the one its source sends on
  /// the last SYNC) has not come yet. A lockstep run then plans each cycle with the targets meant
  /// for it, whenever the frames are read.
  [[nodiscard]] bool awaiting_targets() const noexcept;
  /// Stop waiting for the streams that have not sent since the SYNC (until they are heard again).
  void give_up_on_targets() noexcept;

  [[nodiscard]] const control::Controller& controller() const noexcept { return controller_; }
  [[nodiscard]] int num_arms() const noexcept { return controller_.num_arms(); }
  [[nodiscard]] bool commands_arm(int arm) const noexcept { return controller_.plans_arm(arm); }
  [[nodiscard]] const node::ArmLink& link(int arm) const noexcept { return arms_[static_cast<unsigned>(arm)].link; }
  [[nodiscard]] LinkUse link_use(int arm) const noexcept { return arms_[static_cast<unsigned>(arm)].use; }
  [[nodiscard]] int num_peers() const noexcept { return peers_.size(); }
  [[nodiscard]] const node::PeerLink& peer(int i) const noexcept { return peers_[i].link; }
  [[nodiscard]] node::PeerStatus peer_status(int i) const noexcept { return peers_[i].status; }
  [[nodiscard]] const NodeCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const node::TargetLink& target_link(int arm) const noexcept {
    return arms_[static_cast<unsigned>(arm)].target;
  }
  [[nodiscard]] node::TargetState target_state(int arm) const noexcept {
    return arms_[static_cast<unsigned>(arm)].target_state;
  }
  [[nodiscard]] const node::TrackerLink& tracker() const noexcept { return tracker_; }
  [[nodiscard]] node::TrackerStatus tracker_status() const noexcept { return tracker_status_; }
  [[nodiscard]] const node::SyncClock& sync_clock() const noexcept { return clock_; }

 private:
  NodeConfig config_{};
  control::Controller controller_{};
  /// What the node keeps of one arm: its drive's link, its target stream, and what the lockstep
  /// exchange notes of both when the SYNC goes out.
  struct Arm {
    node::ArmLink link{};
    LinkUse use{};
    node::TargetLink target{};
    node::TargetState target_state{};
    std::uint8_t status_counter = 0;
    std::uint8_t counter_at_sync = 0;   ///< the link's state counter when the SYNC went out
    std::uint32_t targets_at_sync = 0;  ///< the stream's accepted frames when the SYNC went out
    bool target_awaited = true;         ///< false: gave up on the stream until it sends again
  };
  std::array<Arm, kMaxArms> arms_{};
  node::SyncClock clock_{};  ///< the last SYNC seen or sent
  bool producing_ = false;   ///< this node has sent SYNC: it is the cell's time base
  void note_sync(std::uint8_t counter, std::uint64_t now_ns) noexcept;
  /// The targets and obstacles from the bus into `inputs`; true when the arms must stop.
  bool take_bus_inputs(std::uint64_t now_ns, control::Inputs& inputs) noexcept;
  void send_status(const control::Inputs& inputs, const control::Outputs& outputs, hal::CanBus& bus) noexcept;
  node::TrackerLink tracker_{};
  node::TrackerStatus tracker_status_ = node::TrackerStatus::kNeverHeard;
  bool stopping_ = false;
  /// Another controller of the cell, as this one hears it.
  struct Peer {
    node::PeerLink link{};
    node::PeerStatus status = node::PeerStatus::kNeverHeard;  ///< as of the last cycle
    bool awaited = true;          ///< lockstep waits for its broadcast (false after it failed to come)
    std::uint32_t sets_seen = 0;  ///< its complete sets when it was given up on: a later set means it is back
  };
  FixedVector<Peer, kMaxPeers> peers_{};
  std::array<control::WorldSphere, kMaxBroadcastSpheres> broadcast_{};
  NodeCounters counters_{};
};

}  // namespace cfk::node
