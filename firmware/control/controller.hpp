#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "collision/safety_filter.hpp"
#include "config.hpp"
#include "ik/ik.hpp"
#include "kinematics/kinematics.hpp"
#include "math/random.hpp"
#include "model/model.hpp"
#include "pso/pso.hpp"

namespace cfk::control {

/// Which planner turns targets into setpoints (both behind Controller::step).
enum class Planner : std::uint8_t {
  kPaper,  ///< the published method: RVO only in the PSO fitness (paper eq. 12, Algorithm 1)
  kCfk,    ///< beyond the paper: ORCA half-spaces constrain each particle's joint step
};

enum class SphereModel : std::uint8_t { kPaper, kTight };

/// The planner's parameters; the paper's symbols where they appear.
struct Parameters {
  Planner planner = Planner::kCfk;
  SphereModel spheres = SphereModel::kTight;
  double period_s = 0.01;            ///< control period (Delta t of DESIGN §2)
  double tau_s = 5.0;                ///< time window tau (Table I: 5 s)
  int particles = 3;                 ///< N, at most kMaxParticles
  int pso_iterations = 3;            ///< T, at most kMaxPsoIterations
  double alpha = 1.0;                ///< weight of the RVO violation in Phi (eq. 12)
  double beta = 0.1;                 ///< weight of the angular distance E (eq. 12, 14)
  JointVector lambda = JointVector::Ones();  ///< per-joint weights of E (eq. 14)
  double epsilon_mps = 0.0;          ///< psi below this counts as a violation (DESIGN §2)
  double margin_m = 0.02;            ///< added to every pair's combined radius: ORCA keeps the
                                     ///< relative velocity on the obstacle's boundary, i.e. at
                                     ///< grazing contact, so a margin keeps real clearance
  double c1 = 1.5;                   ///< PSO learning factors (eq. 15)
  double c2 = 1.5;
  double seed_spread_rad = 0.5;      ///< initial spread of particles 1..N-1 around the current joints
  double acceleration_limit_radps2 = 8.0;
  int ik_iterations = 40;            ///< IK budget per particle evaluation (<= kMaxIkIterations)
  double tracking_weight = 1.0;      ///< cfk planner: weight of the pose error after the step
  std::uint64_t random_seed = 1;
};

struct Setup {
  int num_robots = 1;                        ///< 1..kMaxRobots, arms 2k (left) and 2k+1 (right)
  std::array<Pose, kMaxRobots> robot_base{};  ///< each robot's base in the world frame
  /// Robots this controller plans (bit k: robot k). In a cell of several controllers each plans its
  /// own robot; the others' arms reach it as broadcast spheres (Inputs::peer_spheres), their
  /// torsos, heads and pedestals are known from robot_base. Default: every robot.
  std::uint8_t planned_robots = 0xFF;
  Parameters parameters{};
};

enum class SetupStatus : std::uint8_t { kOk, kBadRobotCount, kBadParameters, kBadModel };

struct ArmInput {
  JointVector q_rad = JointVector::Zero();      ///< measured joints
  JointVector qd_radps = JointVector::Zero();   ///< measured joint velocities
  bool has_target = false;
  ik::Target target{Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()};  ///< world frame
};

/// A moving obstacle as measured now (nothing about its future is known).
struct Obstacle {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
};

/// A sphere of a robot planned by another controller, from its broadcast. Reciprocal: the other
/// controller avoids too, so this one takes half of each correction (ORCA's u/2, DESIGN §2);
/// not reciprocal (a stale broadcast: static, inflated): this one takes it all.
struct PeerSphere {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  bool reciprocal = true;
};

struct Inputs {
  std::array<ArmInput, kMaxArms> arms{};
  int num_obstacles = 0;
  std::array<Obstacle, kMaxObstacles> obstacles{};
  int num_peer_spheres = 0;
  std::array<PeerSphere, kMaxPeerSpheres> peer_spheres{};
};

enum class ArmStatus : std::uint8_t {
  kTracking,      ///< the best step follows the target with no RVO violation
  kAvoiding,      ///< a violation made the planner choose another step; none remains
  kUnsafe,        ///< every candidate still violates some RVO constraint; the least bad is sent
  kHolding,       ///< no target: holds (decelerating within the acceleration limit)
  kInvalidInput,  ///< non-finite joints, a bad target, or an obstacle with a bad radius: holds
};

/// Why an arm is kInvalidInput (kNone otherwise): one reason per kind of bad input.
enum class InputFault : std::uint8_t {
  kNone,
  kNonFiniteJoints,     ///< measured joints or velocities NaN/Inf: the last command is repeated at rest
  kBadTarget,           ///< NaN/Inf position, non-unit or non-finite orientation
  kTargetOutOfReach,    ///< further from the shoulder than the arm can reach
  kTargetInStaticBody,  ///< inside a sphere of a robot's torso, pedestal or head
  kBadObstacleCount,    ///< num_obstacles outside 0..kMaxObstacles
  kObstacleNonFinite,   ///< an obstacle's centre, radius or velocity NaN/Inf
  kObstacleRadius,      ///< radius <= 0 or > kMaxObstacleRadius_m
  kObstacleSpeed,       ///< speed > kMaxObstacleSpeed_mps
  kBadPeerSphere,       ///< peer sphere count out of range, or a peer sphere non-finite, too big or too fast
  kNonFiniteOutput,     ///< the planner produced a non-finite step (never observed): holds
};

/// Limits beyond which an obstacle report is taken for a sensor fault, not a body.
inline constexpr double kMaxObstacleRadius_m = 2.0;
inline constexpr double kMaxObstacleSpeed_mps = 10.0;

struct ArmDiagnostics {
  InputFault input_fault = InputFault::kNone;
  double psi_min_mps = 0.0;     ///< smallest psi of the chosen step over all pairs examined
  int violations = 0;           ///< pairs with psi < epsilon for the chosen step
  int pairs = 0;                ///< pairs examined (after the neighbour region R_m)
  int ik_iterations = 0;        ///< IK iterations spent on this arm this cycle
  int evaluations = 0;          ///< particle evaluations
  int pso_iterations = 0;       ///< PSO iterations run (0: the first particle was already safe)
  std::array<double, kMaxPsoIterations + 1> psi_sum{};  ///< eq. 13 of the swarm's best, per iteration
  double tracking_error = 0.0;  ///< largest pose-error component after the step (m or rad)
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

/// A sphere of the world at one instant.
struct WorldSphere {
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
};

/// The multi-arm collision-free control cycle (paper §V-VI). Arms are planned one after the other
/// in index order; an arm planned earlier in the cycle is a known mover for the later ones (they
/// take the whole avoidance), an arm not yet planned moves at its measured velocity and takes
/// half (ORCA's u/2) — joint handling of one controller's arms, in Gauss-Seidel order.
///
/// Worst-case work of one cycle, counted in its four kinds of unit operation (every loop is
/// bounded at compile time; see worst_case_work for the formula):
struct CycleWork {
  long ik_iterations = 0;       ///< DLS or SQP iterations (each <= 1 + SqpSolver::kMaxLineSearch FK)
  long fk = 0;                  ///< forward kinematics outside the IK
  long velocity_obstacles = 0;  ///< sphere pairs tested (eq. 6-9)
  long projections = 0;         ///< half-space or box projections of the cfk step filter
};

/// The formula: per arm, E = N (1 + T) + 1 candidate evaluations (N particles, then T PSO
/// iterations of N, then the brake candidate), each one IK solve of at most `ik_iterations`
/// iterations, one FK and spheres x neighbours velocity obstacles; the cfk planner adds the ORCA
/// constraints (spheres x neighbours velocity obstacles and one FK) and, per particle step,
/// kSafetyFilterSweeps x (1 + kMaxOrcaConstraints) projections; two FK per arm for the sphere
/// states. neighbours = obstacles + peer spheres + static spheres + (arms - 1) x spheres. With the
/// capacities (kMaxParticles, kMaxPsoIterations, kMaxIkIterations, kMaxSpheresPerArm, kMaxArms,
/// kMaxObstacles, kMaxPeerSpheres, kMaxRobots x kMaxStaticSpheres) it bounds every configuration.
[[nodiscard]] constexpr CycleWork worst_case_work(int arms, int particles, int pso_iterations, int ik_iterations,
                                                  int spheres_per_arm, int obstacles, int static_spheres,
                                                  bool cfk_planner, int peer_spheres = 0) noexcept {
  const long evaluations = static_cast<long>(particles) * (1 + pso_iterations) + 1;
  const long neighbours =
      obstacles + peer_spheres + static_spheres + static_cast<long>(arms - 1) * spheres_per_arm;
  const long pairs = static_cast<long>(spheres_per_arm) * neighbours;
  CycleWork w;
  w.ik_iterations = arms * evaluations * ik_iterations;
  w.fk = arms * (evaluations + 2 + (cfk_planner ? 1 : 0));
  w.velocity_obstacles = arms * (evaluations + (cfk_planner ? 1 : 0)) * pairs;
  w.projections = cfk_planner ? arms * (evaluations - 1) * kSafetyFilterSweeps * (1L + kMaxOrcaConstraints) : 0;
  return w;
}

/// The bound over every configuration the capacities allow.
inline constexpr CycleWork kMaxCycleWork =
    worst_case_work(kMaxArms, kMaxParticles, kMaxPsoIterations, kMaxIkIterations, kMaxSpheresPerArm, kMaxObstacles,
                    kMaxRobots * kMaxStaticSpheres, true, kMaxPeerSpheres);

class Controller {
 public:
  [[nodiscard]] SetupStatus configure(const Setup& setup) noexcept;
  /// One control cycle. Never blocks, never allocates; outputs are always finite.
  void step(const Inputs& inputs, Outputs& outputs) noexcept;

