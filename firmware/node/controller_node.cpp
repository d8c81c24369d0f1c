#include "node/controller_node.hpp"

namespace cfk::node {
namespace {

/// The peer's last complete broadcast is of `cycle` or later: a peer may already be one cycle
/// ahead when this controller reads its queue late (modulo 256, within half the range).
bool broadcast_at_or_after(const node::PeerLink& p, std::uint64_t cycle) {
  return p.has_set() && static_cast<std::uint8_t>(p.set_sequence() - proto::sequence_of(cycle)) < 128U;
}

}  // namespace

control::SetupStatus ControllerNode::configure(const control::Setup& setup, const NodeConfig& config) noexcept {
  if (config.robot < -1 || config.robot >= setup.num_robots) return control::SetupStatus::kBadRobotCount;
  config_ = config;
  control::Setup s = setup;
  s.planned_robots = config.robot < 0 ? std::uint8_t{0xFF} : static_cast<std::uint8_t>(1U << config.robot);
  const control::SetupStatus st = controller_.configure(s);
  if (st != control::SetupStatus::kOk) return st;
  for (int a = 0; a < controller_.num_arms(); ++a) {
    links_[static_cast<unsigned>(a)].configure(proto::node_of_arm(a), controller_.arm_model(a),
                                               config.max_sequence_delta);
    link_use_[static_cast<unsigned>(a)] = commands_arm(a) ? LinkUse::kStale : LinkUse::kNotOurs;
  }
  peers_.clear();
  if (config.robot >= 0) {
    for (int r = 0; r < setup.num_robots; ++r) {
      // In place (a PeerLink is large for a stack); kMaxPeers is every other robot, so all fit.
      if (r == config.robot || !peers_.resize(peers_.size() + 1)) continue;
      Peer& p = peers_.back();
      p.link.configure(r, config.max_sequence_delta, config.peers);
      p.status = node::PeerStatus::kNeverHeard;
      p.awaited = true;
      p.sets_seen = 0;
    }
  }
  counters_ = NodeCounters{};
  return control::SetupStatus::kOk;
}

void ControllerNode::note_sync(std::uint8_t counter) noexcept {
  sync_seen_ = true;
  sync_counter_ = counter;
  for (int a = 0; a < controller_.num_arms(); ++a) {
    counter_at_sync_[static_cast<unsigned>(a)] = links_[static_cast<unsigned>(a)].state().counter;
  }
}

bool ControllerNode::on_frame(const hal::CanFrame& frame, std::uint64_t now_ns) noexcept {
  ++counters_.frames_in;
  bool used = false;
  if ((frame.id & 0x7FFU) == proto::kSyncId && (frame.flags & hal::kFrameError) == 0U) {
    std::uint8_t counter = 0;
    if (proto::decode_sync(frame, counter) == proto::DecodeStatus::kOk) {
      note_sync(counter);
      ++counters_.syncs_seen;
    } else {
      ++counters_.sync_rejected;
    }
    return true;
  }
  for (int a = 0; a < controller_.num_arms(); ++a) {
    if (commands_arm(a))
      used = links_[static_cast<unsigned>(a)].on_frame(frame, now_ns) != proto::DecodeStatus::kWrongId || used;
  }
  for (Peer& p : peers_) {
    used = p.link.on_frame(frame, now_ns) != proto::DecodeStatus::kWrongId || used;
    if (!p.awaited && p.link.counters().sets != p.sets_seen) p.awaited = true;  // heard again
  }
  counters_.other_frames += used ? 0U : 1U;
  return used;
}

bool ControllerNode::drives_ready() const noexcept {
  for (int a = 0; a < controller_.num_arms(); ++a) {
    const node::ArmLink& l = links_[static_cast<unsigned>(a)];
    if (commands_arm(a) && !(l.has_state() && l.state().drive == proto::DriveState::kReady)) return false;
  }
  return true;
}

int ControllerNode::send_nmt(proto::NmtCommand command, hal::CanBus& bus) noexcept {
  int sent = 0;
  hal::CanFrame f;
  if (config_.robot < 0) {
    proto::encode_nmt(proto::Nmt{command, 0}, f);
    return bus.send(f) == hal::BusStatus::kOk ? 1 : 0;
  }
  for (int a = 0; a < controller_.num_arms(); ++a) {
    if (!commands_arm(a)) continue;
    proto::encode_nmt(proto::Nmt{command, static_cast<std::uint8_t>(proto::node_of_arm(a))}, f);
    sent += bus.send(f) == hal::BusStatus::kOk ? 1 : 0;
  }
  return sent;
}

void ControllerNode::cycle(std::uint64_t cycle, std::uint64_t now_ns, control::Inputs& inputs,
                           control::Outputs& outputs, hal::CanBus& bus) noexcept {
  const int arms = controller_.num_arms();
  for (int a = 0; a < arms; ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (!commands_arm(a)) {
      link_use_[ua] = LinkUse::kNotOurs;
      inputs.arms[ua].has_target = false;
      continue;
    }
    control::ArmInput& in = inputs.arms[ua];
    const node::ArmLink& l = links_[ua];
    const proto::DriveState drive = l.state().drive;
    link_use_[ua] = !l.fresh(now_ns, config_.state_fresh_ns)                                      ? LinkUse::kStale
                    : drive == proto::DriveState::kFault || drive == proto::DriveState::kDisabled ? LinkUse::kNotEnabled
                                                                                                  : LinkUse::kUsable;
    in.q_rad = l.state().position_rad;
    in.qd_radps = l.state().velocity_radps;
    if (link_use_[ua] != LinkUse::kUsable) in.has_target = false;
  }
  inputs.peer_spheres.clear();
  bool peer_silent = false;
  for (Peer& p : peers_) {
    // Lockstep: the broadcasts of the previous cycle (none before the first: the arms wait a cycle).
    const std::uint8_t previous = proto::sequence_of(cycle - 1);
    p.status = config_.lockstep && cycle == 0
                   ? node::PeerStatus::kNeverHeard
                   : p.link.add_spheres(now_ns, inputs, config_.lockstep ? &previous : nullptr);
    counters_.stale_peer_cycles += p.status == node::PeerStatus::kStale ? 1U : 0U;
    peer_silent = peer_silent || p.status == node::PeerStatus::kSilent || p.status == node::PeerStatus::kNeverHeard;
  }
  if (peer_silent) {
    // Nobody knows where that robot is: slow to a stop rather than guess.
    for (int a = 0; a < arms; ++a) inputs.arms[static_cast<unsigned>(a)].has_target = false;
    ++counters_.peer_stop_cycles;
  }

  controller_.step(inputs, outputs);

  for (int a = 0; a < arms; ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (!commands_arm(a)) continue;
    const control::ArmOutput& out = outputs.arms[ua];
    const node::ArmLink& l = links_[ua];
    ++counters_.arm_status[static_cast<unsigned>(out.status)];
    if (link_use_[ua] == LinkUse::kStale) {
      ++counters_.stale_cycles;
      continue;
    }
    if (link_use_[ua] == LinkUse::kNotEnabled) {
      ++counters_.fault_cycles;
      continue;
    }
    hal::CanFrame f;
    if (l.command(out.q_cmd_rad, out.qd_cmd_radps, proto::kControlEnable, cycle, f) != proto::EncodeStatus::kOk) {
      ++counters_.encode_failures;  // never sent: a non-finite or unrepresentable setpoint
      continue;
    }
    const hal::BusStatus s = bus.send(f);
    counters_.no_buffer += s == hal::BusStatus::kNoBuffer ? 1U : 0U;
    counters_.commands_sent += s == hal::BusStatus::kOk ? 1U : 0U;
  }

  if (config_.robot < 0) return;
  const int n = controller_.planned_spheres(broadcast_.data(), kMaxBroadcastSpheres);
  std::array<hal::CanFrame, proto::kMaxSphereFragments> frames;
  const int count = node::encode_broadcast(config_.robot, broadcast_.data(), n, cycle, frames);
  if (count == 0) {
    ++counters_.broadcast_failures;  // the peers will see this robot fall silent and stop
    return;
  }
  for (int i = 0; i < count; ++i) {
    const hal::BusStatus s = bus.send(frames[static_cast<unsigned>(i)]);
    counters_.no_buffer += s == hal::BusStatus::kNoBuffer ? 1U : 0U;
    counters_.broadcast_frames += s == hal::BusStatus::kOk ? 1U : 0U;
  }
}

hal::BusStatus ControllerNode::send_sync(std::uint64_t cycle, hal::CanBus& bus) noexcept {
  hal::CanFrame sync;
  proto::encode_sync(proto::sync_counter_of(cycle), sync);
  const hal::BusStatus s = bus.send(sync);
  counters_.no_buffer += s == hal::BusStatus::kNoBuffer ? 1U : 0U;
  if (s == hal::BusStatus::kOk) note_sync(proto::sync_counter_of(cycle));
  return s;
}

bool ControllerNode::states_arrived(std::uint64_t cycle) const noexcept {
  // The SYNC of this cycle or a later one: a controller that fell behind (the producer stopped
  // waiting for it) catches up instead of waiting for a SYNC that has gone by.
  if (!sync_seen_) return false;
  const int ahead =
      (static_cast<int>(sync_counter_) - static_cast<int>(proto::sync_counter_of(cycle)) + proto::kSyncCounterMax) %
      proto::kSyncCounterMax;
  if (ahead >= proto::kSyncCounterMax / 2) return false;
  for (int a = 0; a < controller_.num_arms(); ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (commands_arm(a) && links_[ua].state().counter == counter_at_sync_[ua]) return false;
  }
  return true;
}

bool ControllerNode::awaiting_peers(std::uint64_t cycle) const noexcept {
  for (const Peer& p : peers_) {
    if (p.awaited && !broadcast_at_or_after(p.link, cycle)) return true;
  }
  return false;
}

void ControllerNode::give_up_on_peers(std::uint64_t cycle) noexcept {
  for (Peer& p : peers_) {
    if (p.awaited && !broadcast_at_or_after(p.link, cycle)) {
      p.awaited = false;
      p.sets_seen = p.link.counters().sets;
    }
  }
}

}  // namespace cfk::node
