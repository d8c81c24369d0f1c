#pragma once

#include <array>
#include <cstdint>

#include "control/types.hpp"
#include "node/link_status.hpp"
#include "proto/frames.hpp"

/// An arm's target stream (firmware/DESIGN.md §4, 0x300 + n) as its controller hears it: the latest valid
/// target, until it expires. A target frame is a stream element (validity 0: it expires after
/// stale_after, 0.2 s by default, unless the next one comes) or a standing order (validity v: it
/// expires after min(v, max_validity), e.g. one typed by a person with cfk-send). Hold is a target
/// too: the arm holds where it is (and the cfk planner still yields). An expired target means hold.
///
/// Once nothing is live the sequence rule starts afresh (another source, or the old one restarted);
/// while a target is live a frame must follow the last accepted sequence as commands do. Every
/// frame on the node's id that is not used is counted by reason. No OS: times are the caller's
/// clock (ns).

namespace cfk::node {

struct TargetTiming {
  std::uint64_t stale_after_ns = 200'000'000;       ///< a stream element is followed this long
  std::uint64_t max_validity_ns = 600'000'000'000;  ///< a standing order at most this long
};

enum class TargetState : std::uint8_t {
  kNone,  ///< never received, or expired: the arm holds
  kLive,  ///< a pose to follow
  kHold,  ///< the source asked to hold
};
[[nodiscard]] const char* to_string(TargetState s) noexcept;

struct TargetCounters {
  RejectCounts rejected{};  ///< by decode status
  std::uint32_t accepted = 0;
  std::uint32_t expired = 0;  ///< live targets or holds that expired before another came
  [[nodiscard]] std::uint32_t total_rejected() const noexcept { return node::total_rejected(rejected); }
};

class TargetLink {
 public:
  void configure(int node, std::uint8_t max_sequence_delta, const TargetTiming& timing) noexcept;

  /// Uses the frame when it is this node's target; kWrongId when it is not.
  proto::DecodeStatus on_frame(const proto::CanFrame& frame, std::uint64_t now_ns) noexcept;

  [[nodiscard]] TargetState state(std::uint64_t now_ns) const noexcept;
  /// The arm's target as the state says: has_target and the pose when live, no target otherwise.
  /// Counts an expiry once.
  TargetState apply(std::uint64_t now_ns, control::ArmInput& in) noexcept;

  [[nodiscard]] bool ever_accepted() const noexcept { return received_; }
  /// The target (or hold) is live at `now_ns` and a stream element (validity 0), not a standing order.
  [[nodiscard]] bool streaming(std::uint64_t now_ns) const noexcept {
    return state(now_ns) != TargetState::kNone && !(target_.valid_for_s > 0.0);
  }
  [[nodiscard]] std::uint8_t last_sequence() const noexcept { return target_.sequence; }
  [[nodiscard]] const TargetCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] int node() const noexcept { return node_; }

 private:
  int node_ = 0;
  TargetTiming timing_{};
  proto::SequenceRule sequence_{};
  bool received_ = false;
  bool expiry_counted_ = true;
  proto::TargetFrame target_{};
  std::uint64_t expires_ns_ = 0;
  TargetCounters counters_{};
};

/// The target frame of a tool target (a stream element: validity 0).
[[nodiscard]] proto::TargetFrame target_frame_of(const ik::Target& target, std::uint8_t sequence) noexcept;

}  // namespace cfk::node
