#include "node/target_link.hpp"

#include "hal/time.hpp"

namespace cfk::node {

using namespace proto;  // NOLINT(google-build-using-namespace): the codec this link speaks

const char* to_string(TargetState s) noexcept {
  switch (s) {
    case TargetState::kNone:
      return "none";
    case TargetState::kLive:
      return "live";
    case TargetState::kHold:
      return "hold";
  }
  return "?";
}

void TargetLink::configure(int node, std::uint8_t max_sequence_delta, const TargetTiming& timing) noexcept {
  node_ = node;
  timing_ = timing;
  sequence_ = SequenceRule{false, 0, max_sequence_delta};
  received_ = false;
  expiry_counted_ = true;
  target_ = TargetFrame{};
  expires_ns_ = 0;
  counters_ = TargetCounters{};
}

DecodeStatus TargetLink::on_frame(const CanFrame& frame, std::uint64_t now_ns) noexcept {
  if ((frame.flags & hal::kFrameError) != 0U ||
      hal::standard_id(frame) != kTargetBase + static_cast<std::uint32_t>(node_))
    return DecodeStatus::kWrongId;
  if (state(now_ns) == TargetState::kNone) sequence_.has_last = false;  // nothing live: any source may begin
  TargetFrame t;
  const DecodeStatus st = decode_target(frame, node_, sequence_, t);
  if (st != DecodeStatus::kOk) {
    ++counters_.rejected[static_cast<unsigned>(st)];
    return st;
  }
  ++counters_.accepted;
  sequence_.has_last = true;
  sequence_.last = t.sequence;
  target_ = t;
  received_ = true;
  expiry_counted_ = false;
  const std::uint64_t validity_ns = hal::ns_of(t.valid_for_s);
  expires_ns_ =
      now_ns + (t.valid_for_s > 0.0 ? (validity_ns < timing_.max_validity_ns ? validity_ns : timing_.max_validity_ns)
                                    : timing_.stale_after_ns);
  return DecodeStatus::kOk;
}

TargetState TargetLink::state(std::uint64_t now_ns) const noexcept {
  if (!received_ || now_ns >= expires_ns_) return TargetState::kNone;
  return target_.hold ? TargetState::kHold : TargetState::kLive;
}

TargetState TargetLink::apply(std::uint64_t now_ns, control::ArmInput& in) noexcept {
  const TargetState s = state(now_ns);
  if (s == TargetState::kNone && !expiry_counted_) {
    ++counters_.expired;
    expiry_counted_ = true;
  }
  in.has_target = s == TargetState::kLive;
  if (in.has_target) {
    in.target.position_m = Eigen::Vector3d(target_.position_m[0], target_.position_m[1], target_.position_m[2]);
    in.target.orientation =
        Eigen::Quaterniond(target_.quaternion[0], target_.quaternion[1], target_.quaternion[2], target_.quaternion[3]);
  }
  return s;
}

TargetFrame target_frame_of(const ik::Target& target, std::uint8_t sequence) noexcept {
  TargetFrame t;
  t.position_m = {target.position_m.x(), target.position_m.y(), target.position_m.z()};
  t.quaternion = {target.orientation.w(), target.orientation.x(), target.orientation.y(), target.orientation.z()};
  t.sequence = sequence;
  return t;
}

}  // namespace cfk::node
