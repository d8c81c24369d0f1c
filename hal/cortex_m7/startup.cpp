// Cortex-M7 start-up for the QEMU mps2-an500 machine: vector table, reset handler (copy .data,
// zero .bss, paint the stack, enable the FPU, run constructors, main, exit through semihosting),
// a SysTick clock that counts up across its 24-bit wraps, and _sbrk trapping: the image has no heap.
#include "cortex_m7/board.hpp"

#include <cstdint>
#include <cstdlib>

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _sstack, _estack;
int main();
void __libc_init_array();
void initialise_monitor_handles();
void Reset_Handler();
void Default_Handler();
void SysTick_Handler();
void _init() {}
void _fini() {}
void* _sbrk(std::ptrdiff_t);
}

namespace {

constexpr std::uint32_t kStackPaint = 0xDEADBEEF;

volatile std::uint32_t* reg(std::uint32_t address) { return reinterpret_cast<volatile std::uint32_t*>(address); }
constexpr std::uint32_t kCpacr = 0xE000ED88;
constexpr std::uint32_t kSystCsr = 0xE000E010, kSystRvr = 0xE000E014, kSystCvr = 0xE000E018;

volatile std::uint32_t g_wraps = 0;

}  // namespace

__attribute__((section(".isr_vector"), used)) void (*const g_vectors[16])() = {
    reinterpret_cast<void (*)()>(&_estack),  // initial stack pointer
    Reset_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    nullptr,
    nullptr,
    nullptr,
    nullptr,  // reserved
    Default_Handler,
    Default_Handler,
    nullptr,
    Default_Handler,
    SysTick_Handler,
};

extern "C" void Reset_Handler() {
  for (std::uint32_t *src = &_sidata, *dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* p = &_sbss; p < &_ebss; ++p) *p = 0;
  // Paint the stack below the current frame, for the worst-depth measurement.
  std::uint32_t* here = reinterpret_cast<std::uint32_t*>(__builtin_frame_address(0)) - 64;
  for (std::uint32_t* p = &_sstack; p < here; ++p) *p = kStackPaint;
  *reg(kCpacr) |= 0xFU << 20U;  // CP10 and CP11: full access to the FPU
  __asm volatile("dsb\n isb" ::: "memory");
  initialise_monitor_handles();
  __libc_init_array();
  std::exit(main());
}

extern "C" void Default_Handler() {
  // A fault in the firmware: report and stop the machine with a non-zero status.
  std::_Exit(70);
}

extern "C" void SysTick_Handler() { g_wraps = g_wraps + 1; }

extern "C" void* _sbrk(std::ptrdiff_t) {
  __builtin_trap();  // no heap in this image: anything that allocates stops here
}

namespace cfk::hal::m7 {

void start_ticks() noexcept {
  *reg(kSystRvr) = 0xFFFFFF;
  *reg(kSystCvr) = 0;
  *reg(kSystCsr) = 7;  // enable, interrupt on wrap, processor clock
}

std::uint64_t ticks() noexcept {
  // SysTick counts down from 0xFFFFFF; read the wrap count around the counter to catch a wrap.
  for (;;) {
    const std::uint32_t w0 = g_wraps;
    const std::uint32_t v = *reg(kSystCvr) & 0xFFFFFFU;
    if (g_wraps == w0) return (static_cast<std::uint64_t>(w0) << 24U) + (0xFFFFFFU - v);
  }
}

std::size_t stack_used_bytes() noexcept {
  const std::uint32_t* p = &_sstack;
  while (p < &_estack && *p == kStackPaint) ++p;
  return static_cast<std::size_t>(reinterpret_cast<const char*>(&_estack) - reinterpret_cast<const char*>(p));
}

std::size_t stack_size_bytes() noexcept {
  return static_cast<std::size_t>(reinterpret_cast<const char*>(&_estack) - reinterpret_cast<const char*>(&_sstack));
}

}  // namespace cfk::hal::m7
