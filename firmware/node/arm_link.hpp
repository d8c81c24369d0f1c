#pragma once

#include <array>
#include <cstdint>

#include "node/link_status.hpp"
#include "proto/frames.hpp"

/// The controller's side of one arm's drive: validates the drive's state frames, EMCY and
/// heartbeats, keeps the last valid state with its age, counts every rejected frame by reason,
/// and builds the commands. No OS: times are the caller's clock (ns).

namespace cfk::node {

/// What a command may ask of a joint's velocity, as a share of its URDF limit: the drive's servo
/// needs headroom over the command to close its lag. Planned to the limit and sent so, a joint ran
/// at its limit behind the command and caught up all at once when the command braked
/// (hil.tracker_latency: 8.36 rad/s^2 measured where what was sent asked 7).
inline constexpr double kCommandVelocityShare = 0.95;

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

  /// Holds what is sent to what the planner plans, in the frame's counts: each command position
  /// within `step_rad` (per joint: the planned velocity's bound times the period, to the count
  /// below) of the last one, and within `change_counts` of continuing the last two commands' step
  /// (their second difference, what the drive is asked to accelerate: a count a period squared is
  /// 1 rad/s^2 at 100 Hz). 0 counts, the default: not held. See command().
  void hold_commands(std::int32_t change_counts, const JointVector& step_rad) noexcept;
  /// The second difference, in counts, that holds a planner's acceleration rounded up to the count
  /// at period `period_s`: the one excess of what is sent over what is planned is then the
  /// quantum's (the servo's lag, which a command from the measured joints carries, is held back).
  [[nodiscard]] static std::int32_t change_counts(double acceleration_radps2, double period_s) noexcept;

  /// The command for cycle `cycle` (sequence = cycle mod 256); fails on non-finite values. When the
  /// commands of the two cycles before were built here, each position is held as hold_commands()
  /// says, and within the joint's limits.
  [[nodiscard]] proto::EncodeStatus command(const JointVector& q_rad, const JointVector& qd_radps, std::uint8_t control,
                                            std::uint64_t cycle, proto::CanFrame& frame) noexcept;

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
  std::int32_t change_limit_ = 0;
  std::array<std::int32_t, kNumJoints> step_limit_{};           ///< counts
  std::array<std::array<std::int32_t, kNumJoints>, 2> sent_{};  ///< the last two commands built (counts), last first
  int sent_run_ = 0;                                            ///< of them, built in consecutive cycles up to the last
  std::uint64_t sent_cycle_ = 0;                                ///< the last one's cycle
};

}  // namespace cfk::node
