#include "node/arm_link.hpp"

#include <cmath>

namespace cfk::node {

using namespace proto;  // NOLINT(google-build-using-namespace): the codec this link speaks

void ArmLink::configure(int node, const ArmModel& model, std::uint8_t max_sequence_delta,
                        double measured_slack_rad) noexcept {
  node_ = node;
  // Measured velocities may overshoot the limit a little while the servo settles.
  limits_ = joint_counts(model, measured_slack_rad, 1.5);
  command_window_ = joint_counts(model, 0.0, 1.0);  // a command lies within the limits
  counter_ = SequenceRule{false, 0, max_sequence_delta};
  has_state_ = false;
  has_heartbeat_ = false;
  counters_ = LinkCounters{};
  sent_run_ = 0;
}

void ArmLink::hold_commands(std::int32_t change_counts, const JointVector& step_rad) noexcept {
  change_limit_ = change_counts > 0 ? change_counts : 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double counts = std::floor(step_rad(j) / kPositionLsb_rad + 1e-9);
    step_limit_[static_cast<unsigned>(j)] =
        counts >= 1.0 && counts < kPositionTurnCounts ? static_cast<std::int32_t>(counts) : kPositionTurnCounts;
  }
}

std::int32_t ArmLink::change_counts(double acceleration_radps2, double period_s) noexcept {
  const double counts = acceleration_radps2 * period_s * period_s / kPositionLsb_rad;
  if (!(counts > 0.0) || counts > 1e6) return 0;  // no limit, or none that a count could hold
  const double up = std::ceil(counts - 1e-9);
  return static_cast<std::int32_t>(up < 1.0 ? 1.0 : up);
}

DecodeStatus ArmLink::on_frame(const CanFrame& frame, std::uint64_t now_ns) noexcept {
  if ((frame.flags & hal::kFrameError) != 0U) return DecodeStatus::kWrongId;
  const auto node = static_cast<std::uint32_t>(node_);
  const std::uint32_t id = hal::standard_id(frame);  // extended/RTR frames on our ids are rejected, and counted
  DecodeStatus s = DecodeStatus::kWrongId;
  if (id == kStateBase + node) {
    ArmState st;
    s = decode_state(frame, node_, limits_, counter_, st);
    if (s == DecodeStatus::kOk) {
      state_ = st;
      has_state_ = true;
      state_ns_ = now_ns;
      counter_.has_last = true;
      counter_.last = st.counter;
      ++counters_.states;
    }
  } else if (id == kEmcyBase + node) {
    Emcy e;
    s = decode_emcy(frame, node_, e);
    if (s == DecodeStatus::kOk) {
      emcy_ = e;
      ++counters_.emcy;
    }
  } else if (id == kHeartbeatBase + node) {
    NmtState h = NmtState::kBootUp;
    s = decode_heartbeat(frame, node_, h);
    if (s == DecodeStatus::kOk) {
      heartbeat_ = h;
      has_heartbeat_ = true;
      ++counters_.heartbeats;
      if (h == NmtState::kBootUp) counter_.has_last = false;  // a rebooted node counts from anew
    }
  } else {
    return DecodeStatus::kWrongId;
  }
  if (s != DecodeStatus::kOk) ++counters_.rejected[static_cast<unsigned>(s)];
  return s;
}

EncodeStatus ArmLink::command(const JointVector& q_rad, const JointVector& qd_radps, std::uint8_t control,
                              std::uint64_t cycle, CanFrame& frame) noexcept {
  if (!q_rad.allFinite()) return EncodeStatus::kNonFinite;
  // A command is the measured joints plus the planned step: where the servo's lag changes, the
  // state is a little old and the count rounds, what is sent ran 1-2 counts a period squared over
  // the plan's acceleration (hil.tracker_latency in CI: 9.27 rad/s^2 measured against the drive's
  // 8) and up to the joint's velocity limit where the plan kept below it. Each position is held to
  // the plan's bounds on what was sent.
  const bool held = change_limit_ > 0 && sent_run_ >= 2 && cycle == sent_cycle_ + 1;
  std::array<std::int32_t, kNumJoints> counts{};
  ArmCommand c;
  for (int j = 0; j < kNumJoints; ++j) {
    const auto uj = static_cast<unsigned>(j);
    double n = std::nearbyint(q_rad(j) / kPositionLsb_rad);
    if (!(std::fabs(n) < kPositionTurnCounts)) return EncodeStatus::kOutOfRange;  // no joint turns so far
    if (held) {
      const double last = sent_[0][uj], ahead = 2.0 * last - sent_[1][uj], step = step_limit_[uj];
      n = std::fmin(std::fmax(n, ahead - change_limit_), ahead + change_limit_);
      n = std::fmin(std::fmax(n, last - step), last + step);
      n = std::fmin(std::fmax(n, static_cast<double>(command_window_.position_lo[uj])),
                    static_cast<double>(command_window_.position_hi[uj]));
    }
    counts[uj] = static_cast<std::int32_t>(n);
    c.position_rad(j) = n * kPositionLsb_rad;
  }
  c.velocity_radps = qd_radps;
  c.control = control;
  c.sequence = sequence_of(cycle);
  const EncodeStatus s = encode_command(node_, c, command_window_, frame);
  if (s != EncodeStatus::kOk) return s;
  sent_run_ = sent_run_ > 0 && cycle == sent_cycle_ + 1 ? 2 : 1;
  sent_[1] = sent_[0];
  sent_[0] = counts;
  sent_cycle_ = cycle;
  return EncodeStatus::kOk;
}

}  // namespace cfk::node
