#include "control/evasion.hpp"

#include <array>
#include <cmath>

#include <Eigen/Cholesky>

namespace cfk::control {
namespace {

/// Damping of the pseudo-inverses that turn a sphere's direction into joint velocities.
constexpr double kDamping = 1e-4;
/// The manoeuvres are run this long past the threat's time to contact (s), and at least kMinHorizon_s.
constexpr double kPastContact_s = 0.2;
constexpr double kMinHorizon_s = 0.3;

/// A manoeuvre: each joint turns from v0 to `target` (rad/s) at its own acceleration, all of them
/// arriving together (a straight line in joint-velocity space), the fastest at the box's limit.
struct Profile {
  JointVector target = JointVector::Zero();
  JointVector acceleration = JointVector::Zero();  ///< rad/s^2, >= 0
};

Profile toward(const JointVector& v0, const JointVector& target, double a_max, bool each_at_limit) {
  Profile p;
  p.target = target;
  const JointVector change = (target - v0).cwiseAbs();
  const double largest = change.maxCoeff();
  if (!(largest > 0.0)) return p;
  p.acceleration = each_at_limit ? JointVector::Constant(a_max) : JointVector(change * (a_max / largest));
  return p;
}

/// The step (rad) of one period dt: each joint's velocity changed toward its target by at most its
/// acceleration x dt, held over the period (so the commanded velocity, step / dt, changes at the
/// profile's acceleration, as the step box counts it).
JointVector first_step(const Profile& p, const JointVector& v0, double dt) {
  JointVector dq;
  for (int i = 0; i < kNumJoints; ++i) {
    const double change = p.target(i) - v0(i), most = p.acceleration(i) * dt;
    dq(i) = (v0(i) + (change > most ? most : (change < -most ? -most : change))) * dt;
  }
  return dq;
}

/// The joint motion (rad) after t of a profile from v0.
JointVector displacement(const Profile& p, const JointVector& v0, double t) {
  JointVector dq;
  for (int i = 0; i < kNumJoints; ++i) {
    const double change = p.target(i) - v0(i), a = p.acceleration(i);
    const double ramp = a > 0.0 ? std::abs(change) / a : 0.0;  // time to reach the target velocity
    const double s = change >= 0.0 ? 1.0 : -1.0;
    if (t <= ramp) {
      dq(i) = v0(i) * t + 0.5 * s * a * t * t;
    } else {
      dq(i) = v0(i) * ramp + 0.5 * s * a * ramp * ramp + p.target(i) * (t - ramp);
    }
  }
  return dq;
}

/// The velocity (rad/s) that moves a point of Jacobian J along unit u, its fastest joint at its
/// limit; `tool` (optional): only in the null space of that tool Jacobian (the tool stays).
JointVector joint_direction(const Jacobian3& J, const Eigen::Vector3d& u, const JointVector& v_max,
                            const Jacobian6* tool) {
  Eigen::Matrix3d JJt = J * J.transpose();
  JJt.diagonal().array() += kDamping;
  JointVector d = J.transpose() * JJt.llt().solve(u);
  if (tool != nullptr) {
    Eigen::Matrix<double, 6, 6> TTt = (*tool) * tool->transpose();
    TTt.diagonal().array() += kDamping;
    d -= tool->transpose() * TTt.llt().solve((*tool) * d);
  }
  double scale = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    const double r = std::abs(d(i)) / v_max(i);
    if (r > scale) scale = r;
  }
  return scale > 1e-9 ? JointVector(d / scale) : JointVector::Zero();
}

/// Distance from the origin to the segment a-b.
double segment_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  double u = l2 > 0.0 ? -a.dot(ab) / l2 : 0.0;
  u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
  return (a + u * ab).norm();
}

}  // namespace

const char* to_string(Manoeuvre m) noexcept {
  switch (m) {
    case Manoeuvre::kPlan:
      return "plan";
    case Manoeuvre::kBrake:
      return "brake";
    case Manoeuvre::kAcross:
      return "across";
    case Manoeuvre::kAcrossBack:
      return "across_back";
    case Manoeuvre::kSideways:
      return "sideways";
    case Manoeuvre::kSidewaysBack:
      return "sideways_back";
    case Manoeuvre::kBack:
      return "back";
    case Manoeuvre::kAcrossTool:
      return "across_tool";
    case Manoeuvre::kCommitted:
      return "committed";
  }
  return "?";
}

JointVector committed_step(const Parameters& p, const Commitment& committed, const JointVector& qd_last,
                           const JointVector& lower, const JointVector& upper) noexcept {
  const Profile prof =
      toward(qd_last, committed.target_radps, p.acceleration_limit_radps2 - p.cfk.acceleration_margin_radps2, false);
  return first_step(prof, qd_last, p.period_s).cwiseMax(lower).cwiseMin(upper);
}