  [[nodiscard]] int num_arms() const noexcept { return num_arms_; }
  [[nodiscard]] const ArmModel& arm_model(int arm) const noexcept { return models_[static_cast<unsigned>(arm)]; }
  /// Sphere centres of `arm` at joints q (world frame), for tests and tools; returns the count.
  int arm_spheres(int arm, const JointVector& q, WorldSphere* out) const noexcept;
  [[nodiscard]] int static_spheres(const WorldSphere** out) const noexcept;
  /// After step(): the spheres of every arm planned here at their commanded setpoints, with the
  /// velocities of the planned step — what this controller broadcasts to the others in a cell
  /// (where its arms will be when they read it, and how fast they go). Returns the count
  /// (at most `capacity`).
  int planned_spheres(WorldSphere* out, int capacity) const noexcept;
  [[nodiscard]] bool plans_arm(int arm) const noexcept {
    return ((setup_.planned_robots >> (arm / kArmsPerRobot)) & 1U) != 0U;
  }

 private:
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

  void plan_arm(int arm, const Inputs& inputs, ArmOutput& out) noexcept;
  void hold_arm(int arm, const JointVector& q, ArmStatus status, ArmOutput& out) noexcept;
  void step_bounds(int arm, const JointVector& q, JointVector& lower, JointVector& upper) const noexcept;
  void evaluate(int arm, const Inputs& inputs, const Pose& target, const JointVector& q_current,
                const JointVector& q_ik, const JointVector& q_step, Candidate& c) const noexcept;
  int build_constraints(int arm, const Inputs& inputs, StepConstraint* out) const noexcept;
  [[nodiscard]] bool masked(int arm, int sphere, int static_index) const noexcept;
  [[nodiscard]] InputFault target_fault(int arm, const ik::Target& target) const noexcept;

