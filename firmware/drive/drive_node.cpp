#include "drive/drive_node.hpp"

#include <cmath>

namespace cfk::drive {

using namespace proto;  // NOLINT(google-build-using-namespace): the codec this node speaks

std::uint32_t DriveCounters::rejected() const noexcept {
  std::uint32_t n = 0;
  for (int i = 1; i < kNumDecodeStatus; ++i) {  // every status but kOk
    n += command_rejected[static_cast<unsigned>(i)] + nmt_rejected[static_cast<unsigned>(i)] +
         sync_rejected[static_cast<unsigned>(i)];
  }
  for (std::uint32_t r : command_refused) n += r;
  return n;
}

void DriveNode::configure(const DriveConfig& config, const ArmModel& model) noexcept {
  config_ = config;
  limits_ = joint_counts(model, 0.0, 1.0);
  state_window_ = joint_counts(model, kMeasuredSlack_rad, 1.0);
  velocity_limit_ = model.velocity_limit_radps;
  lower_ = model.lower_rad;
  upper_ = model.upper_rad;
  sequence_ = SequenceRule{false, 0, config.max_sequence_delta};
  counters_ = DriveCounters{};
}

void DriveNode::boot(const JointVector& q, std::uint64_t now_ns) noexcept {
  state_ = DriveState::kDisabled;
  measured_ = q;
  hold_at(q);
  sequence_.has_last = false;
  has_pending_ = false;
  fault_mask_ = 0;
  nmt_ = NmtState::kBootUp;
  CanFrame f;
  encode_heartbeat(config_.node, NmtState::kBootUp, f);
  push(f);
  nmt_ = NmtState::kPreOperational;
  next_heartbeat_ns_ = now_ns + config_.heartbeat_period_ns;
}

FrameUse DriveNode::on_frame(const CanFrame& frame, std::uint64_t now_ns) noexcept {
  // Identifiers compare on their 11 bits: an extended or RTR frame on one of ours is rejected
  // (wrong format) and counted, not silently dropped.
  const std::uint32_t id = hal::standard_id(frame);
  if ((frame.flags & hal::kFrameError) != 0U) return FrameUse::kIgnored;
  if (id == kNmtId) {
    Nmt n;
    const DecodeStatus s = decode_nmt(frame, n);
    if (s != DecodeStatus::kOk) {
      ++counters_.nmt_rejected[static_cast<unsigned>(s)];
      return FrameUse::kRejected;
    }
    if (n.node != 0 && n.node != config_.node) return FrameUse::kIgnored;
    on_nmt(n, now_ns);
    return FrameUse::kAccepted;
  }
  if (id == kSyncId) {
    std::uint8_t counter = 0;
    const DecodeStatus s = decode_sync(frame, counter);
    if (s != DecodeStatus::kOk) {
      ++counters_.sync_rejected[static_cast<unsigned>(s)];
      return FrameUse::kRejected;
    }
    on_sync(now_ns);
    return FrameUse::kAccepted;
  }
  if (id == kCommandBase + static_cast<std::uint32_t>(config_.node)) {
    ArmCommand c;
    const DecodeStatus s = decode_command(frame, config_.node, limits_, sequence_, c);
    if (s != DecodeStatus::kOk) {
      ++counters_.command_rejected[static_cast<unsigned>(s)];
      return FrameUse::kRejected;
    }
    return on_command(c, now_ns);
  }
  return FrameUse::kIgnored;
}

void DriveNode::on_nmt(const Nmt& n, std::uint64_t now_ns) noexcept {
  switch (n.command) {
    case NmtCommand::kStart:
      nmt_ = NmtState::kOperational;
      if (state_ == DriveState::kDisabled) {
        state_ = DriveState::kReady;
        hold_at(measured_);
      }
      break;
    case NmtCommand::kStop:
    case NmtCommand::kPreOperational:
      nmt_ = n.command == NmtCommand::kStop ? NmtState::kStopped : NmtState::kPreOperational;
      if (state_ != DriveState::kFault) state_ = DriveState::kDisabled;
      hold_at(measured_);
      has_pending_ = false;
      break;
    case NmtCommand::kResetNode:
    case NmtCommand::kResetComm:
      boot(measured_, now_ns);
      return;
  }
  // A state change is announced at once, as CANopen nodes do.
  CanFrame f;
  encode_heartbeat(config_.node, nmt_, f);
  push(f);
  next_heartbeat_ns_ = now_ns + config_.heartbeat_period_ns;
}

FrameUse DriveNode::on_command(const ArmCommand& c, std::uint64_t now_ns) noexcept {
  auto refuse = [this](CommandRefusal r) {
    ++counters_.command_refused[static_cast<unsigned>(r)];
    return FrameUse::kRejected;
  };
  if (nmt_ != NmtState::kOperational || state_ == DriveState::kDisabled) return refuse(CommandRefusal::kNotOperational);
  const bool enable = (c.control & kControlEnable) != 0U;
  const bool reset = (c.control & kControlFaultReset) != 0U;
  if (reset && enable) return refuse(CommandRefusal::kResetWhileEnabled);
  if (state_ == DriveState::kFault) {
    if (!reset) return refuse(CommandRefusal::kFaulted);
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::fabs(measured_(j) - setpoint_.q_to(j)) > config_.following_error_rad) {
        return refuse(CommandRefusal::kFaultPersists);
      }
    }
    state_ = DriveState::kReady;
    fault_mask_ = 0;
    hold_at(measured_);
    emcy(EmcyCode::kNoError, 0, 0);
  } else if (enable) {
    // The setpoint must be reachable within a period from where the drive is commanded now.
    for (int j = 0; j < kNumJoints; ++j) {
      const double reach =
          config_.step_factor * velocity_limit_(j) * hal::seconds_of(config_.period_ns) + kPositionLsb_rad;
      if (std::fabs(c.position_rad(j) - setpoint_.q_to(j)) > reach) {
        emcy(EmcyCode::kStepTooLarge, static_cast<std::uint8_t>(1U << static_cast<unsigned>(j)), c.sequence);
        return refuse(CommandRefusal::kStepTooLarge);
      }
    }
  }
  sequence_.has_last = true;
  sequence_.last = c.sequence;
  last_valid_ns_ = now_ns;  // only a valid command feeds the watchdog
  ++counters_.commands_accepted;
  if (has_pending_) ++counters_.commands_superseded;
  pending_ = c;
  has_pending_ = true;
  return FrameUse::kAccepted;
}

