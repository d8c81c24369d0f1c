#include "control/cfk_planner.hpp"

#include <cmath>

#include <Eigen/Cholesky>

#include "collision/rvo.hpp"
#include "control/evasion.hpp"
#include "control/paper_planner.hpp"
#include "ik/pose_error.hpp"

namespace cfk::control {
namespace {

/// An evasion, once taken, is reconsidered every cycle for at least this long (s) after it last
/// replaced the step, even when the rows hold again: the arm finishes getting out of the way.
constexpr double kEvasionHold_s = 0.1;

/// A row the step misses by more than this (m/s) counts as violated.
constexpr double kViolated_mps = 1e-6;
/// Coming closer to the target by less than this (m) is no progress (deadlock detection).
constexpr double kProgress_m = 0.002;
/// Nor is anything within this of the target (m): a held pose is not a deadlock.
constexpr double kAtTarget_m = 0.005;

/// The QP's step replaces the brake only when it violates the rows no more than the brake does,
/// up to this (m/s) of rounding.
constexpr double kBrakeTolerance_mps = 1e-9;

constexpr int kSlack = kNumJoints;

/// The braking curve before a position limit plans with this share of the step box's
/// acceleration: the rest lets a joint that runs ahead of the curve get back onto it. A measured
/// joint is a little ahead of its setpoint whenever a servo overshoots; with the whole
/// acceleration in the curve it could only fall further behind and met the limit at speed (HIL
/// cell: 41 rad/s^2 measured as a joint hit its stop).
constexpr double kLimitBrakingShare = 0.75;

/// A constraint's identity from one cycle to the next: the other sphere and this arm's sphere.
std::uint32_t row_key(const OtherSphere& o, int sphere) {
  return (static_cast<std::uint32_t>(o.source) << 30U) | (static_cast<std::uint32_t>(o.arm + 1) << 26U) |
         (static_cast<std::uint32_t>(o.index) << 8U) | static_cast<std::uint32_t>(sphere);
}

/// v capped at length `cap`.
Eigen::Vector3d capped(const Eigen::Vector3d& v, double cap) {
  const double n = v.norm();
  return n > cap ? Eigen::Vector3d(v * (cap / n)) : v;
}

/// The speed at which an error of size e closes: e / T near the goal, sqrt(2 a e) further out (it
/// can still brake at a), never above the cap, and never more than e in one period.
double approach_speed(double e, double T, double a, double cap, double dt) {
  double v = e / T;
  const double brake = std::sqrt(2.0 * a * e);
  if (brake < v) v = brake;
  if (cap < v) v = cap;
  return v * dt < e ? v : e / dt;
}

/// One period's share of closing the error e (a vector) at approach_speed.
Eigen::Vector3d approach(const Eigen::Vector3d& e, double T, double a, double cap, double dt) {
  const double n = e.norm();
  return n > 0.0 ? Eigen::Vector3d(e * (approach_speed(n, T, a, cap, dt) * dt / n)) : Eigen::Vector3d::Zero();
}

}  // namespace

double reciprocal_share(double own_speed_mps, double other_speed_mps) noexcept {
  return (own_speed_mps + kShareSpeed_mps) / (own_speed_mps + other_speed_mps + 2.0 * kShareSpeed_mps);
}

void jerk_bounds(const Parameters& p, const JointVector& qd_last, const JointVector& qd_before, JointVector& lower,
                 JointVector& upper) noexcept {
  const double dt = p.period_s, j = p.cfk.jerk_limit_radps3;
  for (int i = 0; i < kNumJoints; ++i) {
    const double a_last = (qd_last(i) - qd_before(i)) / dt;
    double lo = (qd_last(i) + (a_last - j * dt) * dt) * dt;
    double hi = (qd_last(i) + (a_last + j * dt) * dt) * dt;
    // A joint coming to rest may always stop there, rather than be carried through zero.
    if (qd_last(i) >= 0.0 && hi < 0.0) hi = 0.0;
    if (qd_last(i) <= 0.0 && lo > 0.0) lo = 0.0;
    const double new_lo = lo > lower(i) ? lo : lower(i), new_hi = hi < upper(i) ? hi : upper(i);
    if (new_lo <= new_hi) {  // where the box leaves room for it: never over a position, velocity or acceleration bound
      lower(i) = new_lo;
      upper(i) = new_hi;
    }
  }
}

void braking_step_bounds(const ArmModel& model, const Parameters& p, const JointVector& q, const JointVector& qd_last,
                         JointVector& lower, JointVector& upper) noexcept {
  const double a = p.acceleration_limit_radps2 - p.cfk.acceleration_margin_radps2, dt = p.period_s;
  step_bounds(model, dt, a, q, qd_last, lower, upper);
  const double b = kLimitBrakingShare * a;
  for (int i = 0; i < kNumJoints; ++i) {
    // v' with v'^2 + 2 b dt v' <= 2 b (distance to the limit): after this period's step it can still stop at b.
    const double to_upper = model.upper_rad(i) - q(i), to_lower = q(i) - model.lower_rad(i);
    const double v_up = -b * dt + std::sqrt(b * b * dt * dt + 2.0 * b * (to_upper > 0.0 ? to_upper : 0.0));
    const double v_down = -b * dt + std::sqrt(b * b * dt * dt + 2.0 * b * (to_lower > 0.0 ? to_lower : 0.0));
    // Never tighter than the acceleration limit allows (braking harder is not possible).
    if (v_up * dt < upper(i)) upper(i) = v_up * dt > lower(i) ? v_up * dt : lower(i);
    if (-v_down * dt > lower(i)) lower(i) = -v_down * dt < upper(i) ? -v_down * dt : upper(i);
  }
}

namespace {

using JointMatrix = Eigen::Matrix<double, kNumJoints, kNumJoints>;

/// The task of one cycle as a quadratic in the joint step: 1/2 dq^T H dq + g^T dq (the task part
/// of the objective), the task's own step, the factor of H + reference damping (d - M^-1 H d is
/// d's part in the task's null space), and whether there is a null space to use.
struct TaskTerms {
  JointMatrix H = JointMatrix::Identity();
  JointVector g = JointVector::Zero();
  JointVector dq_ref = JointVector::Zero();  ///< the task's own step: damped least squares, what plain IK would do
  Jacobian6 J = Jacobian6::Zero();
  bool has_null = true;
  Twist error = Twist::Zero();        ///< to where the target was (pose aims)
  Eigen::LLT<JointMatrix> reference;  ///< of J^T W J + reference damping
};

/// The step asked for may change by this many times the approach's acceleration per period: more
/// than the braking profile needs, so the tool, a little behind what is asked, still brakes in time.
constexpr double kRampHeadroom = 2.0;

/// v capped to differ from `from` by at most `change`.
Eigen::Vector3d within_change(const Eigen::Vector3d& v, const Eigen::Vector3d& from, double change) {
  return from + capped(v - from, change);
}

/// The pose aim: the target's own step since the last cycle (feed-forward) and an approach to
/// where the target was (feedback): the tool follows a moving target without lag and closes an
/// error (after avoiding) without overshoot, within the caps; and the step asked for differs from
/// the last one asked for by no more than twice the approach's acceleration, so a target that
/// jumps is approached along the way, not asked for in one period (which the joints' acceleration
/// limits would cut off joint by joint, sending the tool askew). (Measured from what was asked,
/// not from what the tool did: after yielding, the task does not carry the yield on.)
void pose_task(const CfkParameters& c, const ArmData& data, const Aim& aim, CfkMemory& memory, double dt,
               TaskTerms& t) {
  tool_jacobian(data, t.J);
  Twist ff = Twist::Zero();
  Twist fb = pose_error(aim.pose, data.tool);
  if (memory.has_last_pose) {
    ff = pose_error(aim.pose, memory.last_pose);
    fb = pose_error(memory.last_pose, data.tool);
  }
  t.error = fb;
  const double T = c.convergence_time_s;
  const Twist last = memory.last_step;
  Twist xi;
  xi.head<3>() =
      within_change(capped(ff.head<3>() + approach(fb.head<3>(), T, c.task_acceleration_mps2, c.task_speed_mps, dt),
                           c.task_speed_mps * dt),
                    last.head<3>(), kRampHeadroom * c.task_acceleration_mps2 * dt * dt);
  xi.tail<3>() = within_change(
      capped(ff.tail<3>() + approach(fb.tail<3>(), T, c.task_angular_acceleration_radps2, c.task_rate_radps, dt),
             c.task_rate_radps * dt),
      last.tail<3>(), kRampHeadroom * c.task_angular_acceleration_radps2 * dt * dt);
  Twist w2;
  const double wo2 = c.orientation_weight_m * c.orientation_weight_m;
  w2 << 1.0, 1.0, 1.0, wo2, wo2, wo2;
  t.H = t.J.transpose() * w2.asDiagonal() * t.J;
  t.g = -(t.J.transpose() * w2.asDiagonal() * xi);
  JointMatrix M = t.H;
  M.diagonal().array() += c.reference_damping;
  t.reference.compute(M);
  t.dq_ref = t.reference.solve(-t.g);
  memory.last_step = xi;
}

/// Station keeping: a target that has not moved since the last cycle, reached (the goal criterion,
/// 1 cm and 0.05 rad) by an arm at rest with nothing near, is a station, and the posture then is
/// the one to return to; a target that moves more than kStationMove_m or kStationTurn_rad from it,
/// or none, ends it. `disturbed`: a pair is within its window or an escape is active this cycle
/// (the quiet time starts again; it starts from 0 when a station is taken too).
void keep_station(const Aim& aim, const TaskTerms& task, const JointVector& q, const JointVector& qd_last,
                  bool disturbed, double dt, CfkMemory& m) {
  auto near = [](const Pose& a, const Pose& b, double move_m, double turn_rad) {
    return (a.p - b.p).norm() < move_m && Eigen::Quaterniond(a.R).angularDistance(Eigen::Quaterniond(b.R)) < turn_rad;
  };
  if (aim.holding || (m.has_station && !near(aim.pose, m.station_pose, kStationMove_m, kStationTurn_rad)))
    m.has_station = false;
  m.quiet_s = disturbed ? 0.0 : (m.quiet_s < kStationFade_s ? m.quiet_s + dt : m.quiet_s);
  const bool still = m.has_last_pose && near(aim.pose, m.last_pose, kStillMove_m, kStillTurn_rad);
  if (!m.has_station && !aim.holding && !disturbed && still && qd_last.cwiseAbs().maxCoeff() < kStationRest_radps &&
      at_goal(task.error.head<3>().norm(), task.error.tail<3>().norm())) {
    m.has_station = true;
    m.station_pose = aim.pose;
    m.station_posture = q;
    m.quiet_s = 0.0;
  }
}

/// Coming to a stop: every joint's velocity to zero (H = I, g = 0), no null space to use.
void stop_task(TaskTerms& t) {
  t.H.setIdentity();
  t.g.setZero();
  t.dq_ref.setZero();
  t.has_null = false;
}

/// Deadlock detection: the tool has not come closer to where its target was for stall_time while
/// rows bound (the last working set) -> an escape of escape_time. Returns whether it escapes now.
bool escaping(const CfkParameters& c, double error_m, double dt, CfkMemory& memory) {
  if (memory.escape_cycles > 0) {
    --memory.escape_cycles;
    memory.best_error_m = error_m;
    return true;
  }
  if (error_m < memory.best_error_m - kProgress_m || error_m < kAtTarget_m || memory.num_rows == 0) {
    memory.best_error_m = error_m;
    memory.stalled_cycles = 0;
  } else if (++memory.stalled_cycles * dt >= c.stall_time_s) {
    memory.escape_cycles = static_cast<int>(std::lround(c.escape_time_s / dt));
    memory.stalled_cycles = 0;
  }
  return false;
}

/// The anticipation of one kept pair (its window is the neighbour pass's): kappa, rising from
/// orca_rate to 1 as its time to contact falls from its window to its escape time; and whether it
/// is the threat (the pair that will touch, soonest by time to contact less escape time).
double anticipate(const Neighbour& nb, const Sphere& s, const OtherSphere& o, const Eigen::Vector3d& v_rel,
                  const CfkParameters& c, Threat& threat) {
  double kappa = c.orca_rate;
  if (!(nb.escape_s > 0.0)) return kappa;
  const double radii = s.radius_m + o.sphere.radius_m + c.margin_m;
  const Approach ap = pair_approach(o.sphere.center_m - s.center_m, v_rel, radii);
  if (ap.time_to_contact_s < nb.tau_s) {
    const double span = nb.tau_s - nb.escape_s > 1e-9 ? nb.tau_s - nb.escape_s : 1e-9;
    const double urgency = (nb.tau_s - ap.time_to_contact_s) / span;
    kappa += (1.0 - kappa) * (urgency > 1.0 ? 1.0 : urgency);
  }
  const double margin_s = ap.time_to_contact_s - nb.escape_s;
  if (ap.miss_m < radii && (!threat.valid || margin_s < threat.time_to_contact_s - threat.escape_s)) {
    threat.valid = true;
    threat.sphere = nb.sphere;
    threat.across = ap.across;
    const double speed = v_rel.norm();
    threat.along = speed > 1e-6 ? Eigen::Vector3d(-v_rel / speed) : Eigen::Vector3d(-ap.across);
    threat.time_to_contact_s = ap.time_to_contact_s;
    threat.escape_s = nb.escape_s;
  }
  return kappa;
}

/// The step box: the braking-aware position, velocity and acceleration bounds of the joint step
/// (`lower`, `upper`: what safety allows, the brake stays within them), and within them the
/// jerk-limited box the QP and its step keep to (`lower_smooth`, `upper_smooth`).
struct StepBox {
  JointVector lower, upper, lower_smooth, upper_smooth;
};

/// Evasion (control::evade) when the rows cannot hold or an evasion is under way: the search if
/// this arm may run it this cycle, else the evasion under way goes on. Replaces `dq` when it
/// evades; returns whether it searched.
bool evade_if_needed(const CellModel& model, const CycleSpheres& cycle, int arm, const Neighbours& neighbours,
                     const Threat& threat, const JointVector& q, const JointVector& qd_last, const StepBox& box,
                     bool rows_fail, bool may_search, CfkMemory& memory, JointVector& dq, ArmDiagnostics& diag) {
  // Every evasive step within the jerk-limited box, like the QP's. Unbounded in jerk (safety
  // first, until 2026-12-21), a manoeuvre chosen afresh in successive cycles swung the commanded
  // acceleration between +8 and -6 rad/s^2 from one period to the next (hil.cell in CI: ODE's
  // joint overshot to 9.7 rad/s^2, the bound being 8.8). Bounded only when it switches manoeuvre:
  // 20 and 8 contact episodes at seeds 7 and 2026 against 14 and 9, not kept (README, "The cfk planner").
  const JointVector &lower = box.lower_smooth, &upper = box.upper_smooth;
  const double dt = model.parameters().period_s;
  const bool wants_search = threat.valid && (rows_fail || memory.evasion_cycles > 0);
  memory.wants_search = wants_search;
  if (!wants_search) {
    memory.evasion = Commitment{};
    memory.evasion_cycles = 0;
    return false;
  }
  if (!may_search) {
    // Another arm has the search this cycle: this one goes on with its evasion, if it has one.
    if (memory.evasion.active) {
      dq = committed_step(model.parameters(), memory.evasion, qd_last, lower, upper);
      diag.evading = true;
      diag.manoeuvre = static_cast<std::uint8_t>(memory.evasion.manoeuvre);
    }
    return false;
  }
  const Evasion ev = evade(model, cycle, arm, neighbours, threat, q, qd_last, dq, lower, upper, memory.evasion);
  diag.searched = true;
  memory.evasion = ev.commitment;
  if (ev.evade) {
    dq = ev.dq;
    diag.evading = true;
    diag.manoeuvre = static_cast<std::uint8_t>(ev.commitment.manoeuvre);
    memory.evasion_cycles = static_cast<int>(std::lround(kEvasionHold_s / dt));
  } else if (memory.evasion_cycles > 0) {
    --memory.evasion_cycles;
  }
  return true;
}

StepBox step_box(const CellModel& model, int arm, const JointVector& q, const JointVector& qd_last,
                 const CfkMemory& memory) {
  const Parameters& p = model.parameters();
  StepBox b;
  braking_step_bounds(model.arm(arm), p, q, qd_last, b.lower, b.upper);
  b.lower_smooth = b.lower;
  b.upper_smooth = b.upper;
  jerk_bounds(p, qd_last, memory.qd_before, b.lower_smooth, b.upper_smooth);
  return b;
}

/// The objective: the task, close to the task's own step (what deviating to avoid costs, w_dev),
/// close to the last step (smoothness, w_a), and the rows' common violation (slack: rho, rho_1)
/// first of all; the box on the joints, the slack non-negative. Returns the joints' linear term,
/// which the null-space turns still change.
JointVector set_objective(const CfkParameters& c, const TaskTerms& task, const JointVector& dq_last, const StepBox& box,
                          qp::Problem& qp) {
  JointMatrix H = task.H;
  H.diagonal().array() += c.smoothness_weight + c.deviation_weight;
  qp.H.setZero();
  qp.H.topLeftCorner<kNumJoints, kNumJoints>() = H;
  qp.H(kSlack, kSlack) = c.slack_weight;
  qp.g(kSlack) = c.slack_linear;
  qp.lower.head<kNumJoints>() = box.lower_smooth;
  qp.upper.head<kNumJoints>() = box.upper_smooth;
  qp.lower(kSlack) = 0.0;
  return task.g - c.smoothness_weight * dq_last - c.deviation_weight * task.dq_ref;
}

/// What the rows leave for the rest of the cycle besides the QP's own a and b.
struct RowTerms {
  std::array<double, kMaxOrcaConstraints>
      psi_base{};  ///< psi - n . v_m: the first-order psi of a step is this + a . dq
  std::array<std::uint32_t, kMaxOrcaConstraints> keys{};  ///< each row's identity (row_key)
  double unavoidable_mps = 0.0;                           ///< what rows no joint of the arm can move ask for
  JointVector away = JointVector::Zero();   ///< the joint directions that separate what bound the step last cycle
  JointVector clear = JointVector::Zero();  ///< ... that separate the near pairs, weighed by how near
  Threat threat;                            ///< the anticipated pair that will touch soonest after its escape time
};

/// ORCA's half-space of one neighbour pair in the sphere's velocity (firmware/DESIGN.md §2): the
/// velocity obstacle of window tau, this arm's share (all of it against what does not avoid,
/// reciprocal_share() against what does) of kappa x the correction. A pair already within the
/// margin separates at penetration / tau along the line of centres instead (ORCA would leave
/// within one period, metres per period, far beyond any joint's reach).
HalfSpace pair_half_space(const CfkParameters& c, const Neighbour& nb, const Sphere& s, const OtherSphere& o,
                          double kappa, double dt, VelocityObstacle& vo) {
  const Eigen::Vector3d v_rel = s.velocity_mps - o.sphere.velocity_mps;
  vo =
      velocity_obstacle(s.center_m, s.radius_m, o.sphere.center_m, o.sphere.radius_m + c.margin_m, v_rel, nb.tau_s, dt);
  if (vo.overlapping) {
    const Eigen::Vector3d apart = s.center_m - o.sphere.center_m;
    const double distance = apart.norm();
    vo.normal = distance > 0.0 ? Eigen::Vector3d(apart / distance) : Eigen::Vector3d::UnitZ();
    // (At tau, not the pair's longer window: a pair already touching separates as fast as any.)
    const double speed = (s.radius_m + o.sphere.radius_m + c.margin_m - distance) / c.tau_s;
    vo.omega = (speed - vo.normal.dot(v_rel)) * vo.normal;
  }
  HalfSpace h = orca_half_space(vo, s.velocity_mps,
                                (o.reciprocal ? reciprocal_share(s.velocity_mps.norm(), o.speed_mps) : 1.0) * kappa);
  // A stale peer's sphere is where the peer may be, grown by 3 m/s x its age, not where it is:
  // overlapping it says nothing of a contact, and fleeing it at speed drove the arm into whatever
  // else was near (its own torso). Such a pair asks for no motion away: only none deeper.
  if (vo.overlapping && is_stale_peer(o) && h.offset > 0.0) h.offset = 0.0;
  return h;
}

/// The rows: ORCA's half-space of every kept neighbour pair through its sphere's position
/// Jacobian, n . (J_m dq) / dt >= b with the slack; a pair no joint moves is left out and its
/// demand kept as unavoidable. Rows of last cycle's working set are preferred in the warm start.
void add_rows(const CellModel& model, const CycleSpheres& cycle, int arm, const Neighbours& neighbours,
              const CfkMemory& memory, double dt, qp::Problem& qp, RowTerms& terms, ArmDiagnostics& diag) {
  const CfkParameters& c = model.parameters().cfk;
  const auto ua = static_cast<unsigned>(arm);
  const ArmData& data = cycle.kinematics[ua];
  int rows = 0;
  for (const Neighbour& nb : neighbours.items) {
    const Sphere& s = cycle.arm[ua][nb.sphere];
    const OtherSphere& o = cycle.others[nb.other];
    const double kappa = anticipate(nb, s, o, s.velocity_mps - o.sphere.velocity_mps, c, terms.threat);
    VelocityObstacle vo;
    const HalfSpace h = pair_half_space(c, nb, s, o, kappa, dt, vo);
    // n . (J_m dq) / dt, with J_m's column i = axis_i x (o_m - origin_i): n . (a x r) = a . (r x n).
    const int body = model.arm_sphere(arm, nb.sphere).body;
    qp::Vector& row = qp.a[static_cast<unsigned>(rows)];
    row.setZero();
    for (int i = 0; i <= body; ++i) {
      const auto ui = static_cast<unsigned>(i);
      row(i) = data.axis[ui].dot((s.center_m - data.body[ui].p).cross(h.normal)) / dt;
    }
    if (!(row.squaredNorm() > 1e-18)) {
      // A sphere no joint moves (on the first axis): nothing the step does changes this pair. It is
      // left out of the QP, and counted as a violation when it asks for one.
      if (h.offset > terms.unavoidable_mps) terms.unavoidable_mps = h.offset;
      ++diag.unavoidable_rows;
      continue;
    }
    if (nb.clearance_m < c.clearance_distance_m) {
      terms.clear +=
          ((c.clearance_distance_m - nb.clearance_m) / c.clearance_distance_m) * row.head<kNumJoints>().normalized();
    }
    const auto ur = static_cast<unsigned>(rows);
    row(kSlack) = 1.0;
    qp.b[ur] = h.offset;
    terms.psi_base[ur] = vo.psi - h.normal.dot(s.velocity_mps);
    terms.keys[ur] = row_key(o, nb.sphere);
    for (int w = 0; w < memory.num_rows; ++w) {
      if (memory.rows[static_cast<unsigned>(w)] == terms.keys[ur]) {
        qp.preferred[ur] = true;
        terms.away += row.head<kNumJoints>().normalized();
      }
    }
    ++rows;
  }
  qp.rows = rows;
  for (int j = 0; j < 2 * qp::kVariables; ++j)
    qp.preferred[static_cast<unsigned>(qp::kMaxRows + j)] = memory.bounds[static_cast<unsigned>(j)];
}

/// The redundancy: the reference step also turns the arm in the task's null space (the tool stays
/// where it is) away from what is near, at up to clearance_rate (Maciejewski and Klein's null-space
/// obstacle avoidance); escaping a deadlock, away from what bound it at escape_rate; quiet again at
/// a station, back towards the posture the arm reached it in (the redundancy a yield used is
/// given back), faded in. Each turn is scaled by its direction's own length, so a direction the
/// null space barely reaches turns the arm barely (and the turn fades in and out with it, no jump).
void turn_in_null_space(const CfkParameters& c, const TaskTerms& task, const RowTerms& terms, bool escape,
                        const JointVector& q, const CfkMemory& memory, double dt, JointVector& g) {
  if (!task.has_null) return;
  auto turn = [&](const JointVector& direction, double rate_radps) {
    const JointVector null_part = direction - task.reference.solve(task.H * direction);
    g -= c.deviation_weight * (rate_radps * dt / direction.norm()) * null_part;
  };
  const double nearness = terms.clear.norm();
  if (nearness > 0.0) turn(terms.clear, c.clearance_rate_radps * (nearness < 1.0 ? nearness : 1.0));
  if (escape && terms.away.squaredNorm() > 0.0) turn(terms.away, c.escape_rate_radps);
  const JointVector home = memory.station_posture - q;
  const double distance = home.norm();
  if (memory.has_station && memory.quiet_s > 0.0 && distance > 0.0 && c.station_rate_radps > 0.0) {
    const double rate = c.station_gain * distance, fade = memory.quiet_s / kStationFade_s;
    turn(home, (rate < c.station_rate_radps ? rate : c.station_rate_radps) * (fade < 1.0 ? fade : 1.0));
  }
}

/// How far a step misses the rows (m/s; the slack left out).
double violation(const qp::Problem& qp, const JointVector& step) {
  double worst = 0.0;
  for (int r = 0; r < qp.rows; ++r) {
    const double miss = qp.b[static_cast<unsigned>(r)] - qp.a[static_cast<unsigned>(r)].head<kNumJoints>().dot(step);
    if (miss > worst) worst = miss;
  }
  return worst;
}

/// The QP's step, within the smooth box, unless it misses the rows by more than the hardest brake
/// the acceleration limit allows (not bound by the jerk limit: safety first) or the QP failed: then
/// that brake.
JointVector choose_step(const qp::Problem& qp, const qp::Solution& sol, const StepBox& box, ArmDiagnostics& diag) {
  JointVector brake = JointVector::Zero().cwiseMax(box.lower).cwiseMin(box.upper);
  if (sol.status == qp::Status::kOptimal || sol.status == qp::Status::kIterationCap) {
    JointVector step = sol.x.head<kNumJoints>().cwiseMax(box.lower_smooth).cwiseMin(box.upper_smooth);
    if (violation(qp, step) <= violation(qp, brake) + kBrakeTolerance_mps) return step;
  }
  diag.braked = true;
  return brake;
}

/// The working set, remembered by identity for the next cycle's warm start.
void remember_working_set(const qp::Problem& qp, const qp::Solution& sol, const RowTerms& terms, CfkMemory& memory) {
  memory.num_rows = 0;
  for (int r = 0; r < qp.rows; ++r) {
    if (sol.in_working_set[static_cast<unsigned>(r)] && memory.num_rows < qp::kVariables) {
      memory.rows[static_cast<unsigned>(memory.num_rows++)] = terms.keys[static_cast<unsigned>(r)];
    }
  }
  for (int j = 0; j < 2 * qp::kVariables; ++j)
    memory.bounds[static_cast<unsigned>(j)] = sol.in_working_set[static_cast<unsigned>(qp::kMaxRows + j)];
}

/// Diagnostics of the step taken: the rows it binds or misses, psi to first order, its violation;
/// returns whether a row binds.
bool diagnose_rows(const qp::Problem& qp, const qp::Solution& sol, const RowTerms& terms, const JointVector& dq,
                   ArmDiagnostics& diag) {
  diag.pairs = qp.rows;
  double psi_min = kNoPairPsi_mps;
  bool binding = false;
  for (int r = 0; r < qp.rows; ++r) {
    const qp::Vector& row = qp.a[static_cast<unsigned>(r)];
    const double n_dot_v = row.head<kNumJoints>().dot(dq);
    if (qp.b[static_cast<unsigned>(r)] - n_dot_v > kViolated_mps) ++diag.violations;
    if (sol.multiplier[static_cast<unsigned>(r)] > 0.0) {
      ++diag.active_rows;
      binding = true;
    }
    const double psi = terms.psi_base[static_cast<unsigned>(r)] + n_dot_v;
    if (psi < psi_min) psi_min = psi;
  }
  diag.psi_min_mps = psi_min;
  const double v_dq = violation(qp, dq);
  diag.violation_mps = v_dq > terms.unavoidable_mps ? v_dq : terms.unavoidable_mps;
  return binding;
}

}  // namespace

bool plan_cfk(const CellModel& model, const CycleSpheres& cycle, int arm, const JointVector& q,
              const JointVector& qd_last, const Aim& aim, bool may_search, CfkMemory& memory, ArmOutput& out) noexcept {
  const Parameters& p = model.parameters();
  const CfkParameters& c = p.cfk;
  const double dt = p.period_s;
  const ArmData& data = cycle.kinematics[static_cast<unsigned>(arm)];
  ArmDiagnostics& diag = out.diagnostics;
  diag = ArmDiagnostics{};

  // The task: the tool's target, or (no usable target) where the arm held.
  TaskTerms task;
  if (aim.stopping) {
    stop_task(task);
    memory.last_step.setZero();
  } else {
    pose_task(c, data, aim, memory, dt, task);
  }
  const bool escape = !aim.stopping && escaping(c, task.error.head<3>().norm(), dt, memory);
  const StepBox box = step_box(model, arm, q, qd_last, memory);

  qp::Problem qp;
  JointVector g = set_objective(c, task, qd_last * dt, box, qp);
  Neighbours neighbours;
  gather_neighbours(model, cycle, arm, lookahead(p), neighbours);
  RowTerms terms;
  add_rows(model, cycle, arm, neighbours, memory, dt, qp, terms, diag);
  keep_station(aim, task, q, qd_last, qp.rows > 0 || escape, dt, memory);
  turn_in_null_space(c, task, terms, escape, q, memory, dt, g);
  qp.g.head<kNumJoints>() = g;

  const qp::Solution sol = qp::solve(qp);
  diag.qp_status = sol.status;
  diag.qp_iterations = sol.iterations;
  JointVector dq = choose_step(qp, sol, box, diag);
  // Evasion: when the rows cannot hold (or an evasion is under way).
  const bool searched = evade_if_needed(model, cycle, arm, neighbours, terms.threat, q, qd_last, box,
                                        violation(qp, dq) > kViolated_mps, may_search, memory, dq, diag);
  remember_working_set(qp, sol, terms, memory);

  const bool binding = diagnose_rows(qp, sol, terms, dq, diag);
  diag.clearance_m = neighbours.clearance_min_m;
  if (neighbours.nearest_other >= 0) {
    const OtherSphere& o = cycle.others[neighbours.nearest_other];
    diag.nearest_source = o.source;
    diag.nearest_index = o.source == SphereSource::kArm ? o.arm : o.index;
  }
  diag.tracking_error =
      aim.stopping ? 0.0 : pose_error_max_component(aim.pose, pose_error(aim.pose, data.tool) - task.J * dq);
  diag.escaping = escape;

  memory.qd_before = qd_last;
  memory.has_last_pose = !aim.stopping;
  memory.last_pose = aim.pose;
  out.q_cmd_rad = q + dq;
  out.qd_cmd_radps = dq / dt;
  if (diag.violation_mps > kViolated_mps) {
    out.status = ArmStatus::kUnsafe;
  } else if (aim.holding) {
    out.status = ArmStatus::kHolding;
  } else {
    out.status = binding || diag.braked ? ArmStatus::kAvoiding : ArmStatus::kTracking;
  }
  return searched;
}

}  // namespace cfk::control
