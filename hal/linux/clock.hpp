#pragma once

#include <cerrno>
#include <csignal>
#include <cstdint>
#include <ctime>

#include "hal/can_bus.hpp"

/// The Linux clocks behind hal::Clock (header-only): CLOCK_MONOTONIC, the time the node runs on
/// and stamps frames with, and the calling thread's CPU time, what a cycle costs when it is not
/// preempted. sleep_until waits for an absolute monotonic deadline, as a periodic task must (a
/// relative sleep adds each cycle's work to the period).

namespace cfk::hal::linux_clock {

inline std::uint64_t read(clockid_t id) noexcept {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

}  // namespace cfk::hal::linux_clock

namespace cfk::hal {

class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::uint64_t now_ns() const noexcept override { return linux_clock::read(CLOCK_MONOTONIC); }
};

class ThreadCpuClock final : public Clock {
 public:
  [[nodiscard]] std::uint64_t now_ns() const noexcept override { return linux_clock::read(CLOCK_THREAD_CPUTIME_ID); }
};

/// Sleeps until `deadline_ns` on CLOCK_MONOTONIC; a signal ends the sleep early only once `stop`
/// is set (SIGINT/SIGTERM handlers set it).
inline void sleep_until(std::uint64_t deadline_ns, const volatile std::sig_atomic_t& stop) noexcept {
  const timespec ts{static_cast<time_t>(deadline_ns / 1'000'000'000ULL),
                    static_cast<long>(deadline_ns % 1'000'000'000ULL)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && stop == 0) {
  }
}

}  // namespace cfk::hal
