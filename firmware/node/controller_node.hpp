#pragma once

#include <array>
#include <cstdint>

#include "control/controller.hpp"
#include "hal/can_bus.hpp"
#include "node/arm_link.hpp"
#include "node/peer_link.hpp"

/// The controller as a CAN node: the control cycle (control::Controller) between the bus and the
/// task. It owns one ArmLink per arm it commands and one PeerLink per other robot of the cell, and
/// decides each cycle what may move:
///
///   - an arm whose drive state is stale, or whose drive is disabled or faulted, gets no target
///     and no command (the drive's own watchdog holds it);
///   - while any peer robot is silent (or was never heard), every arm of this controller is
///     brought to a stop (no target: it decelerates within the acceleration limit and holds);
///   - fresh peers' spheres are reciprocal agents, stale ones static and inflated (PeerLink).
///
/// After the cycle it sends each usable arm's command and, in a cell, this robot's sphere
/// broadcast. SYNC is sent by the caller (send_sync) when the cell's timing allows: in lockstep the
/// SYNC producer waits for every peer's broadcast first, so every command of the cycle is on the bus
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
};

enum class LinkUse : std::uint8_t { kUsable, kStale, kNotEnabled, kNotOurs };

struct NodeCounters {
  std::uint64_t frames_in = 0;      ///< data frames handed to on_frame
  std::uint64_t syncs_seen = 0;     ///< valid SYNC frames from the cell's producer
  std::uint64_t sync_rejected = 0;  ///< frames on the SYNC id that are no valid SYNC
  std::uint64_t other_frames = 0;   ///< frames no link of this node reads
  std::uint64_t commands_sent = 0;
  std::uint64_t no_buffer = 0;          ///< sends refused with ENOBUFS (dropped, never retried in a loop)
  std::uint64_t encode_failures = 0;    ///< commands not sent: non-finite or unrepresentable
  std::uint64_t stale_cycles = 0;       ///< arm-cycles without a command: the drive's state was stale
  std::uint64_t fault_cycles = 0;       ///< arm-cycles without a command: the drive disabled or faulted
  std::uint64_t peer_stop_cycles = 0;   ///< cycles this controller's arms were stopping: a peer silent
  std::uint64_t stale_peer_cycles = 0;  ///< peer-cycles a peer's spheres were stale (static, inflated)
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
  hal::BusStatus send_sync(std::uint64_t cycle, hal::CanBus& bus) noexcept;

  /// Lockstep: the SYNC of `cycle` has been on the bus (sent here, or seen from the cell's SYNC
  /// producer) and every arm of this node has reported a state since.
  [[nodiscard]] bool states_arrived(std::uint64_t cycle) const noexcept;
  /// Lockstep: a peer still awaited has not completed its broadcast of `cycle`.
  [[nodiscard]] bool awaiting_peers(std::uint64_t cycle) const noexcept;
  /// Stop waiting for the peers that have not broadcast `cycle` (until they are heard again).
  void give_up_on_peers(std::uint64_t cycle) noexcept;

  [[nodiscard]] const control::Controller& controller() const noexcept { return controller_; }
  [[nodiscard]] int num_arms() const noexcept { return controller_.num_arms(); }
  [[nodiscard]] bool commands_arm(int arm) const noexcept { return controller_.plans_arm(arm); }
  [[nodiscard]] const node::ArmLink& link(int arm) const noexcept { return links_[static_cast<unsigned>(arm)]; }
  [[nodiscard]] LinkUse link_use(int arm) const noexcept { return link_use_[static_cast<unsigned>(arm)]; }
  [[nodiscard]] int num_peers() const noexcept { return peers_.size(); }
  [[nodiscard]] const node::PeerLink& peer(int i) const noexcept { return peers_[i].link; }
  [[nodiscard]] node::PeerStatus peer_status(int i) const noexcept { return peers_[i].status; }
  [[nodiscard]] const NodeCounters& counters() const noexcept { return counters_; }

 private:
  NodeConfig config_{};
  control::Controller controller_{};
  std::array<node::ArmLink, kMaxArms> links_{};
  std::array<LinkUse, kMaxArms> link_use_{};
  std::array<std::uint8_t, kMaxArms> counter_at_sync_{};  ///< each link's state counter when the SYNC went out
  bool sync_seen_ = false;
  std::uint8_t sync_counter_ = 0;
  void note_sync(std::uint8_t counter) noexcept;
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
