#pragma once

#include <array>
#include <cstdint>

/// The firmware's hardware abstraction: a CAN (FD) bus and a monotonic clock. hal/ implements them
/// (SocketCAN on Linux, the Cortex-M7 port); the firmware only ever sees these interfaces.

namespace cfk::hal {

/// Largest CAN FD payload (bytes).
inline constexpr int kMaxCanPayload = 64;

/// Frame format bits of CanFrame::flags.
enum FrameFlag : std::uint8_t {
  kFrameFd = 1U << 0,        ///< CAN FD frame (else classic)
  kFrameBrs = 1U << 1,       ///< FD with bit-rate switch in the data phase
  kFrameRtr = 1U << 2,       ///< classic remote request (no data)
  kFrameExtended = 1U << 3,  ///< 29-bit identifier
  kFrameError = 1U << 4,     ///< error frame reported by the controller (id holds the error class)
};

/// One frame as it is on the bus. `len` is the payload length in bytes (0..8 classic, one of the
/// FD lengths 0..8, 12, 16, 20, 24, 32, 48, 64 for FD).
struct CanFrame {
  std::uint32_t id = 0;
  std::uint8_t len = 0;
  std::uint8_t flags = 0;
  std::array<std::uint8_t, kMaxCanPayload> data{};
  std::uint64_t timestamp_ns = 0;  ///< receive time on the bus's clock (0 when unknown)
};

/// An 11-bit standard identifier's bits (the flags say extended, remote, error; cfk uses standard ids only).
inline constexpr std::uint32_t kStandardIdMask = 0x7FFU;
/// The frame's identifier as a standard one (its 11 bits).
[[nodiscard]] constexpr std::uint32_t standard_id(const CanFrame& f) noexcept { return f.id & kStandardIdMask; }

enum class BusStatus : std::uint8_t {
  kOk,
  kEmpty,       ///< receive: nothing waiting (non-blocking)
  kNoBuffer,    ///< send: the transmit queue is full (ENOBUFS); the frame was not sent
  kErrorFrame,  ///< receive: an error frame arrived (the frame holds it; not a data frame)
  kBadFrame,    ///< send: the frame cannot be put on this bus (length, format)
  kIoError,     ///< any other failure of the transport
};

/// A non-blocking CAN bus. Implementations never block and never spin: send() returns kNoBuffer
/// when the queue is full and the caller decides (count it, drop it, retry next cycle).
class CanBus {
 public:
  [[nodiscard]] virtual BusStatus send(const CanFrame& frame) noexcept = 0;
  [[nodiscard]] virtual BusStatus receive(CanFrame& frame) noexcept = 0;

 protected:
  CanBus() = default;
  CanBus(const CanBus&) = default;
  CanBus& operator=(const CanBus&) = default;
  ~CanBus() = default;  // not deletable through the interface: the firmware owns no buses
};

/// A monotonic clock (ns since an arbitrary origin).
class Clock {
 public:
  [[nodiscard]] virtual std::uint64_t now_ns() const noexcept = 0;

 protected:
  Clock() = default;
  Clock(const Clock&) = default;
  Clock& operator=(const Clock&) = default;
  ~Clock() = default;
};

}  // namespace cfk::hal
