#pragma once

#include <array>
#include <cstdint>

#include <poll.h>

#include "hal/can_bus.hpp"
#include "linux/dds/sphere_exchange.hpp"
#include "linux/socketcan.hpp"

/// What the controller's node sees as its one bus (hal::CanBus): its robot's CAN bus and, in a
/// cell over DDS, the sphere exchange. The sphere broadcast's frames go to DDS and the peers'
/// come from it; every other frame (commands, states, SYNC, targets, the tracker's lists) stays
/// on CAN. Without an exchange it is the CAN bus itself. Header-only host code; never blocks.

namespace cfk::dds {

class CellBus final : public hal::CanBus {
 public:
  CellBus(hal::SocketCan& can, SphereExchange* exchange) : can_(can), exchange_(exchange) {}

  [[nodiscard]] hal::BusStatus send(const hal::CanFrame& frame) noexcept override {
    if (exchange_ && exchange_->is_broadcast(frame)) return exchange_->send(frame);
    return can_.send(frame);
  }
  /// The peers' broadcast frames first (they wait in the exchange's queue), then the bus's.
  [[nodiscard]] hal::BusStatus receive(hal::CanFrame& frame) noexcept override {
    if (exchange_ && exchange_->receive(frame) == hal::BusStatus::kOk) return hal::BusStatus::kOk;
    return can_.receive(frame);
  }
  /// Waits up to timeout_ns for a frame on the bus or a set from DDS; false on timeout.
  bool wait(std::int64_t timeout_ns) noexcept {
    if (!exchange_) return can_.wait(timeout_ns);
    std::array<pollfd, 2> p{pollfd{can_.fd(), POLLIN, 0}, pollfd{exchange_->event_fd(), POLLIN, 0}};
    timespec ts{static_cast<time_t>(timeout_ns / 1000000000LL), static_cast<long>(timeout_ns % 1000000000LL)};
    if (timeout_ns < 0) ts = timespec{0, 0};
    return ppoll(p.data(), p.size(), &ts, nullptr) > 0;
  }
  [[nodiscard]] const hal::SocketCanCounters& counters() const noexcept { return can_.counters(); }
  [[nodiscard]] const SphereExchange* exchange() const noexcept { return exchange_; }

 private:
  hal::SocketCan& can_;
  SphereExchange* exchange_;
};

}  // namespace cfk::dds
