#pragma once

#include <cstdint>

#include "proto/frames.hpp"

/// Scenario time as a program beside the controller hears it on the bus: TIME (0x100, every
/// kTimeEveryCycles cycles) names the cycle of the SYNC that follows, each SYNC after it moves the
/// cycle on (by as many counts as its counter moved: a realtime controller that skipped periods
/// counts them). A program that joins late, or is restarted, knows the time after at most
/// kTimeEveryCycles SYNCs. The scenario's time 0 is the cell's cycle `epoch` (0 unless the cell's
/// clock was started elsewhere, as cfk-controller --first-cycle does to meet the counters' wraps).
/// Header-only host code for cfk-tracker and cfk-task.

namespace cfk::sim {

class CycleFollower {
 public:
  explicit CycleFollower(std::uint64_t epoch = 0) : epoch_(epoch) {}

  /// Feeds one frame; true when it was a SYNC of a known cycle (the caller acts on it).
  bool on_frame(const hal::CanFrame& f) {
    proto::TimeFrame t;
    if (proto::decode_time(f, t) == proto::DecodeStatus::kOk) {
      time_cycle_ = t.cycle;
      period_s_ = t.period_s;
      time_pending_ = true;
      return false;
    }
    std::uint8_t counter = 0;
    if (proto::decode_sync(f, counter) != proto::DecodeStatus::kOk) return false;
    if (time_pending_ && counter == proto::sync_counter_of(time_cycle_)) {
      cycle_ = time_cycle_;
      known_ = true;
    } else if (known_) {
      const int d = (counter - proto::sync_counter_of(cycle_) + proto::kSyncCounterMax) % proto::kSyncCounterMax;
      if (d == 0) return false;  // the same SYNC again
      cycle_ += static_cast<std::uint64_t>(d);
    }
    time_pending_ = false;
    counter_ = counter;
    return known_ && cycle_ >= epoch_;
  }
  [[nodiscard]] bool known() const { return known_; }
  /// The cell's cycle of the last SYNC.
  [[nodiscard]] std::uint64_t cycle() const { return cycle_; }
  /// The scenario's cycle of the last SYNC (its scenario time is this x period); on_frame is
  /// true only from the epoch on.
  [[nodiscard]] std::uint64_t scenario_cycle() const { return cycle_ - epoch_; }
  [[nodiscard]] std::uint8_t sync_counter() const { return counter_; }
  [[nodiscard]] double period_s() const { return period_s_; }

 private:
  bool known_ = false, time_pending_ = false;
  std::uint64_t epoch_;
  std::uint64_t cycle_ = 0, time_cycle_ = 0;
  std::uint8_t counter_ = 0;
  double period_s_ = 0.01;
};

}  // namespace cfk::sim
