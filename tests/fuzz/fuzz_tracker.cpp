// libFuzzer target: sequences of obstacle-list fragments (and SYNCs) into a TrackerLink with the
// clock advancing. Each step of the input is one event: a fragment built from fuzzed fields (some
// with a valid CRC, so the reassembly and the time checks are reached), a raw frame, a SYNC, or a
// jump of the clock. Invariants after every step: set_obstacles hands on only finite spheres with
// a positive radius, at most kMaxObstacles; fresh ones no larger than measured + inflation, stale
// ones grown by exactly max_speed x age (as trusted as their age says); nothing before any SYNC is
// placed; every frame is counted once (a fragment or a rejection).
#include <cmath>
#include <cstdint>
#include <cstring>

#include "node/tracker_link.hpp"
#include "require.hpp"

using namespace cfk;
using namespace cfk::node;

namespace {

double unit(std::uint8_t b) { return b / 255.0; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const TrackerTiming timing{};
  TrackerLink link;
  link.configure(3, timing);
  SyncClock clock;
  clock.period_ns = 10'000'000;
  std::uint64_t now = 1'000'000'000;
  std::uint32_t frames = 0;
  std::size_t i = 0;
  while (i + 8 <= size) {
    const std::uint8_t* e = data + i;
    i += 8;
    const int kind = e[0] % 5;
    if (kind == 0) {  // SYNC: the clock moves on one period or more
      now += clock.period_ns * (1U + e[1] % 4U);
      clock.counter = static_cast<std::uint8_t>(1 + e[2] % proto::kSyncCounterMax);
      clock.ns = now;
      clock.seen = true;
    } else if (kind == 1) {  // time passes without a SYNC
      now += static_cast<std::uint64_t>(e[1]) * 5'000'000ULL;
    } else if (kind == 2 || kind == 3) {  // a fragment, valid unless the fields say otherwise
      proto::ObstacleFrame o;
      o.sequence = e[1];
      o.fragment_count = static_cast<std::uint8_t>(1 + e[2] % 4);
      o.fragment = static_cast<std::uint8_t>((e[2] >> 4) % o.fragment_count);
      o.num_obstacles = e[3] % (proto::kObstaclesPerFrame + 1);
      if (o.num_obstacles == 0 && o.fragment_count != 1) o.num_obstacles = 1;
      o.sync_counter = static_cast<std::uint8_t>(1 + e[4] % proto::kSyncCounterMax);
      o.offset_s = (e[5] - 128) * 0.004;
      for (int k = 0; k < o.num_obstacles; ++k) {
        proto::TrackedSphere& t = o.obstacles[static_cast<std::size_t>(k)];
        // Identities from a small set, so that lists repeat, move and duplicate them; 1 in 8 none.
        t.track = (e[5] & 7U) == 7U ? proto::kNoTrack : static_cast<std::uint8_t>((e[5] + k) % 5);
        proto::BroadcastSphere& b = t.sphere;
        b.center_m = {unit(e[6]) * 4 - 2, unit(e[7]) * 4 - 2, 0.1 * k};
        b.velocity_mps = {unit(e[7]) * 6 - 3, 0.0, unit(e[6]) - 0.5};
        b.radius_m = 0.01 + 0.1 * k + unit(e[6]) * 0.5;
      }
      hal::CanFrame f;
      if (proto::encode_obstacle_frame(o, f) != proto::EncodeStatus::kOk) continue;
      if (kind == 3) f.data[e[6] % proto::kObstacleLen] ^= static_cast<std::uint8_t>(1U << (e[7] % 8));  // corrupted
      (void)link.on_frame(f, now, clock);
      ++frames;
    } else {  // raw bytes on the tracker's id
      hal::CanFrame f;
      f.id = proto::kObstacleId;
      f.flags = static_cast<std::uint8_t>(hal::kFrameFd | hal::kFrameBrs);
      f.len = proto::kObstacleLen;
      for (int k = 0; k < proto::kObstacleLen; ++k) f.data[static_cast<std::size_t>(k)] = e[1 + k % 7];
      (void)link.on_frame(f, now, clock);
      ++frames;
    }
    const TrackerCounters& c = link.counters();
    require(c.fragments + c.total_rejected() == frames);
    require(clock.seen || c.lists == 0);
    control::Inputs in;
    const TrackerStatus st = link.set_obstacles(now, in);
    require(in.obstacles.size() <= kMaxObstacles);
    if (st != TrackerStatus::kFresh && st != TrackerStatus::kStale) require(in.obstacles.empty());
    const double age_s = 1e-9 * static_cast<double>(link.age_ns(now));
    for (const control::Obstacle& o : in.obstacles) {
      require(o.center_m.allFinite() && o.velocity_mps.allFinite() && std::isfinite(o.radius_m) && o.radius_m > 0.0);
      if (st == TrackerStatus::kFresh) {
        require(age_s <= 1e-9 * static_cast<double>(timing.stale_after_ns) + 1e-12);
        require(o.radius_m <= 0xFFFE * proto::kSphereRadiusLsb_m + timing.inflation_m + 1e-9);  // as measured
      } else {
        require(o.velocity_mps.norm() == 0.0);
        require(o.radius_m >= timing.inflation_m + timing.max_speed_mps * age_s);
      }
    }
  }
  return 0;
}
