// libFuzzer target: a sequence of sphere-broadcast frames into a PeerLink (the cell's reassembly).
// Each record: 1 byte of control (advance the clock, re-seal the CRC, take a valid broadcast's
// fragment and spoil it or not), then up to 64 payload bytes. Invariants: no crash or UB; every
// frame on the peer's id is either an accepted fragment or a counted rejection; a complete set
// holds 1..kMaxBroadcastSpheres spheres; the spheres handed to the controller are finite, with
// positive radii, static and inflated when stale, none when silent.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "node/peer_link.hpp"
#include "require.hpp"

using namespace cfk;
using namespace cfk::proto;
using namespace cfk::node;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  PeerLink link;
  const PeerTiming timing;
  link.configure(1, 3, timing);
  std::uint64_t now = 0, cycle = 0, on_id = 0;
  std::array<control::WorldSphere, kMaxBroadcastSpheres> truth{};
  for (int i = 0; i < kMaxBroadcastSpheres; ++i) {
    truth[static_cast<std::size_t>(i)].center_m = Eigen::Vector3d(0.01 * i, -0.5, 0.3);
    truth[static_cast<std::size_t>(i)].radius_m = 0.05;
  }
  std::size_t at = 0;
  while (at + 2 <= size) {
    const std::uint8_t control = data[at++];
    const std::uint8_t arg = data[at++];
    now += static_cast<std::uint64_t>(control & 0x0FU) * 5'000'000ULL;  // 0..75 ms
    CanFrame f;
    if ((control & 0x10U) != 0U) {
      // A fragment of a real broadcast (cycle, size and fragment from `arg`), maybe with one byte changed.
      cycle += (arg >> 6U);
      std::array<CanFrame, kMaxSphereFragments> frames{};
      const int count = encode_broadcast(1, truth.data(), 1 + (arg & 0x3FU) % kMaxBroadcastSpheres, cycle, frames);
      require(count > 0);
      f = frames[static_cast<std::size_t>((arg >> 3U) % static_cast<unsigned>(count))];
      if ((control & 0x20U) != 0U && at + 2 <= size) {
        f.data[static_cast<std::size_t>(data[at] % kSphereLen)] = data[at + 1];
        at += 2;
      }
    } else {
      f.id = kSphereBase + 1;
      f.flags = static_cast<std::uint8_t>(hal::kFrameFd | ((control & 0x40U) != 0U ? hal::kFrameRtr : 0U));
      f.len = static_cast<std::uint8_t>(arg % 65U);
      const std::size_t n = size - at < f.len ? size - at : f.len;
      std::memcpy(f.data.data(), data + at, n);
      at += n;
    }
    if ((control & 0x80U) != 0U && f.len >= 2) {  // a valid CRC, so the checks after it are reached
      const std::uint16_t crc = frame_crc(f.id, f.data.data(), f.len - 2);
      f.data[static_cast<std::size_t>(f.len - 2)] = static_cast<std::uint8_t>(crc & 0xFFU);
      f.data[static_cast<std::size_t>(f.len - 1)] = static_cast<std::uint8_t>(crc >> 8U);
    }
    (void)link.on_frame(f, now);
    ++on_id;
    require(link.counters().fragments + link.counters().total_rejected() == on_id);
    if (link.has_set()) require(link.set_size() >= 1 && link.set_size() <= kMaxBroadcastSpheres);
    control::Inputs in;
    const PeerStatus st = link.add_spheres(now, in);
    require(st == link.status(now));
    if (st == PeerStatus::kSilent || st == PeerStatus::kNeverHeard) require(in.peer_spheres.size() == 0);
    for (int i = 0; i < in.peer_spheres.size(); ++i) {
      const control::PeerSphere& p = in.peer_spheres[i];
      require(p.center_m.allFinite() && p.velocity_mps.allFinite() && std::isfinite(p.radius_m) && p.radius_m > 0.0);
      require(p.reciprocal == (st == PeerStatus::kFresh));
      if (!p.reciprocal) require(p.velocity_mps.isZero());
    }
  }
  return 0;
}
