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
  for (int i = 0; i < inputs.peer_spheres.size(); ++i) {
    const PeerSphere& p = inputs.peer_spheres[i];
    add(p, p.reciprocal, SphereSource::kPeer, -1, i);
  }
  for (int s = 0; s < model.statics().size(); ++s) add(model.statics()[s], false, SphereSource::kStatic, -1, s);
  for (int a = 0; a < model.num_arms(); ++a) {
    const FixedVector<Sphere, kMaxSpheresPerArm>& spheres = cycle.arm[static_cast<unsigned>(a)];
    for (int m = 0; m < spheres.size(); ++m) add(spheres[m], true, SphereSource::kArm, a, m);
  }
}

void gather_neighbours(const CellModel& model, const CycleSpheres& cycle, int arm, double tau_s, double margin_m,
                       Neighbours& out) noexcept {
  const auto ua = static_cast<unsigned>(arm);
  out.items.clear();
  out.in_region = 0;
  out.tested = 0;
  out.clearance_min_m = 1e9;
  out.nearest_other = -1;
  const double grow = model.speed_margin(arm);
  const FixedVector<Sphere, kMaxSpheresPerArm>& spheres = cycle.arm[ua];
  for (int m = 0; m < spheres.size(); ++m) {
    const Sphere& s = spheres[m];
    // R_m: the pair can meet within tau only if the gap is within tau times their speeds.
    const double own_reach = s.radius_m + margin_m + tau_s * (s.velocity_mps.norm() + grow);
    for (int i = 0; i < cycle.others.size(); ++i) {
      const OtherSphere& o = cycle.others[i];
      if (o.source == SphereSource::kArm && o.arm == arm) continue;
      if (o.source == SphereSource::kStatic && model.masked(arm, m, o.index)) continue;
      ++out.tested;
      const Eigen::Vector3d p = o.sphere.center_m - s.center_m;
      const double reach = own_reach + o.sphere.radius_m + tau_s * o.speed_mps;
      const double distance_sq = p.squaredNorm();
      if (distance_sq > reach * reach) continue;
      ++out.in_region;
      const double distance = std::sqrt(distance_sq);
      const double clearance = distance - s.radius_m - o.sphere.radius_m - margin_m;
      const double closing = distance > 0.0 ? (s.velocity_mps - o.sphere.velocity_mps).dot(p) / distance : 0.0;
      const double key = clearance - tau_s * (closing > 0.0 ? closing : 0.0);
      if (clearance < out.clearance_min_m) {
        out.clearance_min_m = clearance;
        out.nearest_other = i;
      }
      // Keep the kMaxOrcaConstraints smallest keys, sorted (insertion from the back).
      // When full, the last (least critical) item makes room.
      if (out.items.full()) {
        if (key >= out.items.back().key_m) continue;
      } else if (!out.items.resize(out.items.size() + 1)) {
        continue;
      }
      int k = out.items.size() - 1;
      for (; k > 0 && out.items[k - 1].key_m > key; --k) out.items[k] = out.items[k - 1];
      out.items[k] = Neighbour{key, clearance, static_cast<std::int16_t>(m), static_cast<std::int16_t>(i)};
    }
  }
}

}  // namespace cfk::control