namespace {

/// The position Jacobian of a point on `body`; zero for a body the kinematics does not know
/// (never, with the generated tables): such a point does not move.
Jacobian3 point_jacobian_or_zero(const ArmData& data, int body, const Eigen::Vector3d& point) noexcept {
  Jacobian3 J;
  if (point_jacobian_world(data, body, point, J) != KinematicsStatus::kOk) J.setZero();
  return J;
}

/// The checked pairs: the most critical of the kept neighbours; the arm's spheres they involve,
/// with their Jacobians.
struct Checked {
  int pairs = 0;
  std::array<bool, kMaxSpheresPerArm> used{};
  std::array<Jacobian3, kMaxSpheresPerArm> J;
};

Checked checked_pairs(const CellModel& model, const CycleSpheres& cycle, int arm,
                      const Neighbours& neighbours) noexcept {
  const auto ua = static_cast<unsigned>(arm);
  const FixedVector<Sphere, kMaxSpheresPerArm>& spheres = cycle.arm[ua];
  Checked ch;
  ch.pairs = neighbours.items.size() < kEvasionPairs ? neighbours.items.size() : kEvasionPairs;
  for (int k = 0; k < ch.pairs; ++k) ch.used[static_cast<unsigned>(neighbours.items[k].sphere)] = true;
  for (int m = 0; m < spheres.size(); ++m) {
    if (ch.used[static_cast<unsigned>(m)])
      ch.J[static_cast<unsigned>(m)] =
          point_jacobian_or_zero(cycle.kinematics[ua], model.arm_sphere(arm, m).body, spheres[m].center_m);
  }
  return ch;
}

/// The manoeuvres' velocity profiles: the plan's step, braking, the threatened sphere across its
/// line of approach either way, sideways either way, back along it, across with the tool kept,
/// the evasion under way.
std::array<Profile, kNumManoeuvres> manoeuvre_profiles(const CellModel& model, const CycleSpheres& cycle, int arm,
                                                       const Threat& threat, const JointVector& qd_last,
                                                       const JointVector& dq_plan, const Commitment& committed,
                                                       double a_max) noexcept {
  const double dt = model.parameters().period_s;
  const auto ua = static_cast<unsigned>(arm);
  const ArmData& data = cycle.kinematics[ua];
  const JointVector& v_max = model.arm(arm).velocity_limit_radps;
  std::array<Profile, kNumManoeuvres> profiles;
  profiles[static_cast<unsigned>(Manoeuvre::kPlan)] = toward(qd_last, dq_plan / dt, a_max, true);
  profiles[static_cast<unsigned>(Manoeuvre::kBrake)] = toward(qd_last, JointVector::Zero(), a_max, true);
  const Jacobian3 Jt =
      point_jacobian_or_zero(data, model.arm_sphere(arm, threat.sphere).body, cycle.arm[ua][threat.sphere].center_m);
  const Eigen::Vector3d sideways = threat.along.cross(threat.across);
  Jacobian6 tool;
  tool_jacobian(data, tool);
  const Eigen::Vector3d directions[] = {threat.across, -threat.across, sideways, -sideways, threat.along};
  for (int k = 0; k < 5; ++k) {
    profiles[static_cast<unsigned>(Manoeuvre::kAcross) + static_cast<unsigned>(k)] =
        toward(qd_last, joint_direction(Jt, directions[k], v_max, nullptr), a_max, false);
  }
  profiles[static_cast<unsigned>(Manoeuvre::kAcrossTool)] =
      toward(qd_last, joint_direction(Jt, threat.across, v_max, &tool), a_max, false);
  profiles[static_cast<unsigned>(Manoeuvre::kCommitted)] = toward(qd_last, committed.target_radps, a_max, false);
  return profiles;
}

/// One manoeuvre run forward to `horizon`: the arm's spheres at the samples (the last by forward
/// kinematics, the ones before to first order through their Jacobians: most of a manoeuvre's cost
/// is its forward kinematics), everything else at its velocity; the smallest gap of the checked
/// pairs over the horizon, each pair's relative path piecewise linear between the samples.
double manoeuvre_clearance(const CellModel& model, const CycleSpheres& cycle, int arm, const Neighbours& neighbours,
                           const Checked& ch, const Profile& prof, const JointVector& q, const JointVector& qd_last,
                           double horizon) noexcept {
  const auto ua = static_cast<unsigned>(arm);
  const FixedVector<Sphere, kMaxSpheresPerArm>& spheres = cycle.arm[ua];
  const ArmModel& arm_model = model.arm(arm);
  // The relative position of each checked pair at each sample (sample 0: now).
  std::array<std::array<Eigen::Vector3d, kEvasionSamples + 1>, kEvasionPairs> rel;
  for (int n = 0; n < ch.pairs; ++n) {
    const Neighbour& nb = neighbours.items[n];
    rel[static_cast<unsigned>(n)][0] = spheres[nb.sphere].center_m - cycle.others[nb.other].sphere.center_m;
  }
  for (int smp = 1; smp <= kEvasionSamples; ++smp) {
    const double t = horizon * smp / kEvasionSamples;
    // Within the position limits: a joint that would pass one stops there.
    const JointVector qt =
        (q + displacement(prof, qd_last, t)).cwiseMax(arm_model.lower_rad).cwiseMin(arm_model.upper_rad);
    std::array<Eigen::Vector3d, kMaxSpheresPerArm> centre;
    if (smp == kEvasionSamples) {
      ArmData at;
      forward_kinematics(arm_model, at, qt);
      for (int m = 0; m < spheres.size(); ++m) {
        if (!ch.used[static_cast<unsigned>(m)]) continue;
        const SphereTable& table = model.arm_sphere(arm, m);
        centre[static_cast<unsigned>(m)] =
            transform_point(at.body[static_cast<unsigned>(table.body)], vector_from_table(table.center_m));
      }
    } else {
      const JointVector dq = qt - q;
      for (int m = 0; m < spheres.size(); ++m) {
        if (ch.used[static_cast<unsigned>(m)])
          centre[static_cast<unsigned>(m)] = spheres[m].center_m + ch.J[static_cast<unsigned>(m)] * dq;
      }
    }
    for (int n = 0; n < ch.pairs; ++n) {
      const Neighbour& nb = neighbours.items[n];
      const OtherSphere& o = cycle.others[nb.other];
      rel[static_cast<unsigned>(n)][static_cast<unsigned>(smp)] =
          centre[static_cast<unsigned>(nb.sphere)] - (o.sphere.center_m + o.sphere.velocity_mps * t);
    }
  }
  const double margin = model.parameters().cfk.margin_m;
  double worst = 1e9;
  for (int n = 0; n < ch.pairs; ++n) {
    const Neighbour& nb = neighbours.items[n];
    const double radii = spheres[nb.sphere].radius_m + cycle.others[nb.other].sphere.radius_m + margin;
    for (int smp = 1; smp <= kEvasionSamples; ++smp) {
      const double gap = segment_distance(rel[static_cast<unsigned>(n)][static_cast<unsigned>(smp) - 1],
                                          rel[static_cast<unsigned>(n)][static_cast<unsigned>(smp)]) -
                         radii;
      if (gap < worst) worst = gap;
    }
  }
  return worst;
}

}  // namespace

