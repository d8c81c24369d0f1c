#pragma once

#include <array>
#include <cstdint>

#include "proto/frames.hpp"
#include "proto/layout.hpp"

/// The reassembly of a fragmented list, one place for both that cfk sends: the sphere broadcast
/// (PeerLink) and the tracker's obstacle list (TrackerLink). A list is up to 15 fragments of
/// kPerFrame items that share its sequence and may come in any order; only the first fragment of
/// a list is checked against the sequence rule (the others repeat its sequence). One list is
/// assembled at a time: a fragment of a newer one gives the older up (it can never complete). It
/// keeps the sender's sequence rule too, and forgets it after a silence (a restarted sender).

namespace cfk::node {

template <typename Item, int kCapacity, int kPerFrame>
class FragmentAssembly {
 public:
  /// One decoded fragment: `index` of `count`, `n` items.
  struct Fragment {
    std::uint8_t sequence = 0;
    int index = 0;
    int count = 1;
    int n = 0;
    const Item* items = nullptr;
  };

  /// Forgets every list and the sequence; `max_sequence_delta` as in proto::SequenceRule.
  void configure(std::uint8_t max_sequence_delta) noexcept {
    sequence_rule_ = proto::SequenceRule{false, 0, max_sequence_delta};
    active_ = false;
  }
  /// A sender silent for longer than `silent_after_ns` may have restarted: its sequence counts from anew.
  void restart_if_silent(std::uint64_t now_ns, std::uint64_t silent_after_ns) noexcept {
    // (A DDS peer's frames carry their sender's time, which need not grow from set to set.)
    if (sequence_rule_.has_last && now_ns > last_accepted_ns_ && now_ns - last_accepted_ns_ > silent_after_ns) {
      sequence_rule_.has_last = false;
      active_ = false;
    }
  }
  /// The rule to decode `frame` with. The codec lets a later fragment repeat the last sequence
  /// (only the first fragment advances it); a fragment of the list being assembled — the first
  /// too, when it comes after another — is not checked against it either.
  [[nodiscard]] proto::SequenceRule rule_for(const hal::CanFrame& frame) const noexcept {
    proto::SequenceRule r = sequence_rule_;
    if (active_ && frame.len > proto::kFragmentSequence &&
        frame.data[static_cast<unsigned>(proto::kFragmentSequence)] == sequence_)
      r.has_last = false;
    return r;
  }
  /// A fragment was accepted whole at `now_ns`: its sequence is the last.
  void accepted(std::uint8_t sequence, std::uint64_t now_ns) noexcept {
    sequence_rule_.has_last = true;
    sequence_rule_.last = sequence;
    last_accepted_ns_ = now_ns;
  }
  /// A fragment with this sequence would begin a list (none is being assembled, or another one is).
  [[nodiscard]] bool begins(std::uint8_t sequence) const noexcept { return !active_ || sequence != sequence_; }

  /// Takes a decoded fragment. `gave_up`: a list being assembled was given up for it (a newer one
  /// began). `completed`: the last complete list's sequence, when there is one — a fragment of it
  /// again is a duplicate. Returns kOk (taken: complete() says whether the list is whole),
  /// kDuplicate, kBadField (its count disagrees with the list's, or a middle fragment is short) or
  /// kOutOfLimits (the list holds more than kCapacity items: it is given up whole).
  proto::DecodeStatus add(const Fragment& f, const std::uint8_t* completed, bool& gave_up) noexcept {
    gave_up = active_ && f.sequence != sequence_;
    if (gave_up) active_ = false;
    if (!active_ && completed != nullptr && f.sequence == *completed) return proto::DecodeStatus::kDuplicate;
    if (!active_) {
      active_ = true;
      sequence_ = f.sequence;
      mask_ = 0;
      count_ = f.count;
      last_size_ = 0;
    }
    if ((mask_ & (1U << f.index)) != 0U) return proto::DecodeStatus::kDuplicate;
    if (f.count != count_ || (f.index + 1 < f.count && f.n != kPerFrame)) return proto::DecodeStatus::kBadField;
    if (kPerFrame * (f.count - 1) + 1 > kCapacity || kPerFrame * f.index + f.n > kCapacity) {
      active_ = false;
      return proto::DecodeStatus::kOutOfLimits;
    }
    for (int i = 0; i < f.n; ++i) items_[static_cast<unsigned>(kPerFrame * f.index + i)] = f.items[i];
    mask_ = static_cast<std::uint16_t>(mask_ | (1U << f.index));
    if (f.index + 1 == f.count) last_size_ = f.n;
    return proto::DecodeStatus::kOk;
  }

  [[nodiscard]] bool complete() const noexcept {
    return active_ && mask_ == static_cast<std::uint16_t>((1U << count_) - 1U);
  }
  [[nodiscard]] int size() const noexcept { return kPerFrame * (count_ - 1) + last_size_; }
  [[nodiscard]] std::uint8_t sequence() const noexcept { return sequence_; }
  [[nodiscard]] const std::array<Item, kCapacity>& items() const noexcept { return items_; }
  /// Nothing is being assembled (after a complete list was taken, or a silence).
  void clear() noexcept { active_ = false; }

 private:
  proto::SequenceRule sequence_rule_{};
  std::uint64_t last_accepted_ns_ = 0;
  bool active_ = false;
  std::uint8_t sequence_ = 0;
  std::uint16_t mask_ = 0;
  int count_ = 0;
  int last_size_ = 0;
  std::array<Item, kCapacity> items_{};
};

}  // namespace cfk::node
