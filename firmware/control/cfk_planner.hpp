#pragma once

#include <array>
#include <cstdint>

#include "control/cell_model.hpp"
#include "control/evasion.hpp"
#include "control/neighbours.hpp"
#include "control/types.hpp"
#include "ik/pose_error.hpp"
#include "qp/dual_qp.hpp"

namespace cfk::control {

/// What an arm of the cfk planner aims at this cycle: its tool target; or, with no usable target,
/// first to stop (each joint's velocity to zero, still yielding), then the tool pose where it
/// came to rest: it holds that pose, yields, and returns to it.
struct Aim {
  Pose pose{};            ///< world frame
  bool holding = false;   ///< no usable target (status kHolding)
  bool stopping = false;  ///< holding, and not yet at rest: the pose is not used
};

/// What the cfk planner keeps of an arm from one cycle to the next: the QP's last working set,
/// by the identity of each constraint (which sphere pair, which bound), for the warm start.
struct CfkMemory {
  std::array<std::uint32_t, qp::kVariables> rows{};
  int num_rows = 0;
  std::array<bool, std::size_t{2} * qp::kVariables> bounds{};
  bool has_last_pose = false;  ///< the last cycle's target (for the target's own motion, the feed-forward)
  Pose last_pose{};
  Twist last_step = Twist::Zero();  ///< the tool step the task asked for last cycle
  JointVector qd_before =
      JointVector::Zero();  ///< the velocity commanded the cycle before the last (for the jerk bound)
  // Deadlock (CfkParameters::stall_time_s): the closest the tool has come to where its target was,
  // how long since it last came closer while rows bound, and how long the escape still runs.
  double best_error_m = 0.0;
  int stalled_cycles = 0;
  int escape_cycles = 0;
  // Evasion: the one under way, and how long it is still reconsidered.
  Commitment evasion{};
  int evasion_cycles = 0;
  bool wants_search = false;  ///< it wanted to search for a manoeuvre last cycle (Controller grants one arm a cycle)
  // Holding (no usable target): where the arm came to rest, which it holds and returns to after
  // yielding; until it is at rest it stops (holding false).
  bool holding = false;
  Pose hold_pose{};
  // Station keeping (CfkParameters::station_rate): the target the arm reached and stays at, the
  // posture it reached it in, how long no collision row (nor an escape) has been active.
  bool has_station = false;
  Pose station_pose{};
  JointVector station_posture = JointVector::Zero();
  double quiet_s = 0.0;
};

/// A station is kept while its target moves less than these; it fades back in over kStationFade_s.
inline constexpr double kStationMove_m = 1e-3;
inline constexpr double kStationTurn_rad = 1e-2;
inline constexpr double kStationFade_s = 1.0;
/// A station is taken only where the target has moved less than these since the last cycle (it
/// stands still) and every joint is slower than kStationRest_radps (the arm has come to rest).
inline constexpr double kStillMove_m = 1e-6;
inline constexpr double kStillTurn_rad = 1e-6;
inline constexpr double kStationRest_radps = 1e-3;

/// The cfk planner (firmware/DESIGN.md §2, "beyond the paper") for one arm: one convex QP over the joint step
/// dq (and one slack s >= 0), solved by qp::solve warm-started from the last working set:
///
///   minimise   1/2 |W (J dq - xi)|^2 + 1/2 w_dev |dq - dq_ref|^2 + 1/2 w_a |dq - dq_last|^2
///              + 1/2 rho s^2 + rho_1 s
///   subject to the step box: position, velocity and acceleration limits (less acceleration_margin),
///              braking before a position limit, the jerk limit where the box leaves room;
///              (n_k^T J_k / dt) dq + s >= n_k . (v_k + kappa share_k omega_k)   for each kept neighbour k.
///
/// The task: xi is the target's own step (feed-forward) plus the approach to where it was,
/// min(e/T, sqrt(2 a e), cap) per axis group, changing by at most twice a per period; W weighs
/// orientation by orientation_weight. dq_ref is the task's own step (damped least squares: what
/// plain IK would do), so w_dev prices what avoiding costs and damps the null space; the null-space
/// terms (near pairs, a deadlock's escape) turn dq_ref without moving the tool. An arm without a
/// usable target first stops (every joint to zero velocity), then holds the tool pose where it
/// came to rest. The rows: ORCA's half-space of one sphere pair (velocity obstacle over tau with
/// the margin; omega to its boundary, or separation at penetration / tau when already within the
/// margin; this arm's share: all of it against what does not avoid, reciprocal_share() against
/// what does; kappa = orca_rate) through the sphere's position Jacobian; a pair no joint can move
/// is left out and counted. The slack is the rows' common violation: rho >> the other weights
/// and rho_1 > 0 make the QP minimise it first and keep it exactly 0 while the rows can hold. The
/// step is sent only when it violates the rows no more than the hardest brake the acceleration
/// limit allows; otherwise that brake is sent. `q`: the measured joints (clamped), `qd_last`: the
/// last commanded velocity. Work: one neighbour pass, at most kMaxOrcaConstraints velocity
/// obstacles and rows, two 7x7 factorisations, one QP of at most qp::kMaxIterations changes.
/// `may_search`: this arm may run the evasion search this cycle (one arm a cycle does, so the
/// cycle's work stays bounded); one that may not and has an evasion under way goes on with it.
/// Returns whether it searched.
bool plan_cfk(const CellModel& model, const CycleSpheres& cycle, int arm, const JointVector& q,
              const JointVector& qd_last, const Aim& aim, bool may_search, CfkMemory& memory, ArmOutput& out) noexcept;

/// Speed (m/s) that weighs as much as a sphere at rest when reciprocal agents split the avoidance.
inline constexpr double kShareSpeed_mps = 0.05;

/// This arm's share of the avoidance against a reciprocal agent (another arm of this controller,
/// a fresh peer; against anything else it takes all of it): ORCA's u/2, weighed by speed,
/// (|v| + v0) / (|v| + |v_o| + 2 v0). The faster mover of the pair takes the larger part; two
/// agents computing it from the same speeds take parts that add up to 1, and one at rest (holding
/// its goal) is not pushed about by one passing.
[[nodiscard]] double reciprocal_share(double own_speed_mps, double other_speed_mps) noexcept;

/// The jerk bound on a step box (rad per period): each joint's acceleration changes by at most
/// CfkParameters::jerk_limit per second from the last one ((qd_last - qd_before) / dt), where the box
/// leaves room for it; a joint coming to rest may always stop.
void jerk_bounds(const Parameters& p, const JointVector& qd_last, const JointVector& qd_before, JointVector& lower,
                 JointVector& upper) noexcept;

/// The cfk planner's step box: step_bounds() at the acceleration limit less the planner's margin
/// and, per joint, no faster toward a position limit than lets it stop there at 3/4 of that
/// acceleration (the rest brings a joint that ran ahead of the curve back onto it).
void braking_step_bounds(const ArmModel& model, const Parameters& p, const JointVector& q, const JointVector& qd_last,
                         JointVector& lower, JointVector& upper) noexcept;

}  // namespace cfk::control