void DriveNode::on_sync(std::uint64_t now_ns) noexcept {
  ++counters_.syncs;
  setpoint_.q_from = setpoint_.q_to;
  setpoint_.moving = false;
  setpoint_.qd_ff_radps.setZero();
  if (nmt_ == NmtState::kOperational && has_pending_) {
    const ArmCommand& c = pending_;
    const bool enable = (c.control & kControlEnable) != 0U, hold = (c.control & kControlHold) != 0U;
    if (!enable) {
      if (state_ == DriveState::kEnabled || state_ == DriveState::kHold) state_ = DriveState::kReady;
    } else if (state_ == DriveState::kReady || state_ == DriveState::kEnabled || state_ == DriveState::kHold) {
      state_ = hold ? DriveState::kHold : DriveState::kEnabled;
      if (!hold) {
        setpoint_.q_to = c.position_rad.cwiseMax(lower_).cwiseMin(upper_);
        setpoint_.qd_ff_radps = c.velocity_radps;
        setpoint_.moving = true;
      }
      applied_ = c.sequence;
      ++counters_.commands_applied;
    }
    has_pending_ = false;
  } else if (state_ == DriveState::kEnabled) {
    ++counters_.syncs_without_command;
  }
  check_watchdog(now_ns);
}

void DriveNode::check_watchdog(std::uint64_t now_ns) noexcept {
  if (state_ == DriveState::kEnabled && now_ns >= last_valid_ns_ &&
      now_ns - last_valid_ns_ >= config_.command_timeout_ns) {
    // Hold the last setpoint: the arm has been moving toward it, so nothing jumps.
    state_ = DriveState::kHold;
    hold_at(setpoint_.q_to);
    // The command stream was lost: its sequence restarts with the next valid command (which must
    // still lie within one period's travel of the held position).
    sequence_.has_last = false;
    ++counters_.timeouts;
    emcy(EmcyCode::kCommandTimeout, 0, static_cast<std::uint32_t>((now_ns - last_valid_ns_) / 1'000'000U));
  }
}

