#pragma once

#include <array>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <mutex>

#include <sys/eventfd.h>
#include <unistd.h>

#include "hal/can_bus.hpp"

/// Frames made on Cyclone's receive thread (a peer's sphere set, a target from the plant) waiting
/// for the controller's thread: a fixed ring under a mutex, and an eventfd the controller's wait
/// polls beside its CAN socket. Readable while frames wait; written only when the ring goes from
/// empty to not empty, cleared when a take finds it empty. Header-only host code; never blocks
/// beyond the mutex, never allocates.

namespace cfk::dds {

template <std::size_t Capacity>
class FrameQueue {
 public:
  FrameQueue() : fd_(eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {}
  ~FrameQueue() {
    if (fd_ >= 0) close(fd_);
  }
  FrameQueue(const FrameQueue&) = delete;
  FrameQueue& operator=(const FrameQueue&) = delete;

  /// -1 when the eventfd could not be made (errno says why): the queue is then unusable.
  [[nodiscard]] int event_fd() const noexcept { return fd_; }

  /// All `n` frames, stamped `now_ns`, or none (false: the ring lacks the room).
  bool push(const hal::CanFrame* frames, std::size_t n, std::uint64_t now_ns) noexcept {
    std::lock_guard<std::mutex> lock(mutex_);
    if (size_ + n > Capacity) return false;
    for (std::size_t k = 0; k < n; ++k) {
      hal::CanFrame& slot = ring_[(head_ + size_++) % Capacity];
      slot = frames[k];
      slot.timestamp_ns = now_ns;
    }
    if (size_ == n && n > 0) {  // it was empty: wake the controller
      const std::uint64_t one = 1;
      (void)!write(fd_, &one, sizeof one);
    }
    return true;
  }

  /// The oldest frame (kEmpty when none waits).
  [[nodiscard]] hal::BusStatus take(hal::CanFrame& frame) noexcept {
    std::lock_guard<std::mutex> lock(mutex_);
    if (size_ == 0) {
      std::uint64_t n = 0;
      (void)!read(fd_, &n, sizeof n);  // readable again only when a frame comes
      return hal::BusStatus::kEmpty;
    }
    frame = ring_[head_];
    head_ = (head_ + 1) % Capacity;
    --size_;
    return hal::BusStatus::kOk;
  }

 private:
  int fd_ = -1;
  std::mutex mutex_;
  std::array<hal::CanFrame, Capacity> ring_{};
  std::size_t head_ = 0, size_ = 0;
};

}  // namespace cfk::dds
