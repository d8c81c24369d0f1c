#include "control/paper_planner.hpp"

#include "collision/rvo.hpp"
#include "ik/pose_error.hpp"
#include "pso/pso.hpp"

namespace cfk::control {
namespace {

/// Added to a particle's fitness per unit of pose error when its IK did not converge.
constexpr double kIkFailurePenalty = 100.0;

struct Candidate {
  JointVector q_step;
  double fitness;
  double violation;
  double psi_sum;
  double psi_min;
  int violations;
  int pairs;
  double tracking_error;
};

/// Eq. 12-14 for the step to `q_step` (from the IK solution `q_ik`): every pair of one of the arm's
/// spheres (at the current joints, moving at its displacement over one period, firmware/DESIGN.md §2) and a
/// sphere inside R_m.
void evaluate(const CellModel& model, const CycleSpheres& cycle, const PlannedSpheres& planned, int arm,
              const Pose& target, const JointVector& q_current, const JointVector& q_ik, const JointVector& q_step,
              Candidate& c) noexcept {
  const Parameters& p = model.parameters();
  const auto ua = static_cast<unsigned>(arm);
  ArmData data;
  forward_kinematics(model.arm(arm), data, q_step);
  c.q_step = q_step;
  c.violation = 0.0;
  c.psi_sum = 0.0;
  c.psi_min = kNoPairPsi_mps;
  c.violations = 0;
  c.pairs = 0;

  auto pair = [&](const Eigen::Vector3d& o_m, double r_m, const Eigen::Vector3d& v_m, const Sphere& other) {
    const double r_A = other.radius_m + p.margin_m;
    if (!in_neighbour_region(o_m, r_m, v_m.norm(), other.center_m, r_A, other.velocity_mps.norm(), p.tau_s)) {
      return;
    }
    const VelocityObstacle vo =
        velocity_obstacle(o_m, r_m, other.center_m, r_A, v_m - other.velocity_mps, p.tau_s, p.period_s);
    ++c.pairs;
    c.psi_sum += vo.psi;
    if (vo.psi < c.psi_min) c.psi_min = vo.psi;
    if (vo.psi < p.epsilon_mps) {
      ++c.violations;
      c.violation += p.epsilon_mps - vo.psi;  // firmware/DESIGN.md §2: penalise max(0, eps - psi)
    }
  };

  for (int m = 0; m < cycle.arm[ua].size(); ++m) {
    const SphereTable& t = model.arm_sphere(arm, m);
    const Sphere& now = cycle.arm[ua][m];
    // firmware/DESIGN.md §2: a candidate's sphere velocity is its displacement over one period.
    const Eigen::Vector3d v_m =
        (transform_point(data.body[static_cast<unsigned>(t.body)], vector_from_table(t.center_m)) - now.center_m) /
        p.period_s;
    for (const OtherSphere& o : cycle.others) {
      switch (o.source) {
        case SphereSource::kStatic:
          if (!model.masked(arm, m, o.index)) pair(now.center_m, now.radius_m, v_m, o.sphere);
          break;
        case SphereSource::kArm: {
          if (o.arm == arm) break;
          const auto ub = static_cast<unsigned>(o.arm);
          pair(now.center_m, now.radius_m, v_m,
               planned.planned[ub] ? planned.arm[ub][static_cast<unsigned>(o.index)] : o.sphere);
          break;
        }
        default:
          pair(now.center_m, now.radius_m, v_m, o.sphere);
          break;
      }
    }
  }
  c.tracking_error = pose_error_max_component(target, pose_error(target, data.tool));
  // Eq. 12 and 14 on the IK solution.
  const double E = (p.lambda.array() * (q_ik - q_current).array().abs()).sum();
  c.fitness = p.alpha * c.violation + p.beta * E;
}

}  // namespace

void step_bounds(const ArmModel& model, double dt, double acceleration_radps2, const JointVector& q,
                 const JointVector& qd, JointVector& lower, JointVector& upper) noexcept {
  for (int i = 0; i < kNumJoints; ++i) {
    const double v_max = model.velocity_limit_radps(i);
    const double dv = acceleration_radps2 * dt;
    double lo = model.lower_rad(i) - q(i);
    double hi = model.upper_rad(i) - q(i);
    const double v_lo = (qd(i) - dv > -v_max ? qd(i) - dv : -v_max) * dt;
    const double v_hi = (qd(i) + dv < v_max ? qd(i) + dv : v_max) * dt;
    lo = lo > v_lo ? lo : v_lo;
    hi = hi < v_hi ? hi : v_hi;
    if (lo > hi) {
      // Moving too fast toward a limit to respect both: the position limit wins.
      const double keep = qd(i) * dt;
      const double limit_lo = model.lower_rad(i) - q(i);
      const double limit_hi = model.upper_rad(i) - q(i);
      lo = hi = keep < limit_lo ? limit_lo : (keep > limit_hi ? limit_hi : keep);
    }
    lower(i) = lo;
    upper(i) = hi;
  }
}

void plan_paper(const CellModel& model, const CycleSpheres& cycle, const PlannedSpheres& planned, const Inputs& inputs,
                int arm, const JointVector& q, const JointVector& qd_last, std::uint64_t cycle_number,
                ArmOutput& out) noexcept {
  const auto ua = static_cast<unsigned>(arm);
  const ArmModel& arm_model = model.arm(arm);
  const Parameters& p = model.parameters();
  const ik::Target& target = inputs.arms[ua].target;
  const Pose target_pose{target.orientation.toRotationMatrix(), target.position_m};

  JointVector lower, upper;
  step_bounds(arm_model, p.period_s, p.acceleration_limit_radps2, q, qd_last, lower, upper);

  // Each arm's stream per cycle: arms 0..5 as they were first drawn (cycle x 6 + arm + 1), later
  // ones in the high bits, so the streams do not depend on the build's capacity (CFK_MAX_ROBOTS:
  // the host and the Cortex-M7 draw the same numbers).
  const std::uint64_t stream = cycle_number * 6U + ua % 6U + 1U + (static_cast<std::uint64_t>(ua / 6U) << 58U);
  Random rng(p.random_seed ^ (0x9E3779B97F4A7C15ull * stream));
  Swarm swarm;
  swarm.reset(arm_model, q, p.particles, p.seed_spread_rad, rng);
  ArmDiagnostics& diag = out.diagnostics;
  diag = ArmDiagnostics{};
  Candidate best{};
  bool have_best = false;

  auto evaluate_particle = [&](int i) {
    ik::Options options;
    options.max_iterations = p.ik_iterations;
    options.random_seed = rng.next();
    const ik::Result r = ik::solve(arm_model, target, swarm.position(i), options);
    diag.ik_iterations += r.iterations;
    ++diag.evaluations;
    const JointVector dq = (r.q - q).cwiseMax(lower).cwiseMin(upper);
    Candidate c;
    evaluate(model, cycle, planned, arm, target_pose, q, r.q, q + dq, c);
    if (r.status != ik::Status::kSolved) c.fitness += kIkFailurePenalty * r.error;
    swarm.report(i, c.fitness, c.q_step);
    if (!have_best || c.fitness < best.fitness) {
      best = c;
      have_best = true;
    }
  };

  // Algorithm 1 with its early exit: the current joints seed particle 0; if its solution
  // violates nothing, no swarm is needed.
  evaluate_particle(0);
  const bool first_was_safe = best.violations == 0;
  diag.psi_sum[0] = best.psi_sum;
  if (!first_was_safe) {
    for (int i = 1; i < swarm.size(); ++i) evaluate_particle(i);
    diag.psi_sum[0] = best.psi_sum;
    for (int t = 0; t < p.pso_iterations && best.violations > 0; ++t) {
      swarm.update(arm_model, p.c1, p.c2, rng);
      for (int i = 0; i < swarm.size(); ++i) evaluate_particle(i);
      ++diag.pso_iterations;
      diag.psi_sum[static_cast<unsigned>(t + 1)] = best.psi_sum;
    }
  }

  out.q_cmd_rad = best.q_step;
  out.qd_cmd_radps = (best.q_step - q) / p.period_s;
  out.status =
      best.violations > 0 ? ArmStatus::kUnsafe : (first_was_safe ? ArmStatus::kTracking : ArmStatus::kAvoiding);
  diag.psi_min_mps = best.psi_min;
  diag.violations = best.violations;
  diag.pairs = best.pairs;
  diag.tracking_error = best.tracking_error;
}

}  // namespace cfk::control
