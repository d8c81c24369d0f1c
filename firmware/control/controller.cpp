#include "control/controller.hpp"

#include <cmath>

#include "collision/rvo.hpp"
#include "generated/baxter_model.hpp"
#include "ik/pose_error.hpp"

namespace cfk::control {
namespace {

/// Added to a particle's fitness per unit of pose error when its IK did not converge.
constexpr double kIkFailurePenalty = 100.0;
/// A target this much beyond the arm's reach (m) is refused as out of the workspace.
constexpr double kReachMargin_m = 0.01;
/// Speed margin (m/s) added to a sphere's measured speed when culling ORCA pairs by R_m.
constexpr double kConstraintSpeedMargin_mps = 1.0;

bool finite_parameters(const Parameters& p) {
  return std::isfinite(p.period_s) && p.period_s > 0.0 && std::isfinite(p.tau_s) && p.tau_s > 0.0 &&
         p.particles >= 1 && p.particles <= kMaxParticles && p.pso_iterations >= 0 &&
         p.pso_iterations <= kMaxPsoIterations && std::isfinite(p.alpha) && std::isfinite(p.beta) &&
         p.lambda.allFinite() && std::isfinite(p.epsilon_mps) && std::isfinite(p.margin_m) && p.margin_m >= 0.0 && std::isfinite(p.c1) && std::isfinite(p.c2) &&
         std::isfinite(p.seed_spread_rad) && p.seed_spread_rad >= 0.0 && std::isfinite(p.acceleration_limit_radps2) &&
         p.acceleration_limit_radps2 > 0.0 && p.ik_iterations >= 2 && p.ik_iterations <= kMaxIkIterations &&
         std::isfinite(p.tracking_weight);
}


/// A measured sphere (obstacle or peer) that cannot be a body: non-finite, absurd radius or speed.
InputFault sphere_fault(const Eigen::Vector3d& center, double radius, const Eigen::Vector3d& velocity) {
  if (!center.allFinite() || !velocity.allFinite() || !std::isfinite(radius)) return InputFault::kObstacleNonFinite;
  if (!(radius > 0.0 && radius <= kMaxObstacleRadius_m)) return InputFault::kObstacleRadius;
  if (velocity.norm() > kMaxObstacleSpeed_mps) return InputFault::kObstacleSpeed;
  return InputFault::kNone;
}

}  // namespace

SetupStatus Controller::configure(const Setup& setup) noexcept {
  configured_ = false;
  if (setup.num_robots < 1 || setup.num_robots > kMaxRobots) return SetupStatus::kBadRobotCount;
  if (!finite_parameters(setup.parameters)) return SetupStatus::kBadParameters;
  setup_ = setup;
  num_arms_ = kArmsPerRobot * setup.num_robots;
  spheres_ = setup.parameters.spheres == SphereModel::kPaper ? &generated::kBaxterSpheresPaper
                                                             : &generated::kBaxterSpheresTight;
  num_statics_ = 0;
  for (int r = 0; r < setup.num_robots; ++r) {
    const Pose& base = setup.robot_base[static_cast<unsigned>(r)];
    if (!base.R.allFinite() || !base.p.allFinite()) return SetupStatus::kBadParameters;
    for (int side = 0; side < kArmsPerRobot; ++side) {
      ArmModel& model = models_[static_cast<unsigned>(kArmsPerRobot * r + side)];
      if (make_arm_model(generated::kBaxter.arms[static_cast<unsigned>(side)], model) != ModelStatus::kOk) {
        return SetupStatus::kBadModel;
      }
      model.mount = base * model.mount;
      // Reach: the shoulder (joint 0's origin) to the tool can be no longer than the chain's links.
      const auto ua = static_cast<unsigned>(kArmsPerRobot * r + side);
      shoulder_[ua] = (model.mount * model.origin[0]).p;
      double reach = model.tool.p.norm();
      for (int k = 1; k < kNumJoints; ++k) reach += model.origin[static_cast<unsigned>(k)].p.norm();
      reach_m_[ua] = reach;
    }
    for (int s = 0; s < spheres_->num_static_spheres; ++s) {
      const SphereTable& t = spheres_->static_spheres[static_cast<unsigned>(s)];
      WorldSphere& w = statics_[static_cast<unsigned>(num_statics_)];
      w.center_m = transform_point(base, vector_from_table(t.center_m));
      w.radius_m = t.radius_m;
      w.velocity_mps.setZero();
      static_robot_[static_cast<unsigned>(num_statics_)] = r;
      ++num_statics_;
    }
  }
  for (auto& qd : last_qd_) qd.setZero();
  cycle_ = 0;
  configured_ = true;
  return SetupStatus::kOk;
}

int Controller::arm_spheres(int arm, const JointVector& q, WorldSphere* out) const noexcept {
  ArmData data;
  forward_kinematics(models_[static_cast<unsigned>(arm)], data, q);
  const int side = arm % kArmsPerRobot;
  const int n = spheres_->num_arm_spheres[static_cast<unsigned>(side)];
  for (int m = 0; m < n; ++m) {
    const SphereTable& t = spheres_->arm_spheres[static_cast<unsigned>(side)][static_cast<unsigned>(m)];
    out[m].center_m = transform_point(data.body[static_cast<unsigned>(t.body)], vector_from_table(t.center_m));
    out[m].radius_m = t.radius_m;
    out[m].velocity_mps.setZero();
  }
  return n;
}

int Controller::planned_spheres(WorldSphere* out, int capacity) const noexcept {
  const double dt = setup_.parameters.period_s;
  int n = 0;
  for (int a = 0; a < num_arms_; ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (!is_planned_[ua]) continue;
    for (int m = 0; m < num_spheres_[ua] && n < capacity; ++m) {
      const WorldSphere& p = planned_[ua][static_cast<unsigned>(m)];
      out[n] = p;
      out[n].center_m = p.center_m + p.velocity_mps * dt;  // the sphere at the commanded setpoint
      ++n;
    }
  }
  return n;
}

int Controller::static_spheres(const WorldSphere** out) const noexcept {
  *out = statics_.data();
  return num_statics_;
}

bool Controller::masked(int arm, int sphere, int static_index) const noexcept {
  const int side = arm % kArmsPerRobot;
  const SphereTable& sphere_table = spheres_->arm_spheres[static_cast<unsigned>(side)][static_cast<unsigned>(sphere)];
  // A sphere on the first joint's axis never moves: against a base-fixed body it cannot start a
  // collision, and its own clearance to the torso it is mounted on is not the planner's to fix.
  if (sphere_table.body == 0 &&
      models_[static_cast<unsigned>(arm)].axis[0].cross(vector_from_table(sphere_table.center_m)).norm() < 1e-12) {
    return true;
  }
  const int robot = arm / kArmsPerRobot;
  if (static_robot_[static_cast<unsigned>(static_index)] != robot) return false;
  const int local = static_index - robot * spheres_->num_static_spheres;
  const SphereTable& t =
      spheres_->arm_spheres[static_cast<unsigned>(arm % kArmsPerRobot)][static_cast<unsigned>(sphere)];
  return ((t.static_mask >> local) & 1u) != 0u;
}

void Controller::step_bounds(int arm, const JointVector& q, JointVector& lower, JointVector& upper) const noexcept {
  const ArmModel& model = models_[static_cast<unsigned>(arm)];
  const Parameters& p = setup_.parameters;
  const double dt = p.period_s;
  const JointVector& qd = last_qd_[static_cast<unsigned>(arm)];
  for (int i = 0; i < kNumJoints; ++i) {
    const double v_max = model.velocity_limit_radps(i);
    const double dv = p.acceleration_limit_radps2 * dt;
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

void Controller::evaluate(int arm, const Inputs& inputs, const Pose& target, const JointVector& q_current,
                          const JointVector& q_ik, const JointVector& q_step, Candidate& c) const noexcept {
  const Parameters& p = setup_.parameters;
  const auto ua = static_cast<unsigned>(arm);
  const ArmModel& model = models_[ua];
  ArmData data;
  forward_kinematics(model, data, q_step);
  const int side = arm % kArmsPerRobot;
  c.q_step = q_step;
  c.violation = 0.0;
  c.psi_sum = 0.0;
  c.psi_min = 1e300;
  c.violations = 0;
  c.pairs = 0;

  auto pair = [&](const Eigen::Vector3d& o_m, double r_m, const Eigen::Vector3d& v_m, const WorldSphere& other) {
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
      c.violation += p.epsilon_mps - vo.psi;  // DESIGN §2: penalise max(0, eps - psi)
    }
  };

  for (int m = 0; m < num_spheres_[ua]; ++m) {
    const SphereTable& t = spheres_->arm_spheres[static_cast<unsigned>(side)][static_cast<unsigned>(m)];
    const WorldSphere& now = now_[ua][static_cast<unsigned>(m)];
    // DESIGN §2: a candidate's sphere velocity is its displacement over one period.
    const Eigen::Vector3d v_m =
        (transform_point(data.body[static_cast<unsigned>(t.body)], vector_from_table(t.center_m)) - now.center_m) / p.period_s;
    for (int o = 0; o < inputs.num_obstacles; ++o) {
      const Obstacle& ob = inputs.obstacles[static_cast<unsigned>(o)];
      pair(now.center_m, now.radius_m, v_m, WorldSphere{ob.center_m, ob.radius_m, ob.velocity_mps});
    }
    for (int k = 0; k < inputs.num_peer_spheres; ++k) {
      const PeerSphere& ps = inputs.peer_spheres[static_cast<unsigned>(k)];
      pair(now.center_m, now.radius_m, v_m, WorldSphere{ps.center_m, ps.radius_m, ps.velocity_mps});
    }
    for (int s = 0; s < num_statics_; ++s) {
      if (!masked(arm, m, s)) pair(now.center_m, now.radius_m, v_m, statics_[static_cast<unsigned>(s)]);
    }
    for (int b = 0; b < num_arms_; ++b) {
      if (b == arm) continue;
      const auto ub = static_cast<unsigned>(b);
      for (int n = 0; n < num_spheres_[ub]; ++n) {
        pair(now.center_m, now.radius_m, v_m, is_planned_[ub] ? planned_[ub][static_cast<unsigned>(n)] : now_[ub][static_cast<unsigned>(n)]);
      }
    }
  }
  if (c.pairs == 0) c.psi_min = 0.0;
  c.tracking_error = pose_error_max_component(target, pose_error(target, data.tool));
  // Eq. 12 and 14 on the IK solution; the cfk planner also weighs the pose error its step leaves.
  const double E = (p.lambda.array() * (q_ik - q_current).array().abs()).sum();
  c.fitness = p.alpha * c.violation + p.beta * E;
  if (p.planner == Planner::kCfk) c.fitness += p.tracking_weight * c.tracking_error;
}

int Controller::build_constraints(int arm, const Inputs& inputs, StepConstraint* out) const noexcept {
  const Parameters& p = setup_.parameters;
  const auto ua = static_cast<unsigned>(arm);
  const int side = arm % kArmsPerRobot;
  // The most critical pairs (smallest psi) are kept; a fixed array sorted by insertion.
  struct Entry {
    double psi;
    int sphere;
    HalfSpace h;
  };
  std::array<Entry, kMaxOrcaConstraints> kept;
  int count = 0;
  auto consider = [&](int m, const WorldSphere& now, const WorldSphere& other, double share) {
    const double r_A = other.radius_m + p.margin_m;
    if (!in_neighbour_region(now.center_m, now.radius_m, now.velocity_mps.norm() + kConstraintSpeedMargin_mps,
                             other.center_m, r_A, other.velocity_mps.norm(), p.tau_s)) {
      return;
    }
    const VelocityObstacle vo = velocity_obstacle(now.center_m, now.radius_m, other.center_m, r_A,
                                                  now.velocity_mps - other.velocity_mps, p.tau_s, p.period_s);
    if (count == kMaxOrcaConstraints && vo.psi >= kept[static_cast<unsigned>(count - 1)].psi) return;
    int i = count < kMaxOrcaConstraints ? count++ : count - 1;
    for (; i > 0 && kept[static_cast<unsigned>(i - 1)].psi > vo.psi; --i) kept[static_cast<unsigned>(i)] = kept[static_cast<unsigned>(i - 1)];
    kept[static_cast<unsigned>(i)] = Entry{vo.psi, m, orca_half_space(vo, now.velocity_mps, share)};
  };
  for (int m = 0; m < num_spheres_[ua]; ++m) {
    const WorldSphere& now = now_[ua][static_cast<unsigned>(m)];
    for (int o = 0; o < inputs.num_obstacles; ++o) {
      const Obstacle& ob = inputs.obstacles[static_cast<unsigned>(o)];
      consider(m, now, WorldSphere{ob.center_m, ob.radius_m, ob.velocity_mps}, 1.0);
    }
    for (int k = 0; k < inputs.num_peer_spheres; ++k) {
      const PeerSphere& ps = inputs.peer_spheres[static_cast<unsigned>(k)];
      consider(m, now, WorldSphere{ps.center_m, ps.radius_m, ps.velocity_mps}, ps.reciprocal ? 0.5 : 1.0);
    }
    for (int s = 0; s < num_statics_; ++s) {
      if (!masked(arm, m, s)) consider(m, now, statics_[static_cast<unsigned>(s)], 1.0);
    }
    for (int b = 0; b < num_arms_; ++b) {
      if (b == arm) continue;
      const auto ub = static_cast<unsigned>(b);
      for (int n = 0; n < num_spheres_[ub]; ++n) {
        if (is_planned_[ub]) {
          consider(m, now, planned_[ub][static_cast<unsigned>(n)], 1.0);
        } else {
          consider(m, now, now_[ub][static_cast<unsigned>(n)], 0.5);
        }
      }
    }
  }
  // n . v_m' >= offset with v_m' = J_m dq / dt, J_m at the current joints.
  ArmData data;
  forward_kinematics(models_[ua], data, current_q_[ua]);
  for (int k = 0; k < count; ++k) {
    const Entry& e = kept[static_cast<unsigned>(k)];
    const SphereTable& t = spheres_->arm_spheres[static_cast<unsigned>(side)][static_cast<unsigned>(e.sphere)];
    Jacobian3 J;
    if (point_jacobian(data, t.body, vector_from_table(t.center_m), J) != KinematicsStatus::kOk) J.setZero();
    out[k].row = (e.h.normal.transpose() * J).transpose() / p.period_s;
    out[k].offset = e.h.offset;
  }
  return count;
}

void Controller::hold_arm(int arm, const JointVector& q, ArmStatus status, ArmOutput& out) noexcept {
  const auto ua = static_cast<unsigned>(arm);
  const ArmModel& model = models_[ua];
  const Parameters& p = setup_.parameters;
  const double dv = p.acceleration_limit_radps2 * p.period_s;
  JointVector qd = last_qd_[ua];
  for (int i = 0; i < kNumJoints; ++i) qd(i) = qd(i) > dv ? qd(i) - dv : (qd(i) < -dv ? qd(i) + dv : 0.0);
  out.q_cmd_rad = (q + qd * p.period_s).cwiseMax(model.lower_rad).cwiseMin(model.upper_rad);
  out.qd_cmd_radps = (out.q_cmd_rad - q) / p.period_s;
  out.status = status;
  out.diagnostics = ArmDiagnostics{};
  last_qd_[ua] = out.qd_cmd_radps;
}

void Controller::plan_arm(int arm, const Inputs& inputs, ArmOutput& out) noexcept {
  const auto ua = static_cast<unsigned>(arm);
  const ArmModel& model = models_[ua];
  const Parameters& p = setup_.parameters;
  const JointVector q = current_q_[ua];
  const ik::Target& target = inputs.arms[ua].target;
  const Pose target_pose{target.orientation.toRotationMatrix(), target.position_m};

  JointVector lower, upper;
  step_bounds(arm, q, lower, upper);
  std::array<StepConstraint, kMaxOrcaConstraints> constraints;
  const int num_constraints = p.planner == Planner::kCfk ? build_constraints(arm, inputs, constraints.data()) : 0;

  Random rng(p.random_seed ^ (0x9E3779B97F4A7C15ull * (cycle_ * kMaxArms + ua + 1)));
  Swarm swarm;
  swarm.reset(model, q, p.particles, p.seed_spread_rad, rng);
  ArmDiagnostics& diag = out.diagnostics;
  diag = ArmDiagnostics{};
  Candidate best{};
  bool have_best = false;
  bool first_was_safe = false;

  auto evaluate_particle = [&](int i) {
    ik::Options options;
    options.max_iterations = p.ik_iterations;
    options.random_seed = rng.next();
    const ik::Result r = ik::solve(model, target, swarm.position(i), options);
    diag.ik_iterations += r.iterations;
    ++diag.evaluations;
    const JointVector desired = r.q - q;
    const JointVector dq = p.planner == Planner::kPaper
                               ? JointVector(desired.cwiseMax(lower).cwiseMin(upper))
                               : project_step(desired, lower, upper, constraints.data(), num_constraints);
    Candidate c;
    evaluate(arm, inputs, target_pose, q, r.q, q + dq, c);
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
  first_was_safe = best.violations == 0;
  diag.psi_sum[0] = best.psi_sum;
  if (!first_was_safe) {
    for (int i = 1; i < swarm.size(); ++i) evaluate_particle(i);
    diag.psi_sum[0] = best.psi_sum;
    for (int t = 0; t < p.pso_iterations && best.violations > 0; ++t) {
      swarm.update(model, p.c1, p.c2, rng);
      for (int i = 0; i < swarm.size(); ++i) evaluate_particle(i);
      ++diag.pso_iterations;
      diag.psi_sum[static_cast<unsigned>(t + 1)] = best.psi_sum;
    }
  }

  // cfk planner: when no candidate is free of violations, the hardest brake the limits allow is one
  // more candidate, taken when it violates less (slowing down beats guessing). Not in the paper's
  // method, so not in its planner.
  if (best.violations > 0 && p.planner == Planner::kCfk) {
    Candidate brake;
    const JointVector stop = JointVector::Zero().cwiseMax(lower).cwiseMin(upper);
    evaluate(arm, inputs, target_pose, q, q, q + stop, brake);
    ++diag.evaluations;
    if (brake.violation < best.violation) best = brake;
  }

  const JointVector dq = best.q_step - q;
  out.q_cmd_rad = best.q_step;
  out.qd_cmd_radps = dq / p.period_s;
  out.status = best.violations > 0 ? ArmStatus::kUnsafe : (first_was_safe ? ArmStatus::kTracking : ArmStatus::kAvoiding);
  diag.psi_min_mps = best.psi_min;
  diag.violations = best.violations;
  diag.pairs = best.pairs;
  diag.tracking_error = best.tracking_error;
  last_qd_[ua] = out.qd_cmd_radps;
}

InputFault Controller::target_fault(int arm, const ik::Target& target) const noexcept {
  if (!ik::valid_target(target)) return InputFault::kBadTarget;
  const auto ua = static_cast<unsigned>(arm);
  if ((target.position_m - shoulder_[ua]).norm() > reach_m_[ua] + kReachMargin_m) return InputFault::kTargetOutOfReach;
  for (int s = 0; s < num_statics_; ++s) {
    const WorldSphere& w = statics_[static_cast<unsigned>(s)];
    if ((target.position_m - w.center_m).norm() < w.radius_m) return InputFault::kTargetInStaticBody;
  }
  return InputFault::kNone;
}

void Controller::step(const Inputs& inputs, Outputs& outputs) noexcept {
  if (!configured_) {
    for (auto& arm : outputs.arms) arm = ArmOutput{};
    return;
  }
  ++cycle_;
  const Parameters& p = setup_.parameters;
  InputFault obstacle_fault = inputs.num_obstacles >= 0 && inputs.num_obstacles <= kMaxObstacles ? InputFault::kNone
                                                                                                   : InputFault::kBadObstacleCount;
  for (int o = 0; obstacle_fault == InputFault::kNone && o < inputs.num_obstacles; ++o) {
    const Obstacle& ob = inputs.obstacles[static_cast<unsigned>(o)];
    obstacle_fault = sphere_fault(ob.center_m, ob.radius_m, ob.velocity_mps);
  }
  if (obstacle_fault == InputFault::kNone && (inputs.num_peer_spheres < 0 || inputs.num_peer_spheres > kMaxPeerSpheres)) {
    obstacle_fault = InputFault::kBadPeerSphere;
  }
  for (int k = 0; obstacle_fault == InputFault::kNone && k < inputs.num_peer_spheres; ++k) {
    const PeerSphere& ps = inputs.peer_spheres[static_cast<unsigned>(k)];
    if (sphere_fault(ps.center_m, ps.radius_m, ps.velocity_mps) != InputFault::kNone) obstacle_fault = InputFault::kBadPeerSphere;
  }

  // Every arm's spheres now: positions from the measured joints, velocities J_m qd.
  for (int a = 0; a < num_arms_; ++a) {
    const auto ua = static_cast<unsigned>(a);
    const ArmInput& in = inputs.arms[ua];
    is_planned_[ua] = false;
    joints_valid_[ua] = in.q_rad.allFinite() && in.qd_radps.allFinite();
    if (!plans_arm(a) || !joints_valid_[ua]) {
      num_spheres_[ua] = 0;
      continue;
    }
    current_q_[ua] = in.q_rad.cwiseMax(models_[ua].lower_rad).cwiseMin(models_[ua].upper_rad);
    ArmData data;
    forward_kinematics(models_[ua], data, current_q_[ua]);
    const int side = a % kArmsPerRobot;
    num_spheres_[ua] = spheres_->num_arm_spheres[static_cast<unsigned>(side)];
    for (int m = 0; m < num_spheres_[ua]; ++m) {
      const SphereTable& t = spheres_->arm_spheres[static_cast<unsigned>(side)][static_cast<unsigned>(m)];
      Jacobian3 J;
      if (point_jacobian(data, t.body, vector_from_table(t.center_m), J) != KinematicsStatus::kOk) J.setZero();
      WorldSphere& w = now_[ua][static_cast<unsigned>(m)];
      w.center_m = transform_point(data.body[static_cast<unsigned>(t.body)], vector_from_table(t.center_m));
      w.radius_m = t.radius_m;
      w.velocity_mps = J * in.qd_radps;
    }
  }

  for (int a = 0; a < num_arms_; ++a) {
    const auto ua = static_cast<unsigned>(a);
    const ArmInput& in = inputs.arms[ua];
    ArmOutput& out = outputs.arms[ua];
    if (!plans_arm(a)) {
      // Another controller's arm: nothing to command here (its spheres came in as peer spheres).
      out = ArmOutput{};
      out.q_cmd_rad = joint_midpoint(models_[ua]);
      continue;
    }
    if (!joints_valid_[ua]) {
      // No trustworthy joint reading: repeat the last command, at rest.
      out.q_cmd_rad = last_q_cmd_valid_[ua] ? last_q_cmd_[ua] : joint_midpoint(models_[ua]);
      out.qd_cmd_radps.setZero();
      out.status = ArmStatus::kInvalidInput;
      out.diagnostics = ArmDiagnostics{};
      out.diagnostics.input_fault = InputFault::kNonFiniteJoints;
      last_qd_[ua].setZero();
      continue;
    }
    const InputFault fault = obstacle_fault != InputFault::kNone ? obstacle_fault
                             : in.has_target                     ? target_fault(a, in.target)
                                                                 : InputFault::kNone;
    if (fault != InputFault::kNone) {
      hold_arm(a, current_q_[ua], ArmStatus::kInvalidInput, out);
      out.diagnostics.input_fault = fault;
    } else if (!in.has_target) {
      hold_arm(a, current_q_[ua], ArmStatus::kHolding, out);
    } else {
      plan_arm(a, inputs, out);
    }
    if (!out.q_cmd_rad.allFinite() || !out.qd_cmd_radps.allFinite()) {
      hold_arm(a, current_q_[ua], ArmStatus::kInvalidInput, out);
      out.diagnostics.input_fault = InputFault::kNonFiniteOutput;
    }
    last_q_cmd_[ua] = out.q_cmd_rad;
    last_q_cmd_valid_[ua] = true;

    // This arm's plan is now known to the arms after it.
    WorldSphere at_setpoint[kMaxSpheresPerArm];
    const int n = arm_spheres(a, out.q_cmd_rad, at_setpoint);
    for (int m = 0; m < n; ++m) {
      WorldSphere& w = planned_[ua][static_cast<unsigned>(m)];
      w = now_[ua][static_cast<unsigned>(m)];
      w.velocity_mps = (at_setpoint[m].center_m - w.center_m) / p.period_s;
    }
    is_planned_[ua] = true;
  }
}

}  // namespace cfk::control
