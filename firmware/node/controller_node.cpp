#include "node/controller_node.hpp"

#include <cmath>

#include "hal/time.hpp"
#include "kinematics/kinematics.hpp"

namespace cfk::node {
namespace {

/// The peer's last complete broadcast is of `cycle` or later: a peer may already be one cycle
/// ahead when this controller reads its queue late (modulo 256, within half the range).
bool broadcast_at_or_after(const node::PeerLink& p, std::uint64_t cycle) {
  return p.has_set() && static_cast<std::uint8_t>(p.set_sequence() - proto::sequence_of(cycle)) < 128U;
}

static_assert(proto::kStatusPlannerValues == control::kNumArmStatus, "the status frame's planner byte");
static_assert(proto::kStatusFaultValues == control::kNumInputFault, "the status frame's fault byte");

}  // namespace

control::SetupStatus ControllerNode::configure(const control::Setup& setup, const NodeConfig& config) noexcept {
  if (config.robot < -1 || config.robot >= setup.num_robots) return control::SetupStatus::kBadRobotCount;
  if (!node::valid(config.tracker.filter)) return control::SetupStatus::kBadParameters;
  config_ = config;
  control::Setup s = setup;
  s.planned_robots = config.robot < 0 ? std::uint8_t{0xFF} : static_cast<std::uint8_t>(1U << config.robot);
  const control::SetupStatus st = controller_.configure(s);
  if (st != control::SetupStatus::kOk) return st;
  for (int a = 0; a < controller_.num_arms(); ++a) {
    Arm& arm = arms_[static_cast<unsigned>(a)];
    arm.link.configure(proto::node_of_arm(a), controller_.arm_model(a), config.max_sequence_delta);
    arm.use = commands_arm(a) ? LinkUse::kStale : LinkUse::kNotOurs;
    arm.target.configure(proto::node_of_arm(a), config.max_sequence_delta, config.targets);
    arm.target_state = node::TargetState::kNone;
    arm.status_counter = 0;
    arm.targets_at_sync = 0;
    arm.target_awaited = true;
  }
  tracker_.configure(config.max_sequence_delta, config.tracker);
  tracker_status_ = node::TrackerStatus::kNeverHeard;
  stopping_ = false;
  clock_ = node::SyncClock{};
  producing_ = false;
  clock_.period_ns = hal::ns_of(setup.parameters.period_s);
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

void ControllerNode::note_sync(std::uint8_t counter, std::uint64_t now_ns) noexcept {
  clock_.seen = true;
  clock_.counter = counter;
  clock_.ns = now_ns;
  for (int a = 0; a < controller_.num_arms(); ++a) {
    Arm& arm = arms_[static_cast<unsigned>(a)];
    arm.counter_at_sync = arm.link.state().counter;
    if (arm.target.counters().accepted != arm.targets_at_sync) arm.target_awaited = true;  // heard again
    arm.targets_at_sync = arm.target.counters().accepted;
  }
}

bool ControllerNode::on_frame(const hal::CanFrame& frame, std::uint64_t now_ns) noexcept {
  ++counters_.frames_in;
  bool used = false;
  if (hal::standard_id(frame) == proto::kSyncId && (frame.flags & hal::kFrameError) == 0U) {
    // Once this node produces the SYNC, another one is foreign (a fault): rejected like a bad one.
    std::uint8_t counter = 0;
    if (!producing_ && proto::decode_sync(frame, counter) == proto::DecodeStatus::kOk) {
      note_sync(counter, now_ns);
      ++counters_.syncs_seen;
    } else {
      ++counters_.sync_rejected;
    }
    return true;
  }
  for (int a = 0; a < controller_.num_arms(); ++a) {
    if (!commands_arm(a)) continue;
    used = arms_[static_cast<unsigned>(a)].link.on_frame(frame, now_ns) != proto::DecodeStatus::kWrongId || used;
    if (config_.inputs_from_bus)
      used = arms_[static_cast<unsigned>(a)].target.on_frame(frame, now_ns) != proto::DecodeStatus::kWrongId || used;
  }
  if (config_.inputs_from_bus) used = tracker_.on_frame(frame, now_ns, clock_) != proto::DecodeStatus::kWrongId || used;
  for (Peer& p : peers_) {
    used = p.link.on_frame(frame, now_ns) != proto::DecodeStatus::kWrongId || used;
    if (!p.awaited && p.link.counters().sets != p.sets_seen) p.awaited = true;  // heard again
  }
  counters_.other_frames += used ? 0U : 1U;
  return used;
}

bool ControllerNode::drives_ready() const noexcept {
  for (int a = 0; a < controller_.num_arms(); ++a) {
    const node::ArmLink& l = arms_[static_cast<unsigned>(a)].link;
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

bool ControllerNode::take_bus_inputs(std::uint64_t now_ns, control::Inputs& inputs) noexcept {
  tracker_status_ = tracker_.set_obstacles(now_ns, inputs);
  counters_.tracker_stale_cycles += tracker_status_ == node::TrackerStatus::kStale ? 1U : 0U;
  for (int a = 0; a < controller_.num_arms(); ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (!commands_arm(a)) continue;
    arms_[ua].target_state = arms_[ua].target.apply(now_ns, inputs.arms[ua]);
    counters_.untargeted_cycles += arms_[ua].target_state == node::TargetState::kLive ? 0U : 1U;
  }
  // Nobody knows where the obstacles are: slow to a stop rather than guess.
  const bool stop =
      tracker_status_ == node::TrackerStatus::kSilent || tracker_status_ == node::TrackerStatus::kNeverHeard;
  counters_.tracker_stop_cycles += stop ? 1U : 0U;
  return stop;
}

void ControllerNode::send_status(const control::Inputs& inputs, const control::Outputs& outputs,
                                 hal::CanBus& bus) noexcept {
  for (int a = 0; a < controller_.num_arms(); ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (!commands_arm(a)) continue;
    const control::ArmOutput& out = outputs.arms[ua];
    const control::ArmInput& in = inputs.arms[ua];
    proto::StatusFrame s;
    s.planner = static_cast<std::uint8_t>(out.status);
    s.fault = static_cast<std::uint8_t>(out.diagnostics.input_fault);
    const node::TargetState ts = arms_[ua].target_state;
    s.flags =
        static_cast<std::uint8_t>((ts == node::TargetState::kLive ? proto::kStatusTargetLive : 0U) |
                                  (ts == node::TargetState::kHold ? proto::kStatusTargetHold : 0U) |
                                  (tracker_status_ == node::TrackerStatus::kFresh ? proto::kStatusTrackerFresh : 0U) |
                                  (tracker_status_ == node::TrackerStatus::kStale ? proto::kStatusTrackerStale : 0U) |
                                  (stopping_ ? proto::kStatusStopping : 0U) |
                                  (arms_[ua].use == LinkUse::kUsable ? proto::kStatusDriveUsable : 0U));
    s.target_sequence = arms_[ua].target.last_sequence();
    s.has_clearance = out.diagnostics.pairs > 0 && std::isfinite(out.diagnostics.clearance_m);
    s.clearance_m = s.has_clearance ? out.diagnostics.clearance_m : 0.0;
    if (ts == node::TargetState::kLive && in.q_rad.allFinite()) {
      ArmData d;
      forward_kinematics(controller_.arm_model(a), d, in.q_rad);
      const Eigen::Quaterniond tool(d.tool.R);
      s.has_goal = true;
      s.goal_distance_m = (d.tool.p - in.target.position_m).norm();
      s.goal_angle_rad = tool.angularDistance(in.target.orientation);
    }
    s.counter = arms_[ua].status_counter++;
    hal::CanFrame f;
    if (proto::encode_arm_status(proto::node_of_arm(a), s, f) != proto::EncodeStatus::kOk) continue;
    const hal::BusStatus st = bus.send(f);
    counters_.no_buffer += st == hal::BusStatus::kNoBuffer ? 1U : 0U;
    counters_.status_frames += st == hal::BusStatus::kOk ? 1U : 0U;
  }
}

void ControllerNode::cycle(std::uint64_t cycle, std::uint64_t now_ns, control::Inputs& inputs,
                           control::Outputs& outputs, hal::CanBus& bus) noexcept {
  const int arms = controller_.num_arms();
  const bool tracker_silent = config_.inputs_from_bus && take_bus_inputs(now_ns, inputs);
  for (int a = 0; a < arms; ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (!commands_arm(a)) {
      arms_[ua].use = LinkUse::kNotOurs;
      inputs.arms[ua].has_target = false;
      continue;
    }
    control::ArmInput& in = inputs.arms[ua];
    const node::ArmLink& l = arms_[ua].link;
    const proto::DriveState drive = l.state().drive;
    arms_[ua].use = !l.fresh(now_ns, config_.state_fresh_ns)                                      ? LinkUse::kStale
                    : drive == proto::DriveState::kFault || drive == proto::DriveState::kDisabled ? LinkUse::kNotEnabled
                                                                                                  : LinkUse::kUsable;
    in.q_rad = l.state().position_rad;
    in.qd_radps = l.state().velocity_radps;
    if (arms_[ua].use != LinkUse::kUsable) in.has_target = false;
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
  counters_.peer_stop_cycles += peer_silent ? 1U : 0U;
  stopping_ = peer_silent || tracker_silent;
  if (stopping_) {
    // Nobody knows where that robot or those obstacles are: slow to a stop rather than guess.
    for (int a = 0; a < arms; ++a) inputs.arms[static_cast<unsigned>(a)].has_target = false;
  }

  controller_.step(inputs, outputs);

  for (int a = 0; a < arms; ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (!commands_arm(a)) continue;
    const control::ArmOutput& out = outputs.arms[ua];
    const node::ArmLink& l = arms_[ua].link;
    ++counters_.arm_status[static_cast<unsigned>(out.status)];
    if (arms_[ua].use == LinkUse::kStale) {
      ++counters_.stale_cycles;
      continue;
    }
    if (arms_[ua].use == LinkUse::kNotEnabled) {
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

  if (cycle % proto::kStatusEveryCycles == 0) send_status(inputs, outputs, bus);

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

hal::BusStatus ControllerNode::send_sync(std::uint64_t cycle, std::uint64_t now_ns, hal::CanBus& bus) noexcept {
  hal::CanFrame f;
  // TIME while the cycle fits its 40 bits (348 years at 100 Hz); beyond, followers count SYNCs on.
  if (cycle % proto::kTimeEveryCycles == 0 && cycle <= proto::kTimeCycleMax &&
      proto::encode_time(proto::TimeFrame{cycle, controller_.model().parameters().period_s}, f) ==
          proto::EncodeStatus::kOk) {
    counters_.no_buffer += bus.send(f) == hal::BusStatus::kNoBuffer ? 1U : 0U;
  }
  proto::encode_sync(proto::sync_counter_of(cycle), f);
  const hal::BusStatus s = bus.send(f);
  counters_.no_buffer += s == hal::BusStatus::kNoBuffer ? 1U : 0U;
  if (s == hal::BusStatus::kOk) note_sync(proto::sync_counter_of(cycle), now_ns);
  producing_ = true;
  return s;
}

bool ControllerNode::states_arrived(std::uint64_t cycle) const noexcept {
  // The SYNC of this cycle or a later one: a controller that fell behind (the producer stopped
  // waiting for it) catches up instead of waiting for a SYNC that has gone by.
  if (!clock_.seen) return false;
  const int ahead =
      (static_cast<int>(clock_.counter) - static_cast<int>(proto::sync_counter_of(cycle)) + proto::kSyncCounterMax) %
      proto::kSyncCounterMax;
  if (ahead >= proto::kSyncCounterMax / 2) return false;
  for (int a = 0; a < controller_.num_arms(); ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (commands_arm(a) && arms_[ua].link.state().counter == arms_[ua].counter_at_sync) return false;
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

bool ControllerNode::awaiting_targets() const noexcept {
  if (!config_.inputs_from_bus || !clock_.seen) return false;
  for (int a = 0; a < controller_.num_arms(); ++a) {
    const Arm& arm = arms_[static_cast<unsigned>(a)];
    if (commands_arm(a) && arm.target_awaited && arm.target.streaming(clock_.ns) &&
        arm.target.counters().accepted == arm.targets_at_sync) {
      return true;
    }
  }
  return false;
}

void ControllerNode::give_up_on_targets() noexcept {
  for (int a = 0; a < controller_.num_arms(); ++a) {
    Arm& arm = arms_[static_cast<unsigned>(a)];
    if (arm.target.counters().accepted == arm.targets_at_sync) arm.target_awaited = false;
  }
}

}  // namespace cfk::node
