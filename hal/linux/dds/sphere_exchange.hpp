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
#include "linux/record/histogram.hpp"
#include "node/peer_link.hpp"

/// A cell beyond one CAN bus (README, "A cell over DDS"): each controller keeps its robot's drives
/// on its own bus and exchanges the sphere broadcasts with the other controllers over DDS (Eclipse
/// Cyclone DDS, C API), on ROS 2's conventions: topic rt/<namespace>/robot_<k>/spheres, type
/// cfk_msgs::msg::dds_::SphereSet_ (hal/linux/dds/msg). The firmware does not know: its
/// ControllerNode sends the broadcast's CAN frames as on one bus, and hears the peers' as frames
/// (CellBus routes them here). Outgoing, the frames of one set are decoded into one sample, their
/// quantised values in SI units; incoming, a sample is encoded back into the same frames (the
/// quantisation round-trips exactly), stamped with the time its sender stamped it (not when it
/// came: a set 100 ms late is 100 ms old), and the node's PeerLink judges them as it judges a
/// bus's: fresh, stale (static, inflated) or silent (stop).
///
/// QoS as the peer rules read (firmware/DESIGN.md §2 and firmware/DESIGN.md §4; sphere_qos.hpp):
/// keep last 1 per topic; in realtime best effort (a late set is worth nothing), deadline = the
/// config's peer_stale, liveliness (automatic) lease = peer_silent, DDS's own deadline and
/// liveliness events counted beside the PeerLink's verdict, which stays the one the planner
/// follows; in lockstep reliable and transient-local (the cell waits for every set: a lost one
/// would stall it, and a reader that matches late still gets the first).
///
/// Host code: allocates at open(); after that Cyclone allocates inside its own calls (a sample's
/// serialised form), nothing of ours does. Samples arrive on Cyclone's receive thread and wait in
/// a FrameQueue (hal/linux/dds/frame_queue.hpp).

namespace cfk::dds {

/// Cyclone's configuration for these settings (what CYCLONEDDS_URI may hold, and ddsperf is given
/// beside cfk): the interface, no multicast, unicast discovery of each peer host's participants;
/// with settings.security, DDS Security as participant `identity` ("robot_<k>", "plant") of the
/// cell's files (tools/cell-certs).
[[nodiscard]] std::string cyclone_xml(const DdsSettings& settings, const std::string& identity = "");

/// The first of `identity`'s security files missing from settings.security ("" when all are there,
/// or the cell has no security).
[[nodiscard]] std::string missing_security_file(const DdsSettings& settings, const std::string& identity);

/// "rt/<namespace>/robot_<k>/spheres".
[[nodiscard]] std::string sphere_topic(const std::string& ros_namespace, int robot);

struct ExchangeCounters {
  std::uint64_t sets_published = 0;
  std::uint64_t publish_failures = 0;  ///< dds_write failed, or a set could not be gathered from its frames
  std::uint64_t sets_received = 0;     ///< peer samples turned into frames
  std::uint64_t sets_refused = 0;      ///< a sample that cannot be a broadcast (robot, count, value): dropped
  std::uint64_t queue_full = 0;        ///< frames dropped: the controller had not read the queue
  std::uint64_t sets_late = 0;         ///< realtime: sets older than peer_stale when they came (used stale)
  std::uint64_t deadline_missed = 0;   ///< DDS: a peer's topic missed its deadline (peer_stale)
  std::uint64_t liveliness_lost = 0;   ///< DDS: a peer's writer lost its liveliness (peer_silent)
};

class SphereExchange {
 public:
  /// Joins the cell's domain as robot `robot` of `num_robots`: a writer on its own topic, a reader
  /// on each other robot's. `timing`: the deadline and liveliness QoS (realtime); nullptr: none
  /// (lockstep, where wall time is not the cell's and the lockstep schedule does the waiting).
  /// nullptr and `error` set when Cyclone refuses (configuration, network).
  static std::unique_ptr<SphereExchange> open(const DdsSettings& settings, int robot, int num_robots,
                                              const node::PeerTiming* timing, std::string& error);
  ~SphereExchange();
  SphereExchange(const SphereExchange&) = delete;
  SphereExchange& operator=(const SphereExchange&) = delete;

