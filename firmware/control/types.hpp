#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "config.hpp"
#include "fixed_vector.hpp"
#include "ik/ik.hpp"
#include "model/model.hpp"
#include "model/pose.hpp"
#include "qp/dual_qp.hpp"
#include "robots/robot_types.hpp"

/// What goes into the control cycle and what comes out of it: the planner's parameters, the
/// setup of the robots, each cycle's inputs and outputs. Plain data, no behaviour.

namespace cfk::control {

/// Which planner turns targets into setpoints (both behind Controller::step).
enum class Planner : std::uint8_t {
  kPaper,  ///< the published method: RVO only in the PSO fitness (paper eq. 12, Algorithm 1)
  kCfk,    ///< beyond the paper: one QP per arm and cycle, the ORCA half-spaces as its constraints
};

enum class SphereModel : std::uint8_t { kPaper, kTight };

/// The cfk planner's own parameters (firmware/DESIGN.md §2 "beyond the paper"); each value is the one the
/// measurements in README "The cfk planner" chose. Lengths in m, speeds in m/s, weights
/// relative to 1 m of tool position error per period.
struct CfkParameters {
  double tau_s = 0.3;      ///< ORCA's time window: a pair constrains the step when it would meet within tau
  double margin_m = 0.01;  ///< added to every pair's combined radius (ORCA keeps the velocity on the boundary: grazing)
  /// kappa in (0, 1]: the share of ORCA's correction omega a step may take (1: ORCA, to the
  /// velocity obstacle's boundary in one period; less: the boundary is approached geometrically,
  /// psi' >= (1 - kappa) psi, as a control barrier function does, so avoidance starts smoothly).
  double orca_rate = 0.2;
  double orientation_weight_m = 0.3;  ///< 1 rad of tool orientation error weighs as this many m of position error
  double smoothness_weight = 0.05;    ///< on the change of the joint step (acceleration), per rad
  double jerk_limit_radps3 =
      400.0;  ///< the commanded acceleration changes by at most this per second (where the box allows)
  /// The step's acceleration stays this far below Parameters::acceleration_limit_radps2: the
  /// 1e-4 rad resolution of the command frame's positions adds up to 2 rad/s^2 to what a drive
  /// does in one 10 ms period (one count in a second difference is 1 rad/s^2).
  double acceleration_margin_radps2 = 1.5;
  double deviation_weight =
      1.0;  ///< on the step's deviation from the task's own step (redundancy, and what avoiding costs)
  double reference_damping = 1e-4;  ///< damping of that task step (damped least squares), for near-singular poses
  double slack_weight = 1e6;        ///< rho: quadratic weight of the rows' common violation (m/s)
  double slack_linear = 1.0;        ///< its linear weight: no violation at all while the rows can hold
  /// An error (off the target, away from where the arm held) closes at min(e / T, sqrt(2 a e), cap):
  /// exponentially with time constant T near the goal, braking at a from further away, capped.
  double convergence_time_s = 0.03;               ///< T
  double task_speed_mps = 1.0;                    ///< cap of the tool's approach speed
  double task_acceleration_mps2 = 2.0;            ///< a of the tool's approach
  double task_rate_radps = 2.0;                   ///< cap of its orientation's approach
  double task_angular_acceleration_radps2 = 4.0;  ///< a of its orientation's approach
  /// Deadlock: when the tool has not come closer to its target for stall_time while collision rows
  /// bind, the arm turns in its null space (the tool stays) away from what binds it, at
  /// escape_rate for escape_time, and tries again from the posture it reached.
  double stall_time_s = 0.5;
  /// Pairs nearer than clearance_distance turn the arm in its null space away from each other at up
  /// to clearance_rate (the nearer, the faster): the tool stays, the elbow makes room.
  double clearance_distance_m = 0.05;
  double clearance_rate_radps = 0.2;
  double escape_rate_radps = 0.3;
  double escape_time_s = 0.3;
  /// Anticipation by time to contact (control::Lookahead): a pair with an obstacle or a peer's
  /// sphere looks at least `anticipation` x its escape time ahead (up to max_tau), the escape time
  /// taken at `escape_acceleration_share` of the step box's joint acceleration; as its time to
  /// contact falls from that window to the escape time, kappa rises to 1 (full correction).
  double anticipation = 2.0;
  double max_tau_s = 1.5;
  double escape_acceleration_share = 0.5;
  /// Evasion (control::evade): when the rows cannot hold, a fixed set of manoeuvres (the QP's
  /// step held, braking, the threatened sphere across its line of approach either way, sideways
  /// either way, back along it, across with the tool kept, the evasion under way) is run forward
  /// to past the threat's time to contact, at most evasion_horizon, on the sphere model and the
  /// best taken; it replaces the QP's step when it keeps evasion_gain more clearance.
  double evasion_horizon_s = 1.2;
  double evasion_gain_m = 0.005;
  /// Station keeping: an arm that has come to rest at a target which does not move remembers the
  /// posture it reached it in; after a yield, once no pair has been within its window for a while
  /// (no collision row at all, nor an escape), it turns
  /// in its null space (the tool stays) back towards that posture at min(station_gain x distance,
  /// station_rate), faded in over kStationFade_s. Without it the redundancy a yield used is never
  /// given back: each yield left the elbow ~5 mrad elsewhere, and after 18 encounters (tools/bench
  /// soak) the arm moved twice as much to yield. station_rate 0 turns it off.
  double station_rate_radps = 0.1;
  double station_gain = 1.0;  ///< 1/s
};

/// The planners' parameters; the paper's symbols where they appear.
struct Parameters {
  Planner planner = Planner::kCfk;
  SphereModel spheres = SphereModel::kTight;
  double period_s = 0.01;                    ///< control period (Delta t of firmware/DESIGN.md §2)
  double tau_s = 5.0;                        ///< the paper planner's time window tau (Table I: 5 s)
  int particles = 3;                         ///< N, at most kMaxParticles
  int pso_iterations = 3;                    ///< T, at most kMaxPsoIterations
  double alpha = 1.0;                        ///< weight of the RVO violation in Phi (eq. 12)
  double beta = 0.1;                         ///< weight of the angular distance E (eq. 12, 14)
  JointVector lambda = JointVector::Ones();  ///< per-joint weights of E (eq. 14)
  double epsilon_mps = 0.0;                  ///< psi below this counts as a violation (firmware/DESIGN.md §2)
  double margin_m = 0.02;                    ///< the paper planner's margin on every pair's combined radius
  double c1 = 1.5;                           ///< PSO learning factors (eq. 15)
  double c2 = 1.5;
  double seed_spread_rad = 0.5;            ///< initial spread of particles 1..N-1 around the current joints
  double acceleration_limit_radps2 = 8.0;  ///< both planners
  int ik_iterations = 40;                  ///< IK budget per particle evaluation (<= kMaxIkIterations)
  std::uint64_t random_seed = 1;
  CfkParameters cfk{};
};

struct Setup {
  int num_robots = 1;                              ///< 1..kMaxRobots; arms numbered as CellLayout says
  std::array<Pose, kMaxRobots> robot_base{};       ///< each robot's base in the world frame
  std::array<RobotType, kMaxRobots> robot_type{};  ///< each robot's type (default Baxter)
  /// Robots this controller plans (bit k: robot k). In a cell of several controllers each plans its
  /// own robot; the others' arms reach it as broadcast spheres (Inputs::peer_spheres), their
  /// torsos, heads and pedestals are known from robot_base. Default: every robot.
  std::uint8_t planned_robots = 0xFF;
  Parameters parameters{};
};

/// Why a set-up was refused. kBadParameters: a rule of control::check_parameters (which says which)
/// or a robot base that is not finite; kRobotsOverlap: two robots' base-fixed bodies (torso, head,
/// pedestal spheres) intersect (control::overlapping_robots says which); kUnknownRobotType: a
/// robot_type past the types the firmware is built with (robots/robot_types.hpp).
enum class SetupStatus : std::uint8_t {
  kOk,
  kBadRobotCount,
  kBadParameters,
  kBadModel,
  kRobotsOverlap,
  kUnknownRobotType,
};

/// What a program says when a set-up is refused.
[[nodiscard]] constexpr const char* to_string(SetupStatus s) noexcept {
  switch (s) {
    case SetupStatus::kOk:
      return "ok";
    case SetupStatus::kBadRobotCount:
      return "the number of robots (1 to kMaxRobots) or the robot this controller plans";
    case SetupStatus::kBadParameters:
      return "a planner parameter, a robot base or a tracker noise";
    case SetupStatus::kBadModel:
      return "the generated robot model";
    case SetupStatus::kRobotsOverlap:
      return "two robots' bodies overlap";
    case SetupStatus::kUnknownRobotType:
      return "a robot type this firmware is not built with";
  }
  return "?";
}

struct ArmInput {
  JointVector q_rad = JointVector::Zero();     ///< measured joints
  JointVector qd_radps = JointVector::Zero();  ///< measured joint velocities
  bool has_target = false;
  ik::Target target{Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()};  ///< world frame
};

/// A sphere of the world at one instant: a measured obstacle (nothing about its future is known),
/// a sphere of an arm, a base-fixed body.
struct Sphere {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
};
using Obstacle = Sphere;
using WorldSphere = Sphere;

/// A sphere of a robot planned by another controller, from its broadcast. Reciprocal: the other
/// controller avoids too, so this one takes half of each correction (ORCA's u/2, firmware/DESIGN.md §2);
/// not reciprocal (a stale broadcast: static, inflated): this one takes it all.
struct PeerSphere : Sphere {
  bool reciprocal = true;
};

struct Inputs {
  std::array<ArmInput, kMaxArms> arms{};
  FixedVector<Obstacle, kMaxObstacles> obstacles{};
  FixedVector<PeerSphere, kMaxPeerSpheres> peer_spheres{};
};

enum class ArmStatus : std::uint8_t {
  kTracking,  ///< following the target; no collision constraint shapes the step
  kAvoiding,  ///< a collision constraint shapes the step (the paper planner: a violation made it choose another); none
              ///< is violated
  kUnsafe,    ///< some collision constraint is still violated: the least violating step is sent
  kHolding,   ///< no target: holds where it is (the cfk planner still yields to what comes at it)
  kInvalidInput,  ///< non-finite joints, a bad target, or an obstacle with a bad radius
};
inline constexpr int kNumArmStatus = 5;

/// "tracking", "avoiding", "unsafe", "holding", "invalid_input": the one spelling logs and summaries use.
[[nodiscard]] constexpr const char* to_string(ArmStatus s) noexcept {
  switch (s) {
    case ArmStatus::kTracking:
      return "tracking";
    case ArmStatus::kAvoiding:
      return "avoiding";
    case ArmStatus::kUnsafe:
      return "unsafe";
    case ArmStatus::kHolding:
      return "holding";
    case ArmStatus::kInvalidInput:
      return "invalid_input";
  }
  return "?";
}

/// Arm-cycles counted by status (indexed by ArmStatus).
using ArmStatusCounts = std::array<std::uint64_t, kNumArmStatus>;

/// Why an arm is kInvalidInput (kNone otherwise): one reason per kind of bad input.
enum class InputFault : std::uint8_t {
  kNone,
  kNonFiniteJoints,     ///< measured joints or velocities NaN/Inf: the last command is repeated at rest
  kBadTarget,           ///< NaN/Inf position, non-unit or non-finite orientation
  kTargetOutOfReach,    ///< further from the shoulder than the arm can reach
  kTargetInStaticBody,  ///< inside a sphere of a robot's torso, pedestal or head
  kObstacleNonFinite,   ///< an obstacle's centre, radius or velocity NaN/Inf
  kObstacleRadius,      ///< radius <= 0 or > kMaxObstacleRadius_m
  kObstacleSpeed,       ///< speed > kMaxObstacleSpeed_mps
  kBadPeerSphere,       ///< a peer sphere non-finite, too big or too fast
  kNonFiniteOutput,     ///< the planner produced a non-finite step (never observed): holds
};
inline constexpr int kNumInputFault = 10;

/// The goal criterion of every run, program and test: the tool within 1 cm and 0.05 rad of its target.
inline constexpr double kGoalPosition_m = 0.01;
inline constexpr double kGoalOrientation_rad = 0.05;
[[nodiscard]] constexpr bool at_goal(double position_error_m, double orientation_error_rad) noexcept {
  return position_error_m < kGoalPosition_m && orientation_error_rad < kGoalOrientation_rad;
}

/// Limits beyond which an obstacle report is taken for a sensor fault, not a body.
inline constexpr double kMaxObstacleRadius_m = 2.0;
inline constexpr double kMaxObstacleSpeed_mps = 10.0;

/// Where a sphere that an arm may meet comes from.
enum class SphereSource : std::uint8_t { kObstacle, kPeer, kStatic, kArm };

/// psi_min of an arm that examined no pair: the minimum over nothing, larger than any pair's psi
/// (a speed no body has), so that it never reads as "on the boundary".
inline constexpr double kNoPairPsi_mps = 1e9;

struct ArmDiagnostics {
  InputFault input_fault = InputFault::kNone;
  double psi_min_mps = kNoPairPsi_mps;  ///< smallest psi of the chosen step over the pairs examined (cfk: first order);
                                        ///< kNoPairPsi_mps when pairs == 0
  int violations = 0;                   ///< pairs with psi < epsilon for the chosen step (cfk: rows the step violates)
  int pairs = 0;                        ///< pairs examined (after the neighbour region R_m; cfk: the rows kept)
  // The paper planner.
  int ik_iterations = 0;                                ///< IK iterations spent on this arm this cycle
  int evaluations = 0;                                  ///< particle evaluations
  int pso_iterations = 0;                               ///< PSO iterations run (0: the first particle was already safe)
  std::array<double, kMaxPsoIterations + 1> psi_sum{};  ///< eq. 13 of the swarm's best, per iteration
  double tracking_error = 0.0;  ///< largest pose-error component after the step (m or rad; cfk: first order)
  // The cfk planner.
  qp::Status qp_status = qp::Status::kOptimal;
  int qp_iterations = 0;     ///< working-set changes of the QP
  int active_rows = 0;       ///< collision rows binding the step
  int unavoidable_rows = 0;  ///< pairs of a sphere no joint moves (left out of the QP; a violation if they ask for one)
  double violation_mps = 0.0;  ///< how far the step misses the rows that cannot all hold (0: none)
  double clearance_m = 0.0;    ///< smallest gap between this arm's spheres and a neighbour's (with the margin), now
  SphereSource nearest_source = SphereSource::kObstacle;  ///< what that neighbour is (valid when pairs > 0)
  int nearest_index = -1;      ///< which one: the obstacle, peer sphere, base-fixed sphere, or arm
  bool braked = false;         ///< the QP's step would have added violation; the hardest brake was sent
  bool escaping = false;       ///< no progress while rows bound (a deadlock): what binds asks for separation
  bool evading = false;        ///< the rows could not hold: an evasive manoeuvre replaced the QP's step
  std::uint8_t manoeuvre = 0;  ///< which (control::Manoeuvre) when evading
  bool searched = false;       ///< it ran the evasion search this cycle (one arm a cycle does)
};

struct ArmOutput {
  JointVector q_cmd_rad = JointVector::Zero();
  JointVector qd_cmd_radps = JointVector::Zero();
  ArmStatus status = ArmStatus::kHolding;
  ArmDiagnostics diagnostics{};
};

struct Outputs {
  std::array<ArmOutput, kMaxArms> arms{};
};

}  // namespace cfk::control
