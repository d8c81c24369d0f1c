#pragma once

#include <array>
#include <cstdint>

#include "hal/time.hpp"
#include "proto/frames.hpp"

/// One arm's drive as a CAN node (CiA 402-like): the state machine, the command watchdog, the
/// heartbeat and EMCY producer. Pure logic on frames and times; cfk-sim runs one per emulated arm,
/// and a real drive's firmware could run the same. Time is the node's own, in integer nanoseconds
/// (hal/time.hpp), advanced by the caller; commands take effect at SYNC, as CANopen synchronous
/// PDOs do.
///
///   disabled --NMT start--> ready --command(enable)--> enabled <--> hold (hold bit, or timeout)
///   enabled/hold --following error--> fault --fault reset (cause gone)--> ready
///   any --NMT pre-operational/stop--> disabled        any enabled --command(no enable)--> ready

namespace cfk::drive {

struct DriveConfig {
  int node = 1;
  std::uint64_t period_ns = 10'000'000;            ///< SYNC period the step check assumes
  std::uint64_t command_timeout_ns = 200'000'000;  ///< no valid command for this long: hold (Baxter: 0.2 s)
  std::uint64_t heartbeat_period_ns = 100'000'000;
  std::uint8_t max_sequence_delta = 3;  ///< commands may skip up to max_delta - 1 cycles
  double step_factor = 1.5;             ///< a setpoint may lie step_factor x v_max x period away
  double following_error_rad = 0.25;    ///< measured vs setpoint beyond this: fault
};

/// What the servo does during the coming period: move from q_from to q_to (linear) with the
/// velocity feed-forward, or hold q_to.
struct Setpoint {
  JointVector q_from = JointVector::Zero();
  JointVector q_to = JointVector::Zero();
  JointVector qd_ff_radps = JointVector::Zero();
  bool moving = false;
};

/// Why a decodable command was still not taken.
enum class CommandRefusal : std::uint8_t {
  kNotOperational,     ///< NMT state is not operational, or the drive is disabled
  kFaulted,            ///< the drive is in fault and the command is no fault reset
  kStepTooLarge,       ///< the setpoint is further than one period's travel from the current one
  kFaultPersists,      ///< fault reset while the cause is still there
  kResetWhileEnabled,  ///< fault reset combined with enable
};
inline constexpr int kNumCommandRefusals = 5;

struct DriveCounters {
  std::array<std::uint32_t, proto::kNumDecodeStatus> command_rejected{};  ///< by decode status
  std::array<std::uint32_t, kNumCommandRefusals> command_refused{};
  std::array<std::uint32_t, proto::kNumDecodeStatus> nmt_rejected{};
  std::array<std::uint32_t, proto::kNumDecodeStatus> sync_rejected{};
  std::uint32_t commands_accepted = 0;
  std::uint32_t commands_applied = 0;
  std::uint32_t commands_superseded = 0;  ///< accepted, but a newer one came before the SYNC
  std::uint32_t syncs = 0;
  std::uint32_t syncs_without_command = 0;  ///< while enabled
  std::uint32_t timeouts = 0;
  std::uint32_t faults = 0;
  std::uint32_t emcy_sent = 0;
  std::uint32_t frames_dropped = 0;  ///< outbox full
  std::uint32_t states_unsent = 0;   ///< a measured value the state frame cannot carry (NaN, beyond its range)
  [[nodiscard]] std::uint32_t rejected() const noexcept;  ///< every refused or undecodable frame
};

enum class FrameUse : std::uint8_t { kIgnored, kAccepted, kRejected };

class DriveNode {
 public:
  static constexpr int kOutboxCapacity = 6;

  void configure(const DriveConfig& config, const ArmModel& model) noexcept;
  /// Power-up at `q`: boot-up heartbeat, pre-operational, disabled, holding q.
  void boot(const JointVector& q, std::uint64_t now_ns) noexcept;

  /// One received frame. NMT, SYNC and this node's command are used; anything else is ignored.
  FrameUse on_frame(const proto::CanFrame& frame, std::uint64_t now_ns) noexcept;

  /// After a period of motion: the measured joints (rad, rad/s, Nm). Checks the following error,
  /// queues the state frame, and the heartbeat when it is due.
  void report(const JointVector& q, const JointVector& qd, const JointVector& effort, std::uint64_t now_ns) noexcept;
  /// Heartbeat and watchdog when no SYNC comes (the controller is gone): call every period.
  void idle(std::uint64_t now_ns) noexcept;

  // Seconds do not convert silently: a double would truncate to whole nanoseconds of nothing.
  void boot(const JointVector&, double) = delete;
  FrameUse on_frame(const proto::CanFrame&, double) = delete;
  void report(const JointVector&, const JointVector&, const JointVector&, double) = delete;
  void idle(double) = delete;

  /// Frames to send, oldest first; returns false when there is none.
  bool pop(proto::CanFrame& frame) noexcept;

  [[nodiscard]] const Setpoint& setpoint() const noexcept { return setpoint_; }
  [[nodiscard]] proto::DriveState state() const noexcept { return state_; }
  [[nodiscard]] proto::NmtState nmt() const noexcept { return nmt_; }
  [[nodiscard]] const DriveCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] std::uint8_t applied_sequence() const noexcept { return applied_; }

 private:
  void on_nmt(const proto::Nmt& n, std::uint64_t now_ns) noexcept;
  void on_sync(std::uint64_t now_ns) noexcept;
  FrameUse on_command(const proto::ArmCommand& c, std::uint64_t now_ns) noexcept;
  void hold_at(const JointVector& q) noexcept;
  void emcy(proto::EmcyCode code, std::uint8_t joints, std::uint32_t detail) noexcept;
  void heartbeat_if_due(std::uint64_t now_ns) noexcept;
  void push(const proto::CanFrame& f) noexcept;
  void check_watchdog(std::uint64_t now_ns) noexcept;

  DriveConfig config_{};
  proto::JointCounts limits_{};
  proto::JointCounts state_window_{};  ///< where a measured position may be sent a turn round
  JointVector velocity_limit_ = JointVector::Ones();
  JointVector lower_ = JointVector::Zero(), upper_ = JointVector::Zero();
  proto::DriveState state_ = proto::DriveState::kDisabled;
  proto::NmtState nmt_ = proto::NmtState::kBootUp;
  Setpoint setpoint_{};
  JointVector measured_ = JointVector::Zero();
  proto::SequenceRule sequence_{};
  bool has_pending_ = false;
  proto::ArmCommand pending_{};
  std::uint64_t last_valid_ns_ = 0;
  std::uint64_t next_heartbeat_ns_ = 0;
  std::uint8_t applied_ = 0;
  std::uint8_t tx_counter_ = 0;
  std::uint8_t fault_mask_ = 0;
  std::array<proto::CanFrame, kOutboxCapacity> outbox_{};
  int out_head_ = 0, out_count_ = 0;
  DriveCounters counters_{};
};

}  // namespace cfk::drive
