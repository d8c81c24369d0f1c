#include "control/neighbours.hpp"

#include <cmath>

namespace cfk::control {

void set_arm_spheres(const CellModel& model, int arm, bool valid, const JointVector& q, const JointVector& qd,
                     CycleSpheres& cycle) noexcept {
  const auto ua = static_cast<unsigned>(arm);
  FixedVector<Sphere, kMaxSpheresPerArm>& spheres = cycle.arm[ua];
  spheres.clear();
  if (!valid) return;
  ArmData& data = cycle.kinematics[ua];
  forward_kinematics(model.arm(arm), data, q);
  ArmVelocity velocity;
  body_velocities(data, qd, velocity);
  for (int m = 0; m < model.num_arm_spheres(arm); ++m) {
    const SphereTable& t = model.arm_sphere(arm, m);
    Sphere* slot = spheres.append();
    if (slot == nullptr) return;  // codegen refuses a sphere set beyond kMaxSpheresPerArm
    Sphere& s = *slot;
    s.center_m = transform_point(data.body[static_cast<unsigned>(t.body)], vector_from_table(t.center_m));
    s.radius_m = t.radius_m;
    s.velocity_mps = point_velocity(data, velocity, t.body, s.center_m);
  }
}

void collect_others(const CellModel& model, const Inputs& inputs, CycleSpheres& cycle) noexcept {
  cycle.others.clear();
  auto add = [&](const Sphere& s, bool reciprocal, SphereSource source, int arm, int index) {
    // kMaxOtherSpheres is the sum of every source's capacity: the list cannot overflow.
    OtherSphere* slot = cycle.others.append();
    if (slot == nullptr) return;
    OtherSphere& o = *slot;
    o.sphere = s;
    o.speed_mps = s.velocity_mps.norm();
    o.reciprocal = reciprocal;
    o.source = source;
    o.arm = static_cast<std::int16_t>(arm);
    o.index = static_cast<std::int16_t>(index);
  };
  for (int i = 0; i < inputs.obstacles.size(); ++i) {
    add(inputs.obstacles[i], false, SphereSource::kObstacle, -1, i);
  }
  cycle.stale_peers = false;
  for (int i = 0; i < inputs.peer_spheres.size(); ++i) {
    const PeerSphere& p = inputs.peer_spheres[i];
    add(p, p.reciprocal, SphereSource::kPeer, -1, i);
    cycle.stale_peers = cycle.stale_peers || !p.reciprocal;
  }
  for (int s = 0; s < model.statics().size(); ++s) add(model.statics()[s], false, SphereSource::kStatic, -1, s);
  for (int a = 0; a < model.num_arms(); ++a) {
    const FixedVector<Sphere, kMaxSpheresPerArm>& spheres = cycle.arm[static_cast<unsigned>(a)];
    for (int m = 0; m < spheres.size(); ++m) add(spheres[m], true, SphereSource::kArm, a, m);
  }
}

Lookahead lookahead(const Parameters& p) noexcept {
  const CfkParameters& c = p.cfk;
  return Lookahead{c.tau_s, c.margin_m, c.anticipation, c.max_tau_s,
                   c.escape_acceleration_share * (p.acceleration_limit_radps2 - c.acceleration_margin_radps2)};
}

double sphere_acceleration(const Lookahead& l, double lever_m) noexcept {
  constexpr double kMinLever_m = 0.05;
  return l.escape_acceleration_radps2 * (lever_m > kMinLever_m ? lever_m : kMinLever_m);
}

double escape_time(double aside_m, double closing_mps, double a_mps2) noexcept {
  if (!(aside_m > 0.0) || !(closing_mps > 0.0) || !(a_mps2 > 0.0)) return 0.0;
  const double step_aside = std::sqrt(2.0 * aside_m / a_mps2), match = closing_mps / a_mps2;
  return step_aside < match ? step_aside : match;
}

double pair_window(const Lookahead& l, bool is_anticipated, double escape_s) noexcept {
  if (!is_anticipated || !(l.anticipation > 0.0)) return l.tau_s;
  const double t = l.anticipation * escape_s;
  if (t > l.max_tau_s) return l.max_tau_s > l.tau_s ? l.max_tau_s : l.tau_s;
  return t > l.tau_s ? t : l.tau_s;
}

namespace {

/// Keeps the smallest keys in `list`, sorted (insertion from the back); when full, the last (least
/// critical) item makes room. False when `nb` is not kept.
template <int N>
bool keep_smallest(FixedVector<Neighbour, N>& list, const Neighbour& nb) noexcept {
  if (list.full()) {
    if (nb.key_m >= list.back().key_m) return false;
  } else if (!list.resize(list.size() + 1)) {
    return false;
  }
  int k = list.size() - 1;
  for (; k > 0 && list[k - 1].key_m > nb.key_m; --k) list[k] = list[k - 1];
  list[k] = nb;
  return true;
}

/// The reserved pairs among the kept ones: each one missing takes the place of the least critical
/// kept pair among those that give way most readily (`gives_way`: 0 never, higher first).
template <int N, typename GivesWay>
void keep_reserved(const FixedVector<Neighbour, N>& reserved, FixedVector<Neighbour, kMaxOrcaConstraints>& items,
                   GivesWay gives_way) noexcept {
  for (int r = 0; r < reserved.size(); ++r) {
    const Neighbour& nb = reserved[r];
    bool kept = false;
    for (int k = 0; k < items.size() && !kept; ++k) kept = items[k].sphere == nb.sphere && items[k].other == nb.other;
    if (kept) continue;
    int place = -1, readiness = 0;  // items is full: the pair was crowded out
    for (int k = items.size() - 1; k >= 0; --k) {
      const int g = gives_way(items[k]);
      if (g > readiness) {
        readiness = g;
        place = k;
      }
    }
    if (place < 0) return;
    for (int k = place; k + 1 < items.size(); ++k) items[k] = items[k + 1];
    (void)items.resize(items.size() - 1);
    (void)keep_smallest(items, nb);
  }
}

}  // namespace

void gather_neighbours(const CellModel& model, const CycleSpheres& cycle, int arm, const Lookahead& look,
                       Neighbours& out) noexcept {
  const double tau_s = look.tau_s, margin_m = look.margin_m;
  // The longest window any pair may have: the region's first, cheap test.
  const double widest_s = look.anticipation > 0.0 && look.max_tau_s > tau_s ? look.max_tau_s : tau_s;
  const auto ua = static_cast<unsigned>(arm);
  out.items.clear();
  out.in_region = 0;
  out.tested = 0;
  out.clearance_min_m = 1e9;
  out.nearest_other = -1;
  const double grow = model.speed_margin(arm);
  const FixedVector<Sphere, kMaxSpheresPerArm>& spheres = cycle.arm[ua];
  FixedVector<Neighbour, kBodyRows> body{};
  FixedVector<Neighbour, kMeasuredRows> measured{};  // filled only while a stale peer's spheres are in the cycle
  for (int m = 0; m < spheres.size(); ++m) {
    const Sphere& s = spheres[m];
    const double own_speed = s.velocity_mps.norm() + grow;
    const double a_sphere = sphere_acceleration(look, (s.center_m - model.shoulder(arm)).norm());
    for (int i = 0; i < cycle.others.size(); ++i) {
      const OtherSphere& o = cycle.others[i];
      if (o.source == SphereSource::kArm && o.arm == arm) continue;
      if (o.source == SphereSource::kStatic && model.masked(arm, m, o.index)) continue;
      ++out.tested;
      const bool ahead = anticipated(o);
      // R_m: the pair can meet within its window only if the gap is within the window times their speeds.
      const Eigen::Vector3d p = o.sphere.center_m - s.center_m;
      const double speeds = own_speed + o.speed_mps, radii = s.radius_m + o.sphere.radius_m + margin_m;
      const double distance_sq = p.squaredNorm();
      const double widest = radii + (ahead ? widest_s : tau_s) * speeds;
      if (distance_sq > widest * widest) continue;
      const double distance = std::sqrt(distance_sq);
      const double closing = distance > 0.0 ? (s.velocity_mps - o.sphere.velocity_mps).dot(p) / distance : 0.0;
      const double escape_s = ahead ? escape_time(radii, closing, a_sphere) : 0.0;
      const double window = pair_window(look, ahead, escape_s);
      if (ahead && distance > radii + window * speeds) continue;
      ++out.in_region;
      const double clearance = distance - radii;
      const double key = clearance - window * (closing > 0.0 ? closing : 0.0);
      if (clearance < out.clearance_min_m) {
        out.clearance_min_m = clearance;
        out.nearest_other = i;
      }
      const Neighbour nb{key, clearance, window, escape_s, static_cast<std::int16_t>(m), static_cast<std::int16_t>(i)};
      (void)keep_smallest(out.items, nb);
      if (o.source == SphereSource::kStatic) (void)keep_smallest(body, nb);
      if (cycle.stale_peers && !is_stale_peer(o)) (void)keep_smallest(measured, nb);
    }
  }
  const auto& others = cycle.others;
  // A stale peer's pair gives way first, to either reserve; the body's reserve takes the place of
  // a measured pair only when no stale pair is left.
  keep_reserved(measured, out.items, [&](const Neighbour& nb) { return is_stale_peer(others[nb.other]) ? 1 : 0; });
  keep_reserved(body, out.items, [&](const Neighbour& nb) {
    const OtherSphere& o = others[nb.other];
    return is_stale_peer(o) ? 2 : o.source != SphereSource::kStatic ? 1 : 0;
  });
}

}  // namespace cfk::control
