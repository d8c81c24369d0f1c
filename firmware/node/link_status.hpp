#pragma once

#include <array>
#include <cstdint>

#include "proto/frames.hpp"

/// What every link of the node shares: how fresh what it heard is, and its rejected frames
/// counted by decode status. One type and one sum for the peer, tracker, target and arm links.

namespace cfk::node {

/// A link's input: never heard; fresh (used as it is); stale (used with caution: static, inflated
/// by how far it could have moved); silent (the arms stop).
enum class LinkStatus : std::uint8_t { kNeverHeard, kFresh, kStale, kSilent };

/// "never_heard", "fresh", "stale", "silent": the one spelling logs and summaries use.
[[nodiscard]] constexpr const char* to_string(LinkStatus s) noexcept {
  switch (s) {
    case LinkStatus::kNeverHeard:
      return "never_heard";
    case LinkStatus::kFresh:
      return "fresh";
    case LinkStatus::kStale:
      return "stale";
    case LinkStatus::kSilent:
      return "silent";
  }
  return "?";
}

/// Frames by decode status (kOk's entry unused).
using RejectCounts = std::array<std::uint32_t, proto::kNumDecodeStatus>;

/// Every rejected frame, whatever the reason.
[[nodiscard]] constexpr std::uint32_t total_rejected(const RejectCounts& rejected) noexcept {
  std::uint32_t n = 0;
  for (int i = 1; i < proto::kNumDecodeStatus; ++i) n += rejected[static_cast<unsigned>(i)];
  return n;
}

}  // namespace cfk::node