Evasion evade(const CellModel& model, const CycleSpheres& cycle, int arm, const Neighbours& neighbours,
              const Threat& threat, const JointVector& q, const JointVector& qd_last, const JointVector& dq_plan,
              const JointVector& lower, const JointVector& upper, const Commitment& committed) noexcept {
  const Parameters& p = model.parameters();
  const CfkParameters& c = p.cfk;
  const double a_max = p.acceleration_limit_radps2 - c.acceleration_margin_radps2;
  const Checked ch = checked_pairs(model, cycle, arm, neighbours);
  const std::array<Profile, kNumManoeuvres> profiles =
      manoeuvre_profiles(model, cycle, arm, threat, qd_last, dq_plan, committed, a_max);

  // Each run forward to past the threat's time to contact (within the horizon's bounds).
  double horizon = threat.time_to_contact_s + kPastContact_s;
  if (horizon > c.evasion_horizon_s) horizon = c.evasion_horizon_s;
  if (horizon < kMinHorizon_s) horizon = kMinHorizon_s;
  std::array<double, kNumManoeuvres> score{};
  for (int k = 0; k < kNumManoeuvres; ++k) {
    const bool none = k == static_cast<int>(Manoeuvre::kCommitted) && !committed.active;
    score[static_cast<unsigned>(k)] =
        none ? -1e9
             : manoeuvre_clearance(model, cycle, arm, neighbours, ch, profiles[static_cast<unsigned>(k)], q, qd_last,
                                   horizon);
  }

  // The best: the evasion under way unless another is better by the gain; the plan unless an
  // evasion is better than it by the gain.
  Evasion out;
  int best = committed.active ? static_cast<int>(Manoeuvre::kCommitted) : 0;
  for (int k = 0; k < kNumManoeuvres; ++k) {
    if (score[static_cast<unsigned>(k)] > score[static_cast<unsigned>(best)] + c.evasion_gain_m) best = k;
  }
  out.manoeuvre = static_cast<Manoeuvre>(best);
  out.clearance_m = score[static_cast<unsigned>(best)];
  out.plan_clearance_m = score[0];
  out.evade = best != 0 && out.clearance_m > out.plan_clearance_m + c.evasion_gain_m;
  if (out.evade) {
    const Profile& prof = profiles[static_cast<unsigned>(best)];
    out.dq = first_step(prof, qd_last, p.period_s).cwiseMax(lower).cwiseMin(upper);
    out.commitment.active = true;
    out.commitment.manoeuvre = best == static_cast<int>(Manoeuvre::kCommitted) ? committed.manoeuvre : out.manoeuvre;
    out.commitment.target_radps = prof.target;
  } else {
    out.dq = dq_plan;
  }
  return out;
}

}  // namespace cfk::control
