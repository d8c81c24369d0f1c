#include "node/tracker_link.hpp"

#include "hal/time.hpp"
#include "node/peer_link.hpp"

namespace cfk::node {

using namespace proto;  // NOLINT(google-build-using-namespace): the codec this link speaks

static_assert(kMaxObstacleFragments * kObstaclesPerFrame >= kMaxObstacles,
              "the controller's obstacle capacity fits one list");

bool SyncClock::time_of(std::uint8_t c, std::uint64_t& out_ns) const noexcept {
  if (!seen || c < 1U || c > kSyncCounterMax) return false;
  int d = (static_cast<int>(c) - static_cast<int>(counter) + kSyncCounterMax) % kSyncCounterMax;
  if (d >= kSyncCounterMax / 2) d -= kSyncCounterMax;
  const std::int64_t t =
      static_cast<std::int64_t>(ns) + static_cast<std::int64_t>(d) * static_cast<std::int64_t>(period_ns);
  if (t < 0) return false;
  out_ns = static_cast<std::uint64_t>(t);
  return true;
}

void TrackerLink::configure(std::uint8_t max_sequence_delta, const TrackerTiming& timing) noexcept {
  timing_ = timing;
  assembly_.configure(max_sequence_delta);
  list_ = List{};
  (void)filters_.configure(timing.filter);  // ControllerNode::configure refuses noises that are not valid()
  counters_ = TrackerCounters{};
}

DecodeStatus TrackerLink::on_frame(const CanFrame& frame, std::uint64_t now_ns, const SyncClock& clock) noexcept {
  if ((frame.flags & hal::kFrameError) != 0U || hal::standard_id(frame) != kObstacleId) return DecodeStatus::kWrongId;
  assembly_.restart_if_silent(now_ns, timing_.silent_after_ns);
  ObstacleFrame o;
  DecodeStatus st = decode_obstacle_frame(frame, assembly_.rule_for(frame), o);
  if (st == DecodeStatus::kOk && !assembly_.begins(o.sequence) &&
      (o.sync_counter != assembly_sync_ || o.offset_s != assembly_offset_s_)) {
    st = DecodeStatus::kBadField;  // fragments of one list disagree on when it was measured
  }
  if (st == DecodeStatus::kOk) {
    if (assembly_.begins(o.sequence)) {
      assembly_sync_ = o.sync_counter;
      assembly_offset_s_ = o.offset_s;
    }
    bool gave_up = false;
    st = assembly_.add({o.sequence, o.fragment, o.fragment_count, o.num_obstacles, o.obstacles.data()},
                       list_.valid ? &list_.sequence : nullptr, gave_up);
    counters_.incomplete_lists += gave_up ? 1U : 0U;  // a newer list began: the older one can never complete
    counters_.too_long += st == DecodeStatus::kOutOfLimits ? 1U : 0U;  // the whole list is refused
  }
  if (st != DecodeStatus::kOk) {
    ++counters_.rejected[static_cast<unsigned>(st)];
    return st;
  }
  ++counters_.fragments;
  assembly_.accepted(o.sequence, now_ns);
  if (!assembly_.complete()) return DecodeStatus::kOk;
  assembly_.clear();
  // Complete: place the measurement on this node's clock.
  std::uint64_t sync_ns = 0;
  const auto offset_ns = static_cast<std::int64_t>(assembly_offset_s_ * 1e9);
  const std::int64_t measured =
      clock.time_of(assembly_sync_, sync_ns) ? static_cast<std::int64_t>(sync_ns) + offset_ns : -1;
  if (measured < 0 || measured > static_cast<std::int64_t>(now_ns + clock.period_ns)) {
    ++counters_.unplaced;  // its SYNC unknown here, or a time more than a period ahead (the frame counts as a fragment)
    return DecodeStatus::kStale;
  }
  // One identity is one object: a list that gives two obstacles the same one is not used.
  const std::array<TrackedSphere, kMaxObstacles>& items = assembly_.items();
  for (int i = 0; i < assembly_.size(); ++i) {
    for (int j = 0; j < i; ++j) {
      if (items[static_cast<unsigned>(i)].track != kNoTrack &&
          items[static_cast<unsigned>(i)].track == items[static_cast<unsigned>(j)].track) {
        ++counters_.duplicate_tracks;
        return DecodeStatus::kBadField;
      }
    }
  }
  // The tracked obstacles into their filters, at the time they were measured.
  std::array<std::uint8_t, kMaxObstacles> tracks{};
  std::array<Eigen::Vector3d, kMaxObstacles> positions, velocities;
  int tracked = 0;
  for (int i = 0; i < assembly_.size(); ++i) {
    const TrackedSphere& t = items[static_cast<unsigned>(i)];
    if (t.track == kNoTrack) continue;
    const auto k = static_cast<unsigned>(tracked++);
    tracks[k] = t.track;
    positions[k] = Eigen::Vector3d(t.sphere.center_m[0], t.sphere.center_m[1], t.sphere.center_m[2]);
    velocities[k] = Eigen::Vector3d(t.sphere.velocity_mps[0], t.sphere.velocity_mps[1], t.sphere.velocity_mps[2]);
  }
  filters_.update(tracks.data(), positions.data(), velocities.data(), tracked, static_cast<std::uint64_t>(measured));
  list_.obstacles = items;
  list_.size = assembly_.size();
  list_.sequence = assembly_.sequence();
  list_.measured_ns = static_cast<std::uint64_t>(measured);
  list_.valid = true;
  ++counters_.lists;
  counters_.empty_lists += list_.size == 0 ? 1U : 0U;
  return DecodeStatus::kOk;
}

std::uint64_t TrackerLink::age_ns(std::uint64_t now_ns) const noexcept {
  return list_.valid && now_ns > list_.measured_ns ? now_ns - list_.measured_ns : 0;
}

TrackerStatus TrackerLink::status(std::uint64_t now_ns) const noexcept {
  if (!list_.valid) return TrackerStatus::kNeverHeard;
  const std::uint64_t age = age_ns(now_ns);
  if (age > timing_.silent_after_ns) return TrackerStatus::kSilent;
  return age > timing_.stale_after_ns ? TrackerStatus::kStale : TrackerStatus::kFresh;
}

TrackerStatus TrackerLink::set_obstacles(std::uint64_t now_ns, control::Inputs& in) const noexcept {
  in.obstacles.clear();
  const TrackerStatus st = status(now_ns);
  if (st != TrackerStatus::kFresh && st != TrackerStatus::kStale) return st;
  const double age_s = hal::seconds_of(age_ns(now_ns));
  for (int i = 0; i < list_.size; ++i) {
    const TrackedSphere& t = list_.obstacles[static_cast<unsigned>(i)];
    const BroadcastSphere& b = t.sphere;
    control::Obstacle o;
    Eigen::Vector3d c(b.center_m[0], b.center_m[1], b.center_m[2]);
    Eigen::Vector3d v(b.velocity_mps[0], b.velocity_mps[1], b.velocity_mps[2]);
    double age = age_s;
    // A tracked obstacle: its filter's estimate (at the time of its last measurement).
    if (const TrackEstimate* e = t.track == kNoTrack ? nullptr : filters_.find(t.track)) {
      c = e->position_m;
      v = e->velocity_mps;
      age = now_ns > e->t_ns ? hal::seconds_of(now_ns - e->t_ns) : 0.0;
    }
    if (st == TrackerStatus::kFresh) {
      o.center_m = c + v * age;
      o.velocity_mps = v;
      o.radius_m = b.radius_m + timing_.inflation_m;
    } else {
      o.center_m = c;
      o.radius_m = b.radius_m + timing_.inflation_m + timing_.max_speed_mps * age_s;
    }
    (void)in.obstacles.push_back(o);  // list_ holds at most kMaxObstacles
  }
  return st;
}

int encode_obstacle_list(const control::Obstacle* obstacles, int n, std::uint8_t sequence, std::uint8_t sync_counter,
                         double offset_s, std::array<CanFrame, kMaxObstacleFragments>& frames,
                         const std::uint8_t* tracks) noexcept {
  if (n < 0 || n > kMaxObstacleFragments * kObstaclesPerFrame) return 0;
  const int count = n == 0 ? 1 : (n + kObstaclesPerFrame - 1) / kObstaclesPerFrame;
  std::array<CanFrame, kMaxObstacleFragments> out;
  for (int f = 0; f < count; ++f) {
    ObstacleFrame o;
    o.sequence = sequence;
    o.fragment = static_cast<std::uint8_t>(f);
    o.fragment_count = static_cast<std::uint8_t>(count);
    o.num_obstacles = f + 1 < count ? kObstaclesPerFrame : n - kObstaclesPerFrame * f;
    o.sync_counter = sync_counter;
    o.offset_s = offset_s;
    for (int i = 0; i < o.num_obstacles; ++i) {
      const int k = kObstaclesPerFrame * f + i;
      o.obstacles[static_cast<unsigned>(i)] =
          TrackedSphere{broadcast_sphere_of(obstacles[k]), tracks ? tracks[k] : kNoTrack};
    }
    if (encode_obstacle_frame(o, out[static_cast<unsigned>(f)]) != EncodeStatus::kOk) return 0;
  }
  for (int f = 0; f < count; ++f) frames[static_cast<unsigned>(f)] = out[static_cast<unsigned>(f)];
  return count;
}

}  // namespace cfk::node
