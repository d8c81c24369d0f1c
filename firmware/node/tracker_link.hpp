#pragma once

#include <array>
#include <cstdint>

#include "control/types.hpp"
#include "node/fragment_assembly.hpp"
#include "node/link_status.hpp"
#include "node/track_filter.hpp"
#include "proto/frames.hpp"

/// The tracker's obstacle list (firmware/DESIGN.md §4, 0x2C0) as a controller hears it. A list comes in
/// fragments (kObstaclesPerFrame each) sharing a sequence; each carries the measurement time as a
/// SYNC counter and an offset from that SYNC, which the controller turns into its own clock with
/// the SYNCs it has seen (SyncClock), so latency is measured, not guessed. How far the list is
/// trusted goes by the measurement's age at the cycle:
///
///   fresh   (age <= stale_after): each obstacle where it was measured, extrapolated to the cycle by
///           its velocity and age, grown by `inflation` (the tracker's position uncertainty); an
///           obstacle with a track identity is its filtered estimate (node/track_filter.hpp);
///   stale   (older): static where last measured, grown by inflation + max_speed x age;
///   silent  (older than silent_after, or never heard): none — the caller brings its arms to a stop.
///
/// An empty list is a valid message ("nothing seen"); silence is not. A list longer than the
/// controller's capacity (kMaxObstacles) is refused whole (kOutOfLimits, counted): dropping some of
/// what the tracker sees would be a guess. No OS: times are the caller's clock (ns).

namespace cfk::node {

/// The cell's time base: the last SYNC a node saw (or sent) and when, and the period.
struct SyncClock {
  bool seen = false;
  std::uint8_t counter = 0;
  std::uint64_t ns = 0;
  std::uint64_t period_ns = 10'000'000;
  /// The time of SYNC `c` (within half the counter's range of the last one); false when it cannot
  /// be placed.
  [[nodiscard]] bool time_of(std::uint8_t c, std::uint64_t& out_ns) const noexcept;
};

struct TrackerTiming {
  std::uint64_t stale_after_ns = 150'000'000;   ///< 30 Hz with up to 80 ms of latency is fresh
  std::uint64_t silent_after_ns = 500'000'000;  ///< beyond: the arms are stopped
  double max_speed_mps = 2.0;                   ///< a bound on any obstacle (grows a stale one)
  /// Added to every radius: the tracker's position uncertainty (2 sigma of the simulated tracker's 5 mm noise).
  double inflation_m = 0.01;
  TrackNoise filter{};  ///< the track filter's noises (obstacles with a track identity)
};

using TrackerStatus = LinkStatus;

struct TrackerCounters {
  RejectCounts rejected{};             ///< frames, by decode status
  std::uint32_t fragments = 0;         ///< frames accepted (every frame is a fragment or a rejection)
  std::uint32_t lists = 0;             ///< complete lists accepted
  std::uint32_t empty_lists = 0;       ///< of which empty ("nothing seen")
  std::uint32_t incomplete_lists = 0;  ///< given up: a newer list began before every fragment came
  std::uint32_t too_long = 0;          ///< frames refused: their list has more obstacles than kMaxObstacles
  std::uint32_t unplaced = 0;          ///< lists refused: their SYNC unknown, or measured in the future
  std::uint32_t duplicate_tracks = 0;  ///< lists refused: two obstacles with one track identity
  [[nodiscard]] std::uint32_t total_rejected() const noexcept { return node::total_rejected(rejected); }
};

class TrackerLink {
 public:
  void configure(std::uint8_t max_sequence_delta, const TrackerTiming& timing) noexcept;

  /// Uses the frame when it is the tracker's; kWrongId when it is not.
  proto::DecodeStatus on_frame(const proto::CanFrame& frame, std::uint64_t now_ns, const SyncClock& clock) noexcept;

  [[nodiscard]] TrackerStatus status(std::uint64_t now_ns) const noexcept;
  /// Replaces `in.obstacles` with the latest list as the status says (see the file comment).
  TrackerStatus set_obstacles(std::uint64_t now_ns, control::Inputs& in) const noexcept;

  /// The latest list's measurement age at `now_ns` (0 when none).
  [[nodiscard]] std::uint64_t age_ns(std::uint64_t now_ns) const noexcept;
  [[nodiscard]] int list_size() const noexcept { return list_.size; }
  [[nodiscard]] const TrackerCounters& counters() const noexcept { return counters_; }

 private:
  TrackerTiming timing_{};
  FragmentAssembly<proto::TrackedSphere, kMaxObstacles, proto::kObstaclesPerFrame> assembly_{};
  std::uint8_t assembly_sync_ = 0;  ///< when the list being assembled was measured (its first fragment's)
  double assembly_offset_s_ = 0.0;
  struct List {
    bool valid = false;
    std::uint8_t sequence = 0;
    std::uint64_t measured_ns = 0;
    int size = 0;
    std::array<proto::TrackedSphere, kMaxObstacles> obstacles{};
  } list_{};
  TrackFilters filters_{};
  TrackerCounters counters_{};
};

/// The frames of one obstacle list: `n` obstacles (0..kMaxObstacleFragments x kObstaclesPerFrame)
/// measured `offset_s` after SYNC `sync_counter`, in max(1, ceil(n / kObstaclesPerFrame)) fragments,
/// with their track identities `tracks` (nullptr: none, kNoTrack each). Radii are rounded up and
/// grown by half a centre step's diagonal (the quantised sphere holds the measured one). Returns the
/// number of frames, or 0 (nothing written) when a value does not fit.
int encode_obstacle_list(const control::Obstacle* obstacles, int n, std::uint8_t sequence, std::uint8_t sync_counter,
                         double offset_s, std::array<proto::CanFrame, proto::kMaxObstacleFragments>& frames,
                         const std::uint8_t* tracks = nullptr) noexcept;

}  // namespace cfk::node
