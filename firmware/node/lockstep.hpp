#pragma once

#include <cstdint>

#include "node/controller_node.hpp"

/// The lockstep exchange of one cycle, as a schedule any shell can drive: cfk-controller over
/// SocketCAN on the wall clock, the in-memory cell on a virtual one. After the node's cycle()
/// (its commands and broadcast are on the bus) the exchange
///   1. waits, on the SYNC producer only, until every live peer's broadcast of the cycle has been
///      heard, then says kSendSync (so every controller's commands precede the SYNC);
///   2. waits, on every controller, for each arm's state of the period that SYNC began, for the
///      next element of every live target stream (the task source answers each SYNC) and for the
///      peers' broadcasts it plans the next cycle with; then kDone.
/// Each wait has a failure detector (LockstepTiming), not a deadline: a peer or a task source
/// whose wait runs out is given up (ControllerNode::give_up_on_*; it is waited for again once it
/// is heard), missing states end the exchange (kStatesTimedOut). The tracker's lists are never
/// waited for: it keeps its own rate.

namespace cfk::node {

struct LockstepTiming {
  std::uint64_t peers_ns = 3'000'000'000;         ///< a peer's broadcast (rides out a stalled UML guest)
  std::uint64_t first_peers_ns = 10'000'000'000;  ///< the same in the first cycle: peers may still be starting
  /// A target stream's next element, counted from the SYNC on its producer (< cfk-sim's 2 s SYNC
  /// grace); another controller does not see when the SYNC went and gives up with the states.
  std::uint64_t targets_ns = 1'000'000'000;
  std::uint64_t states_ns = 5'000'000'000;  ///< the arms' states after the SYNC
};

enum class LockstepStep : std::uint8_t {
  kWait,            ///< nothing to do until a frame arrives or wake_ns()
  kSendSync,        ///< send this cycle's SYNC now, then call sync_sent()
  kDone,            ///< everything of the cycle has arrived: run the next cycle
  kStatesTimedOut,  ///< the states did not come within states_ns: run the next cycle regardless
};

struct LockstepCounters {
  std::uint64_t peer_waits_given_up = 0;
  std::uint64_t target_waits_given_up = 0;
  std::uint64_t states_timeouts = 0;
};

class LockstepSchedule {
 public:
  void configure(const LockstepTiming& timing, bool sync_producer) noexcept;
  /// The exchange of `cycle` begins at `now_ns` (its first cycle: the longer peer wait).
  void begin(std::uint64_t cycle, bool first, std::uint64_t now_ns) noexcept;
  /// What to do at `now_ns`, given what `node` has heard (read the bus into it before each call).
  /// Gives up on the peers or target streams whose wait has run out.
  LockstepStep next(ControllerNode& node, std::uint64_t now_ns) noexcept;
  /// The SYNC was sent at `now_ns`: the states and targets are waited for from now.
  void sync_sent(std::uint64_t now_ns) noexcept;
  /// After kWait: when the next give-up or time-out falls due.
  [[nodiscard]] std::uint64_t wake_ns() const noexcept { return wake_ns_; }
  [[nodiscard]] const LockstepCounters& counters() const noexcept { return counters_; }

 private:
  LockstepTiming timing_{};
  bool sync_producer_ = true;
  std::uint64_t cycle_ = 0;
  bool sync_sent_ = false;
  std::uint64_t peers_give_up_ns_ = 0, targets_give_up_ns_ = 0, states_give_up_ns_ = 0, wake_ns_ = 0;
  LockstepCounters counters_{};
};

}  // namespace cfk::node
