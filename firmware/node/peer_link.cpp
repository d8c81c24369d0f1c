#include "node/peer_link.hpp"

#include <cmath>

#include "hal/time.hpp"

namespace cfk::node {

using namespace proto;  // NOLINT(google-build-using-namespace): the codec this link speaks

static_assert(kMaxBroadcastSpheres == kMaxSphereFragments * kSpheresPerFrame,
              "a robot's broadcast is at most kMaxSphereFragments frames of kSpheresPerFrame spheres");

void PeerLink::configure(int robot, std::uint8_t max_sequence_delta, const PeerTiming& timing) noexcept {
  robot_ = robot;
  timing_ = timing;
  assembly_.configure(max_sequence_delta);
  sets_[0].valid = sets_[1].valid = false;
  latest_ = 0;
  counters_ = PeerCounters{};
}

DecodeStatus PeerLink::on_frame(const CanFrame& frame, std::uint64_t now_ns) noexcept {
  if ((frame.flags & hal::kFrameError) != 0U ||
      hal::standard_id(frame) != kSphereBase + static_cast<std::uint32_t>(robot_)) {
    return DecodeStatus::kWrongId;
  }
  assembly_.restart_if_silent(now_ns, timing_.silent_after_ns);
  SphereFrame s;
  DecodeStatus st = decode_sphere_frame(frame, robot_, assembly_.rule_for(frame), s);
  if (st == DecodeStatus::kOk) {
    bool gave_up = false;
    const std::uint8_t completed = set_sequence();
    st = assembly_.add({s.sequence, s.fragment, s.fragment_count, s.num_spheres, s.spheres.data()},
                       has_set() ? &completed : nullptr, gave_up);
    counters_.incomplete_sets += gave_up ? 1U : 0U;  // a newer broadcast began: the older one can never complete
  }
  if (st != DecodeStatus::kOk) {
    ++counters_.rejected[static_cast<unsigned>(st)];
    return st;
  }
  ++counters_.fragments;
  assembly_.accepted(s.sequence, now_ns);
  if (assembly_.complete()) {
    latest_ ^= 1U;  // the older of the two is overwritten
    Set& set = sets_[latest_];
    set.spheres = assembly_.items();
    set.size = assembly_.size();
    set.sequence = assembly_.sequence();
    set.ns = now_ns;
    set.valid = true;
    assembly_.clear();
    ++counters_.sets;
  }
  return DecodeStatus::kOk;
}

PeerStatus PeerLink::status_of(const Set& set, std::uint64_t now_ns, const PeerTiming& timing) noexcept {
  if (!set.valid) return PeerStatus::kNeverHeard;
  const std::uint64_t age = now_ns > set.ns ? now_ns - set.ns : 0;
  if (age > timing.silent_after_ns) return PeerStatus::kSilent;
  return age > timing.stale_after_ns ? PeerStatus::kStale : PeerStatus::kFresh;
}

PeerStatus PeerLink::status(std::uint64_t now_ns) const noexcept { return status_of(sets_[latest_], now_ns, timing_); }

PeerStatus PeerLink::add_spheres(std::uint64_t now_ns, control::Inputs& in, const std::uint8_t* wanted) const noexcept {
  const Set* chosen = &sets_[latest_];
  if (wanted != nullptr) {
    // The most recent complete broadcast at or before `wanted` (modulo 256, within half the range).
    auto at_or_before = [wanted](const Set& x) {
      return x.valid && static_cast<std::uint8_t>(*wanted - x.sequence) < 128U;
    };
    const Set& previous = sets_[latest_ ^ 1U];
    chosen = at_or_before(*chosen) ? chosen : (at_or_before(previous) ? &previous : nullptr);
    if (chosen == nullptr) {
      // Nothing from before that cycle: never heard — or heard so long ago that the sequence no
      // longer places it (more than 128 cycles), which its age says is silent.
      const PeerStatus latest = status_of(sets_[latest_], now_ns, timing_);
      return latest == PeerStatus::kSilent ? latest : PeerStatus::kNeverHeard;
    }
  }
  const Set& set = *chosen;
  const PeerStatus st = status_of(set, now_ns, timing_);
  if (st != PeerStatus::kFresh && st != PeerStatus::kStale) return st;
  const double age_s = hal::seconds_of(now_ns > set.ns ? now_ns - set.ns : 0);
  for (int i = 0; i < set.size; ++i) {
    control::PeerSphere* slot = in.peer_spheres.append();
    if (slot == nullptr) break;  // the inputs hold kMaxPeerSpheres; a cell's robots fit by construction
    control::PeerSphere& p = *slot;
    const BroadcastSphere& b = set.spheres[static_cast<unsigned>(i)];
    p.center_m = Eigen::Vector3d(b.center_m[0], b.center_m[1], b.center_m[2]);
    if (st == PeerStatus::kFresh) {
      p.radius_m = b.radius_m;
      p.velocity_mps = Eigen::Vector3d(b.velocity_mps[0], b.velocity_mps[1], b.velocity_mps[2]);
      p.reciprocal = true;
    } else {
      p.radius_m = b.radius_m + timing_.max_sphere_speed_mps * age_s;
      p.velocity_mps.setZero();
      p.reciprocal = false;
    }
  }
  return st;
}

BroadcastSphere broadcast_sphere_of(const control::Sphere& sphere) noexcept {
  // Each centre coordinate is rounded by up to half a step: the true centre lies within half the
  // step's diagonal of the sent one.
  const double grow = 0.5 * std::sqrt(3.0) * kSphereCenterLsb_m;
  BroadcastSphere b;
  for (int k = 0; k < 3; ++k) {
    b.center_m[static_cast<unsigned>(k)] = sphere.center_m(k);
    b.velocity_mps[static_cast<unsigned>(k)] = sphere.velocity_mps(k);
  }
  b.radius_m = std::ceil((sphere.radius_m + grow) / kSphereRadiusLsb_m) * kSphereRadiusLsb_m;
  return b;
}

int encode_broadcast(int robot, const control::WorldSphere* spheres, int n, std::uint64_t cycle,
                     std::array<CanFrame, kMaxSphereFragments>& frames) noexcept {
  if (n < 1 || n > kMaxBroadcastSpheres) return 0;
  const int count = (n + kSpheresPerFrame - 1) / kSpheresPerFrame;
  std::array<CanFrame, kMaxSphereFragments> out;
  for (int f = 0; f < count; ++f) {
    SphereFrame s;
    s.sequence = sequence_of(cycle);
    s.fragment = static_cast<std::uint8_t>(f);
    s.fragment_count = static_cast<std::uint8_t>(count);
    s.num_spheres = f + 1 < count ? kSpheresPerFrame : n - kSpheresPerFrame * f;
    for (int i = 0; i < s.num_spheres; ++i)
      s.spheres[static_cast<unsigned>(i)] = broadcast_sphere_of(spheres[kSpheresPerFrame * f + i]);
    if (encode_sphere_frame(robot, s, out[static_cast<unsigned>(f)]) != EncodeStatus::kOk) return 0;
  }
  for (int f = 0; f < count; ++f) frames[static_cast<unsigned>(f)] = out[static_cast<unsigned>(f)];
  return count;
}

}  // namespace cfk::node
