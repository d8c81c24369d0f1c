#pragma once

#include <cmath>
#include <cstdint>

/// Time in the firmware: integer nanoseconds (std::uint64_t: 584 years) on the node's own clock,
/// so that periods add up exactly and comparisons need no epsilon. Seconds (double) appear only in
/// the physics (velocities, the planner's period) and at the edges, where a program reads a config.

namespace cfk::hal {

inline constexpr std::uint64_t kNsPerSecond = 1'000'000'000ULL;

/// The longest span ns_of gives: 2^62 ns (146 years), so that a clock reading plus a span never
/// overflows 64 bits.
inline constexpr std::uint64_t kMaxSpanNs = 1ULL << 62U;

/// `s` seconds as nanoseconds, to the nearest: 0 for a non-positive or NaN `s`, kMaxSpanNs for
/// +Inf or anything longer (a config reader refuses those before they get here).
[[nodiscard]] inline std::uint64_t ns_of(double s) noexcept {
  if (!(s > 0.0)) return 0;
  if (!(s * 1e9 < static_cast<double>(kMaxSpanNs))) return kMaxSpanNs;
  return static_cast<std::uint64_t>(std::llround(s * 1e9));
}

/// Nanoseconds as seconds.
[[nodiscard]] constexpr double seconds_of(std::uint64_t ns) noexcept { return 1e-9 * static_cast<double>(ns); }

}  // namespace cfk::hal
