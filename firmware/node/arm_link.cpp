#include "node/arm_link.hpp"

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
                              std::uint64_t cycle, CanFrame& frame) const noexcept {
  ArmCommand c;
  c.position_rad = q_rad;
  c.velocity_radps = qd_radps;
  c.control = control;
  c.sequence = sequence_of(cycle);
  return encode_command(node_, c, command_window_, frame);
}

}  // namespace cfk::node
