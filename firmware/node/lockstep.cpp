#include "node/lockstep.hpp"

namespace cfk::node {

void LockstepSchedule::configure(const LockstepTiming& timing, bool sync_producer) noexcept {
  timing_ = timing;
  sync_producer_ = sync_producer;
  counters_ = LockstepCounters{};
}

void LockstepSchedule::begin(std::uint64_t cycle, bool first, std::uint64_t now_ns) noexcept {
  cycle_ = cycle;
  sync_sent_ = !sync_producer_;  // another controller's SYNC: only the waits after it
  peers_give_up_ns_ = now_ns + (first ? timing_.first_peers_ns : timing_.peers_ns);
  states_give_up_ns_ = now_ns + timing_.states_ns;
  targets_give_up_ns_ = states_give_up_ns_;
  wake_ns_ = now_ns;
}

void LockstepSchedule::sync_sent(std::uint64_t now_ns) noexcept {
  sync_sent_ = true;
  states_give_up_ns_ = now_ns + timing_.states_ns;
  targets_give_up_ns_ = now_ns + timing_.targets_ns;
}

LockstepStep LockstepSchedule::next(ControllerNode& node, std::uint64_t now_ns) noexcept {
  // At most one give-up of each kind per call, so three passes decide.
  for (int pass = 0; pass < 3; ++pass) {
    const bool peers_pending = node.awaiting_peers(cycle_);
    if (!sync_sent_ && !peers_pending) return LockstepStep::kSendSync;
    const bool targets_pending = sync_sent_ && node.awaiting_targets();
    if (sync_sent_ && !peers_pending && !targets_pending && node.states_arrived(cycle_)) return LockstepStep::kDone;
    if (targets_pending && now_ns >= targets_give_up_ns_) {
      ++counters_.target_waits_given_up;  // a task source that stopped: its targets expire and the arm holds
      node.give_up_on_targets();
      continue;
    }
    if (peers_pending && now_ns >= peers_give_up_ns_) {
      ++counters_.peer_waits_given_up;  // a peer that stopped: seen stale, then silent
      node.give_up_on_peers(cycle_);
      continue;
    }
    if (sync_sent_ && now_ns >= states_give_up_ns_) {
      ++counters_.states_timeouts;
      return LockstepStep::kStatesTimedOut;
    }
    wake_ns_ = sync_sent_ ? states_give_up_ns_ : peers_give_up_ns_;
    if (peers_pending && peers_give_up_ns_ < wake_ns_) wake_ns_ = peers_give_up_ns_;
    if (targets_pending && targets_give_up_ns_ < wake_ns_) wake_ns_ = targets_give_up_ns_;
    return LockstepStep::kWait;
  }
  wake_ns_ = now_ns;  // not reached (each give-up clears its wait): the bounded loop's exit
  return LockstepStep::kWait;
}

}  // namespace cfk::node
