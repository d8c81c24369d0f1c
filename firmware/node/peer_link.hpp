#pragma once

#include <array>
#include <cstdint>

#include "control/controller.hpp"
#include "node/fragment_assembly.hpp"
#include "node/link_status.hpp"
#include "proto/frames.hpp"

/// The sphere broadcast of a cell of several controllers (firmware/DESIGN.md §4, 0x280 + robot k): each
/// controller sends its arms' spheres every cycle, in fragments of kSpheresPerFrame, and reads the
/// other robots'. A PeerLink reassembles one robot's broadcast and says how far to trust it:
///
///   fresh   (a complete set no older than stale_after): reciprocal agents at their broadcast
///           velocities — the peer avoids too, each takes half (ORCA's u/2);
///   stale   (older): the last spheres, static, each inflated by the distance it could have
///           travelled since (max_sphere_speed x age) — this controller takes all the avoidance;
///   silent  (older than silent_after, or never heard): no spheres — the caller brings its arms
///           to a stop rather than guess where the peer is.
///
/// Every frame on the robot's id that is not used is counted by reason. No OS: times are the
/// caller's clock (ns).

namespace cfk::node {

struct PeerTiming {
  std::uint64_t stale_after_ns = 30'000'000;    ///< 3 periods at 100 Hz
  std::uint64_t silent_after_ns = 200'000'000;  ///< as long as the drives' command watchdog
  double max_sphere_speed_mps = 3.0;            ///< a bound on any sphere of a Baxter arm
};

using PeerStatus = LinkStatus;

struct PeerCounters {
  RejectCounts rejected{};            ///< by decode status (a repeated fragment: kDuplicate)
  std::uint32_t fragments = 0;        ///< accepted fragments
  std::uint32_t sets = 0;             ///< complete broadcasts
  std::uint32_t incomplete_sets = 0;  ///< broadcasts given up: a newer one began before every fragment came
  [[nodiscard]] std::uint32_t total_rejected() const noexcept { return node::total_rejected(rejected); }
};

class PeerLink {
 public:
  void configure(int robot, std::uint8_t max_sequence_delta, const PeerTiming& timing) noexcept;

  /// Uses the frame when it is this robot's broadcast; kWrongId when it is not.
  proto::DecodeStatus on_frame(const proto::CanFrame& frame, std::uint64_t now_ns) noexcept;

  [[nodiscard]] PeerStatus status(std::uint64_t now_ns) const noexcept;
  /// Appends this peer's spheres to `in` as the status says (see the file comment); returns it.
  /// `wanted` (a lockstep cell: the previous cycle's sequence): the most recent of the last two
  /// complete broadcasts that is not newer than it, so that a run does not depend on when frames
  /// are read; kNeverHeard when neither is. Without it: the latest.
  PeerStatus add_spheres(std::uint64_t now_ns, control::Inputs& in,
                         const std::uint8_t* wanted = nullptr) const noexcept;

  [[nodiscard]] bool has_set() const noexcept { return sets_[latest_].valid; }
  [[nodiscard]] std::uint8_t set_sequence() const noexcept { return sets_[latest_].sequence; }
  [[nodiscard]] int set_size() const noexcept { return sets_[latest_].size; }
  [[nodiscard]] const PeerCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] int robot() const noexcept { return robot_; }

 private:
  int robot_ = 0;
  PeerTiming timing_{};
  FragmentAssembly<proto::BroadcastSphere, kMaxBroadcastSpheres, proto::kSpheresPerFrame> assembly_{};
  // The last two complete ones.
  struct Set {
    bool valid = false;
    std::uint8_t sequence = 0;
    std::uint64_t ns = 0;  ///< when it was completed
    int size = 0;
    std::array<proto::BroadcastSphere, kMaxBroadcastSpheres> spheres{};
  };
  std::array<Set, 2> sets_{};
  unsigned latest_ = 0;
  [[nodiscard]] static PeerStatus status_of(const Set& set, std::uint64_t now_ns, const PeerTiming& timing) noexcept;
  PeerCounters counters_{};
};

/// A sphere as the broadcast and the obstacle list carry it: the radius rounded up and grown by
/// half a centre step's diagonal, so the quantised sphere still holds the true one.
[[nodiscard]] proto::BroadcastSphere broadcast_sphere_of(const control::Sphere& sphere) noexcept;

/// The frames of robot `robot`'s broadcast for control cycle `cycle` (sequence = cycle mod 256):
/// `n` spheres (1..kMaxBroadcastSpheres) in ceil(n / kSpheresPerFrame) fragments written to
/// `frames`. Radii are rounded up and grown by half a centre step's diagonal, so the quantised
/// sphere still holds the true one. Returns the number of frames, or 0 (nothing written) when n
/// is out of range or a value does not fit its signal.
int encode_broadcast(int robot, const control::WorldSphere* spheres, int n, std::uint64_t cycle,
                     std::array<proto::CanFrame, proto::kMaxSphereFragments>& frames) noexcept;

}  // namespace cfk::node
