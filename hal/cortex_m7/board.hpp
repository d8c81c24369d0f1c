#pragma once

#include <cstddef>
#include <cstdint>

/// The Cortex-M7 port's services (QEMU mps2-an500): a SysTick tick counter and the stack's
/// high-water mark. Output goes through newlib's semihosting (printf).

namespace cfk::hal::m7 {

/// Starts SysTick (reload 0xFFFFFF, processor clock, an interrupt per wrap).
void start_ticks() noexcept;
/// Ticks since start_ticks(), across wraps. Under `qemu -icount shift=0` a tick is a fixed number
/// of executed instructions, so differences are deterministic.
[[nodiscard]] std::uint64_t ticks() noexcept;
/// Deepest stack use so far (bytes), from the paint laid at reset, and the stack's size.
[[nodiscard]] std::size_t stack_used_bytes() noexcept;
[[nodiscard]] std::size_t stack_size_bytes() noexcept;

}  // namespace cfk::hal::m7