  /// One frame of this robot's broadcast, as ControllerNode sends it: the set is published when
  /// its last fragment is in (kOk), kBadFrame when it is not one.
  [[nodiscard]] hal::BusStatus send(const hal::CanFrame& frame) noexcept;
  /// The next frame of a peer's broadcast (kEmpty when none waits).
  [[nodiscard]] hal::BusStatus receive(hal::CanFrame& frame) noexcept;
  /// The domain's participant (a dds_entity_t), which the plant's topics join (PlantPort).
  [[nodiscard]] std::int32_t participant() const noexcept;
  /// Every peer's reader has matched this robot's writer and every peer's writer a reader here
  /// (DDS discovery is done: a best-effort set sent before it would be lost).
  [[nodiscard]] bool peers_matched() const noexcept;
  /// Writers ever matched on the peers' topics, over all of them: one per peer in a cell where only
  /// the peers speak for themselves (with DDS Security, a participant that cannot prove it is
  /// that peer never matches).
  [[nodiscard]] std::uint64_t peer_writers_matched() const noexcept;
  /// Remote participants DDS Security refused in this process, each once (no valid identity, or
  /// permissions not signed by the cell's CA); read from Cyclone's log, the only place it says so.
  /// A participant whose writer a reader here matched at another moment is not counted: Cyclone
  /// also logs a refusal for a peer found while this participant's own security is still starting.
  [[nodiscard]] std::uint64_t participants_refused() const;
  /// The participants (GUIDs as Cyclone's log writes them) whose writers the peers' readers here
  /// ever matched, at most 64.
  [[nodiscard]] std::vector<std::string> peer_participants() const;
  /// Readable when frames wait (poll with the bus's socket).
  [[nodiscard]] int event_fd() const noexcept { return queue_.event_fd(); }
  [[nodiscard]] bool is_broadcast(const hal::CanFrame& frame) const noexcept;

  [[nodiscard]] ExchangeCounters counters() const;
  /// Sender's stamp to this controller's receipt (us), for every set received.
  [[nodiscard]] record::Histogram latency_us() const;
  /// What dds_write took in the controller's cycle (us), for every set published.
  [[nodiscard]] const record::Histogram& publish_us() const noexcept { return publish_us_; }

  struct Impl;  ///< Cyclone's entities and the listener's context (sphere_exchange.cpp)

 private:
  SphereExchange() = default;
  friend struct Impl;
  void on_sample(int robot, std::uint8_t counter, const proto::BroadcastSphere* spheres, int n,
                 std::uint64_t stamp_ns) noexcept;

  std::unique_ptr<Impl> impl_;
  int robot_ = 0;
  std::uint64_t stale_after_ns_ = 0;  ///< realtime: peer_stale (a set that old on arrival is late); lockstep: 0
  bool counting_refusals_ = false;    ///< its participant made: DDS Security's refusals count
  // This robot's set being gathered from its frames.
  std::array<proto::BroadcastSphere, kMaxBroadcastSpheres> outgoing_{};
  int outgoing_n_ = 0;
  int outgoing_next_ = 0;  ///< the fragment expected next
  std::uint8_t outgoing_counter_ = 0;
  record::Histogram publish_us_{};
  // The peers' frames, waiting for the controller (written on Cyclone's thread).
  FrameQueue<2U * (kMaxRobots - 1) * proto::kMaxSphereFragments> queue_;
  mutable std::mutex mutex_;  ///< the counters and the latency histogram
  ExchangeCounters counters_{};
  record::Histogram latency_us_{};
};

}  // namespace cfk::dds
