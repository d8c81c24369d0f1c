#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hal/can_bus.hpp"

/// SocketCAN transport for Linux: a raw CAN socket with CAN FD, identifier filters, error frames
/// and kernel receive timestamps. Non-blocking; wait() polls with a timeout. Host code (may
/// allocate at open(), never in send/receive).

namespace cfk::hal {

/// Accept frames whose (id & mask) == (filter_id & mask); standard identifiers only.
struct IdFilter {
  std::uint32_t id;
  std::uint32_t mask;
};

struct SocketCanCounters {
  std::uint64_t sent = 0;
  std::uint64_t received = 0;
  std::uint64_t no_buffer = 0;  ///< ENOBUFS / EAGAIN on send: the frame was dropped, not retried
  std::uint64_t io_errors = 0;
  std::uint64_t error_frames = 0;               ///< error frames received (by class below)
  std::uint64_t rx_overflow = 0;                ///< frames the kernel dropped for a full receive queue (SO_RXQ_OVFL)
  std::array<std::uint64_t, 10> error_class{};  ///< CAN_ERR_* bit i of the error frame's id
};

class SocketCan final : public CanBus {
 public:
  /// Opens `iface` (e.g. "vcan0") for CAN FD. No filters: every standard frame. Returns nullptr
  /// and sets `error` (with errno's text) when the interface or the socket cannot be had.
  static std::unique_ptr<SocketCan> open(const std::string& iface, const std::vector<IdFilter>& filters,
                                         std::string& error);
  ~SocketCan();
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  [[nodiscard]] BusStatus send(const CanFrame& frame) noexcept override;
  /// One frame if one is waiting (kEmpty if not); error frames come back as kErrorFrame.
  [[nodiscard]] BusStatus receive(CanFrame& frame) noexcept override;
  /// Waits up to timeout_ns for a frame to read; false on timeout.
  bool wait(std::int64_t timeout_ns) noexcept;

  [[nodiscard]] const SocketCanCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  explicit SocketCan(int fd) : fd_(fd) {}
  int fd_ = -1;
  std::uint32_t last_overflow_ = 0;
  SocketCanCounters counters_{};
};

/// A cell whose robots each have their own bus: "vcan0,vcan1,..." as its names, in robot order
/// (one name: every robot on that bus). Empty names are refused by the caller (an empty result).
[[nodiscard]] std::vector<std::string> interface_list(const std::string& text);

/// Several buses opened together, each with the same filters; nullptr entries never (open fails
/// as a whole and names the interface).
using Buses = std::vector<std::unique_ptr<SocketCan>>;
[[nodiscard]] bool open_buses(const std::vector<std::string>& ifaces, const std::vector<IdFilter>& filters, Buses& out,
                              std::string& error);
/// Waits up to timeout_ns for a frame on any of `buses` (but those `skip` marks); false on timeout.
bool wait_any(const Buses& buses, std::int64_t timeout_ns, const std::vector<bool>* skip = nullptr) noexcept;

}  // namespace cfk::hal
