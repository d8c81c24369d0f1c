#include "linux/socketcan.hpp"

#include "linux/clock.hpp"

#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace cfk::hal {
namespace {

using linux_clock::read;

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

std::unique_ptr<SocketCan> SocketCan::open(const std::string& iface, const std::vector<IdFilter>& filters,
                                           std::string& error) {
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    error =
        errno_text("socket(PF_CAN)") + (errno == EAFNOSUPPORT ? " (the kernel has no CAN; use tools/vcan-run)" : "");
    return nullptr;
  }
  std::unique_ptr<SocketCan> bus(new SocketCan(fd));
  const int on = 1;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) {
    error = errno_text("CAN_RAW_FD_FRAMES");
    return nullptr;
  }
  if (!filters.empty()) {
    std::vector<can_filter> f;
    for (const auto& x : filters)
      f.push_back(can_filter{x.id & CAN_SFF_MASK,
                             x.mask & CAN_SFF_MASK});  // RTR/extended pass: the decoder rejects and counts them
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), static_cast<socklen_t>(f.size() * sizeof(can_filter))) !=
        0) {
      error = errno_text("CAN_RAW_FILTER");
      return nullptr;
    }
  }
  const can_err_mask_t errors = CAN_ERR_MASK;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors) != 0) {
    error = errno_text("CAN_RAW_ERR_FILTER");
    return nullptr;
  }
  setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);
  setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  const int rcvbuf = 1 << 20;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(iface.c_str()));
  if (addr.can_ifindex == 0) {
    error = "no CAN interface '" + iface + "' (" + std::strerror(errno) + "); tools/vcan-run provides vcan0";
    return nullptr;
  }
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    error = errno_text(("bind " + iface).c_str());
    return nullptr;
  }
  return bus;
}

SocketCan::~SocketCan() {
  if (fd_ >= 0) close(fd_);
}

BusStatus SocketCan::send(const CanFrame& frame) noexcept {
  const bool fd = (frame.flags & kFrameFd) != 0U;
  if ((fd && frame.len > CANFD_MAX_DLEN) || (!fd && frame.len > CAN_MAX_DLEN) ||
      (fd && (frame.flags & kFrameRtr) != 0U)) {
    return BusStatus::kBadFrame;
  }
  canfd_frame f{};
  f.can_id =
      (frame.flags & kFrameExtended) != 0U ? ((frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (frame.id & CAN_SFF_MASK);
  if ((frame.flags & kFrameRtr) != 0U) f.can_id |= CAN_RTR_FLAG;
  f.len = frame.len;
  if (fd && (frame.flags & kFrameBrs) != 0U) f.flags = CANFD_BRS;
  std::memcpy(f.data, frame.data.data(), frame.len);
  const std::size_t size = fd ? CANFD_MTU : CAN_MTU;
  const ssize_t n = write(fd_, &f, size);
  if (n == static_cast<ssize_t>(size)) {
    ++counters_.sent;
    return BusStatus::kOk;
  }
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN)) {
    ++counters_.no_buffer;  // the queue is full: dropped here, the caller goes on (never spins)
    return BusStatus::kNoBuffer;
  }
  ++counters_.io_errors;
  return BusStatus::kIoError;
}

BusStatus SocketCan::receive(CanFrame& frame) noexcept {
  canfd_frame f{};
  iovec iov{&f, sizeof f};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return BusStatus::kEmpty;
    ++counters_.io_errors;
    return BusStatus::kIoError;
  }
  std::uint64_t stamp_ns = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      // The kernel stamps with CLOCK_REALTIME; shift it onto the monotonic clock.
      const std::uint64_t real =
          static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
      stamp_ns = real + read(CLOCK_MONOTONIC) - read(CLOCK_REALTIME);
    } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t dropped = 0;
      std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
      counters_.rx_overflow += dropped - last_overflow_;
      last_overflow_ = dropped;
    }
  }
  frame = CanFrame{};
  frame.timestamp_ns = stamp_ns != 0 ? stamp_ns : read(CLOCK_MONOTONIC);
  frame.len = f.len;
  std::memcpy(frame.data.data(), f.data, f.len <= CANFD_MAX_DLEN ? f.len : CANFD_MAX_DLEN);
  if (n == CANFD_MTU) {
    frame.flags = static_cast<std::uint8_t>(kFrameFd | ((f.flags & CANFD_BRS) != 0 ? kFrameBrs : 0));
  } else if (n != CAN_MTU) {
    ++counters_.io_errors;
    return BusStatus::kIoError;
  }
  if ((f.can_id & CAN_ERR_FLAG) != 0U) {
    frame.id = f.can_id & CAN_ERR_MASK;
    frame.flags = static_cast<std::uint8_t>(frame.flags | kFrameError);
    ++counters_.error_frames;
    for (unsigned bit = 0; bit < counters_.error_class.size(); ++bit) {
      if ((frame.id & (1U << bit)) != 0U) ++counters_.error_class[bit];
    }
    return BusStatus::kErrorFrame;
  }
  if ((f.can_id & CAN_EFF_FLAG) != 0U) {
    frame.id = f.can_id & CAN_EFF_MASK;
    frame.flags = static_cast<std::uint8_t>(frame.flags | kFrameExtended);
  } else {
    frame.id = f.can_id & CAN_SFF_MASK;
  }
  if ((f.can_id & CAN_RTR_FLAG) != 0U) frame.flags = static_cast<std::uint8_t>(frame.flags | kFrameRtr);
  ++counters_.received;
  return BusStatus::kOk;
}

bool SocketCan::wait(std::int64_t timeout_ns) noexcept {
  pollfd p{fd_, POLLIN, 0};
  timespec ts{static_cast<time_t>(timeout_ns / 1000000000LL), static_cast<long>(timeout_ns % 1000000000LL)};
  if (timeout_ns < 0) ts = timespec{0, 0};
  return ppoll(&p, 1, &ts, nullptr) > 0 && (p.revents & POLLIN) != 0;
}

std::vector<std::string> interface_list(const std::string& text) {
  std::vector<std::string> out;
  std::size_t from = 0;
  for (;;) {
    const std::size_t comma = text.find(',', from);
    const std::string name = text.substr(from, comma == std::string::npos ? std::string::npos : comma - from);
    if (name.empty()) return {};
    out.push_back(name);
    if (comma == std::string::npos) return out;
    from = comma + 1;
  }
}

bool open_buses(const std::vector<std::string>& ifaces, const std::vector<IdFilter>& filters, Buses& out,
                std::string& error) {
  out.clear();
  for (const std::string& name : ifaces) {
    auto bus = SocketCan::open(name, filters, error);
    if (!bus) {
      error = name + ": " + error;
      out.clear();
      return false;
    }
    out.push_back(std::move(bus));
  }
  return !out.empty();
}

bool wait_any(const Buses& buses, std::int64_t timeout_ns, const std::vector<bool>* skip) noexcept {
  constexpr std::size_t kMaxPolled = 16;
  std::array<pollfd, kMaxPolled> p{};
  std::size_t n = 0;
  for (std::size_t i = 0; i < buses.size() && n < kMaxPolled; ++i) {
    if (!skip || !(*skip)[i]) p[n++] = pollfd{buses[i]->fd(), POLLIN, 0};
  }
  timespec ts{static_cast<time_t>(timeout_ns / 1000000000LL), static_cast<long>(timeout_ns % 1000000000LL)};
  if (timeout_ns < 0) ts = timespec{0, 0};
  return ppoll(p.data(), n, &ts, nullptr) > 0;
}

}  // namespace cfk::hal
