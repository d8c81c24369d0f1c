#pragma once

#include <array>
#include <cstdint>

#include <poll.h>

#include "hal/can_bus.hpp"
#include "linux/dds/plant_port.hpp"
#include "linux/dds/sphere_exchange.hpp"
#include "linux/socketcan.hpp"

/// What the controller's node sees as its one bus (hal::CanBus): its robot's CAN bus and, in a
/// cell over DDS, the sphere exchange and the plant's topics. The sphere broadcast's frames go to
/// DDS and the peers' come from it; the arm status frames go to CAN and to the plant port (which
/// publishes them); with the config's "targets": "dds" the target frames come from the port, and
/// those on the bus are ignored (counted). Every other frame (commands, states, SYNC, the
/// tracker's lists) stays on CAN. Without an exchange it is the CAN bus itself. Header-only host
/// code; never blocks.

namespace cfk::dds {

class CellBus final : public hal::CanBus {
 public:
  CellBus(hal::SocketCan& can, SphereExchange* exchange) : can_(can), exchange_(exchange) {}
  /// The plant's topics join once the node exists (PlantPort reads its arms' states).
  void attach(PlantPort* port) noexcept { port_ = port; }

  [[nodiscard]] hal::BusStatus send(const hal::CanFrame& frame) noexcept override {
    if (exchange_ && exchange_->is_broadcast(frame)) return exchange_->send(frame);
    const hal::BusStatus s = can_.send(frame);  // the bus first: DDS's write must not delay it
    if (port_ && s == hal::BusStatus::kOk) port_->on_sent(frame);
    return s;
  }
  /// The peers' broadcast frames first (they wait in the exchange's queue), the plant's targets,
  /// then the bus's (at most kSkipped ignored targets in one call, the rest the next).
  [[nodiscard]] hal::BusStatus receive(hal::CanFrame& frame) noexcept override {
    if (exchange_ && exchange_->receive(frame) == hal::BusStatus::kOk) return hal::BusStatus::kOk;
    if (port_ && port_->receive(frame) == hal::BusStatus::kOk) return hal::BusStatus::kOk;
    for (int k = 0; k < kSkipped; ++k) {
      const hal::BusStatus s = can_.receive(frame);
      if (s != hal::BusStatus::kOk || !port_ || !port_->takes_target(frame)) return s;
    }
    return hal::BusStatus::kEmpty;
  }
  /// Waits up to timeout_ns for a frame on the bus, a set or a target from DDS; false on timeout.
  bool wait(std::int64_t timeout_ns) noexcept {
    if (!exchange_) return can_.wait(timeout_ns);
    std::array<pollfd, 3> p{pollfd{can_.fd(), POLLIN, 0}, pollfd{exchange_->event_fd(), POLLIN, 0},
                            pollfd{port_ ? port_->event_fd() : -1, POLLIN, 0}};
    timespec ts{static_cast<time_t>(timeout_ns / 1000000000LL), static_cast<long>(timeout_ns % 1000000000LL)};
    if (timeout_ns < 0) ts = timespec{0, 0};
    return ppoll(p.data(), p.size(), &ts, nullptr) > 0;
  }
  [[nodiscard]] const hal::SocketCanCounters& counters() const noexcept { return can_.counters(); }
  [[nodiscard]] const SphereExchange* exchange() const noexcept { return exchange_; }
  [[nodiscard]] const PlantPort* port() const noexcept { return port_; }

 private:
  static constexpr int kSkipped = 16;
  hal::SocketCan& can_;
  SphereExchange* exchange_;
  PlantPort* port_ = nullptr;
};

}  // namespace cfk::dds
