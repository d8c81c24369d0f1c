#pragma once

#include <array>
#include <cstdint>

#include "node/link_status.hpp"
#include "proto/frames.hpp"

/// The controller's side of one arm's drive: validates the drive's state frames, EMCY and
/// heartbeats, keeps the last valid state with its age, counts every rejected frame by reason,
/// and builds the commands. No OS: times are the caller's clock (ns).

namespace cfk::node {

struct LinkCounters {
  RejectCounts rejected{};  ///< state, EMCY, heartbeat frames by status
  std::uint32_t states = 0;
  std::uint32_t emcy = 0;
  std::uint32_t heartbeats = 0;
  [[nodiscard]] std::uint32_t total_rejected() const noexcept { return node::total_rejected(rejected); }
};

class ArmLink {
 public:
  /// `model`: the arm's limits (a measured position may lie `measured_slack_rad` beyond them).
  void configure(int node, const ArmModel& model, std::uint8_t max_sequence_delta,
                 double measured_slack_rad = proto::kMeasuredSlack_rad) noexcept;

  /// Uses the frame when it is this node's state, EMCY or heartbeat; kWrongId when it is not ours.
  proto::DecodeStatus on_frame(const proto::CanFrame& frame, std::uint64_t now_ns) noexcept;

  [[nodiscard]] bool has_state() const noexcept { return has_state_; }
  [[nodiscard]] const proto::ArmState& state() const noexcept { return state_; }
  [[nodiscard]] std::uint64_t state_time_ns() const noexcept { return state_ns_; }
  /// A valid state no older than `timeout_ns`.
  [[nodiscard]] bool fresh(std::uint64_t now_ns, std::uint64_t timeout_ns) const noexcept {
    return has_state_ && now_ns - state_ns_ <= timeout_ns;
  }
  [[nodiscard]] proto::NmtState heartbeat() const noexcept { return heartbeat_; }
  [[nodiscard]] bool has_heartbeat() const noexcept { return has_heartbeat_; }
  [[nodiscard]] const proto::Emcy& last_emcy() const noexcept { return emcy_; }
  [[nodiscard]] const LinkCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] int node() const noexcept { return node_; }

  /// The command for cycle `cycle` (sequence = cycle mod 256); fails on non-finite values.
  [[nodiscard]] proto::EncodeStatus command(const JointVector& q_rad, const JointVector& qd_radps, std::uint8_t control,
                                            std::uint64_t cycle, proto::CanFrame& frame) const noexcept;

 private:
  int node_ = 1;
  proto::JointCounts limits_{};
  proto::JointCounts command_window_{};  ///< where a command position may be sent a turn round
  proto::SequenceRule counter_{};
  proto::ArmState state_{};
  bool has_state_ = false;
  std::uint64_t state_ns_ = 0;
  proto::NmtState heartbeat_ = proto::NmtState::kBootUp;
  bool has_heartbeat_ = false;
  proto::Emcy emcy_{};
  LinkCounters counters_{};
};

}  // namespace cfk::node