  Setup setup_{};
  int num_arms_ = 0;
  bool configured_ = false;
  std::array<ArmModel, kMaxArms> models_{};
  const SphereSetTable* spheres_ = nullptr;
  std::array<WorldSphere, kMaxRobots * kMaxStaticSpheres> statics_{};
  std::array<int, kMaxRobots * kMaxStaticSpheres> static_robot_{};
  int num_statics_ = 0;
  std::array<JointVector, kMaxArms> last_qd_{};
  std::array<Eigen::Vector3d, kMaxArms> shoulder_{};  ///< joint 0's origin, world frame
  std::array<double, kMaxArms> reach_m_{};           ///< upper bound of shoulder-to-tool distance
  std::uint64_t cycle_ = 0;

  // Per-cycle state of every arm's spheres: now (measured) and as planned this cycle.
  std::array<std::array<WorldSphere, kMaxSpheresPerArm>, kMaxArms> now_{};
  std::array<std::array<WorldSphere, kMaxSpheresPerArm>, kMaxArms> planned_{};
  std::array<bool, kMaxArms> is_planned_{};
  std::array<int, kMaxArms> num_spheres_{};
  std::array<JointVector, kMaxArms> current_q_{};  ///< measured joints, clamped to the limits
  std::array<bool, kMaxArms> joints_valid_{};
  std::array<JointVector, kMaxArms> last_q_cmd_{};
  std::array<bool, kMaxArms> last_q_cmd_valid_{};
};

}  // namespace cfk::control