void DriveNode::report(const JointVector& q, const JointVector& qd, const JointVector& effort,
                       std::uint64_t now_ns) noexcept {
  measured_ = q;
  if (state_ == DriveState::kEnabled || state_ == DriveState::kHold || state_ == DriveState::kReady) {
    std::uint8_t mask = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      if (std::fabs(q(j) - setpoint_.q_to(j)) > config_.following_error_rad)
        mask = static_cast<std::uint8_t>(mask | (1U << static_cast<unsigned>(j)));
    }
    if (mask != 0U) {
      state_ = DriveState::kFault;
      fault_mask_ = mask;
      hold_at(q);
      ++counters_.faults;
      emcy(EmcyCode::kFollowingError, mask, 0);
    }
  }
  ArmState s;
  s.position_rad = q;
  s.velocity_radps = qd;
  s.effort_nm = effort;
  s.drive = state_;
  s.fault_mask = fault_mask_;
  s.applied = applied_;
  s.counter = ++tx_counter_;
  CanFrame f;
  if (encode_state(config_.node, s, state_window_, f) == EncodeStatus::kOk) {
    push(f);
  } else {
    ++counters_.states_unsent;  // the controller sees the state go stale, and the count says why
  }
  heartbeat_if_due(now_ns);
}

void DriveNode::idle(std::uint64_t now_ns) noexcept {
  // A period without SYNC: the last setpoint has been reached; hold it.
  setpoint_.q_from = setpoint_.q_to;
  setpoint_.moving = false;
  setpoint_.qd_ff_radps.setZero();
  check_watchdog(now_ns);
  heartbeat_if_due(now_ns);
}

void DriveNode::hold_at(const JointVector& q) noexcept {
  setpoint_.q_from = q;
  setpoint_.q_to = q;
  setpoint_.qd_ff_radps.setZero();
  setpoint_.moving = false;
}

void DriveNode::emcy(EmcyCode code, std::uint8_t joints, std::uint32_t detail) noexcept {
  CanFrame f;
  const std::uint8_t error_register = code == EmcyCode::kNoError ? 0 : 0x01;  // generic error
  encode_emcy(config_.node, Emcy{code, error_register, joints, detail}, f);
  push(f);
  ++counters_.emcy_sent;
}

void DriveNode::heartbeat_if_due(std::uint64_t now_ns) noexcept {
  if (now_ns < next_heartbeat_ns_) return;
  CanFrame f;
  encode_heartbeat(config_.node, nmt_, f);
  push(f);
  next_heartbeat_ns_ += config_.heartbeat_period_ns;
  if (next_heartbeat_ns_ < now_ns) next_heartbeat_ns_ = now_ns + config_.heartbeat_period_ns;
}

void DriveNode::push(const CanFrame& f) noexcept {
  if (out_count_ == kOutboxCapacity) {
    ++counters_.frames_dropped;
    return;
  }
  outbox_[static_cast<unsigned>((out_head_ + out_count_) % kOutboxCapacity)] = f;
  ++out_count_;
}

bool DriveNode::pop(CanFrame& frame) noexcept {
  if (out_count_ == 0) return false;
  frame = outbox_[static_cast<unsigned>(out_head_)];
  out_head_ = (out_head_ + 1) % kOutboxCapacity;
  --out_count_;
  return true;
}

}  // namespace cfk::drive
