#pragma once

#include <array>
#include <cstdint>

#include "config.hpp"
#include "control/cell_model.hpp"
#include "control/cfk_planner.hpp"
#include "control/evasion.hpp"
#include "control/neighbours.hpp"
#include "control/paper_planner.hpp"
#include "control/types.hpp"
#include "qp/dual_qp.hpp"

namespace cfk::control {

/// Worst-case work of one cycle, counted in its kinds of unit operation (every loop is bounded at
/// compile time; see worst_case_work for the formula):
struct CycleWork {
  long ik_iterations = 0;       ///< DLS or SQP iterations (each <= 1 + SqpSolver::kMaxLineSearch FK); the paper planner
  long fk = 0;                  ///< forward kinematics outside the IK
  long velocity_obstacles = 0;  ///< sphere pairs whose velocity obstacle is built (eq. 6-9)
  long neighbour_tests = 0;     ///< sphere pairs tested against R_m by the cfk planner's neighbour pass
  long qp_iterations = 0;       ///< working-set changes of the cfk planner's QPs
  long evasion_searches = 0;    ///< the cfk planner's evasion searches (control::evade: kNumManoeuvres forward
                                ///< kinematics, kNumManoeuvres x kEvasionSamples x kEvasionPairs pair predictions)
};

/// The formula, per arm. The paper planner: E = N (1 + T) evaluations, each one IK solve of at
/// most `ik_iterations` iterations, one FK and spheres x neighbours velocity obstacles. The cfk
/// planner: spheres x neighbours neighbour tests, at most kMaxOrcaConstraints velocity
/// obstacles and one QP of at most qp::kMaxIterations working-set changes, and one evasion search
/// a cycle for all its arms together (Controller::step grants it to one arm; the others go on with
/// the evasion under way, a step each). Both: two FK (the
/// spheres now, and at the setpoint). neighbours = obstacles + peer spheres + static spheres +
/// (arms - 1) x spheres. With the capacities (kMaxParticles, kMaxPsoIterations,
/// kMaxIkIterations, kMaxSpheresPerArm, kMaxArms, kMaxObstacles, kMaxPeerSpheres, kMaxRobots x
/// kMaxStaticSpheres) it bounds every configuration.
[[nodiscard]] constexpr CycleWork worst_case_work(int arms, int particles, int pso_iterations, int ik_iterations,
                                                  int spheres_per_arm, int obstacles, int static_spheres,
                                                  bool cfk_planner, int peer_spheres = 0) noexcept {
  const long neighbours = obstacles + peer_spheres + static_spheres + static_cast<long>(arms - 1) * spheres_per_arm;
  const long pairs = static_cast<long>(spheres_per_arm) * neighbours;
  CycleWork w;
  if (cfk_planner) {
    w.fk = 2L * arms;
    w.neighbour_tests = arms * pairs;
    w.velocity_obstacles = static_cast<long>(arms) * kMaxOrcaConstraints;
    w.qp_iterations = static_cast<long>(arms) * qp::kMaxIterations;
    w.evasion_searches = arms > 0 ? 1 : 0;
  } else {
    const long evaluations = static_cast<long>(particles) * (1 + pso_iterations);
    w.ik_iterations = arms * evaluations * ik_iterations;
    w.fk = arms * (evaluations + 2);
    w.velocity_obstacles = arms * evaluations * pairs;
  }
  return w;
}

/// The bound over every configuration the capacities allow, for each planner.
inline constexpr CycleWork kMaxCycleWorkPaper =
    worst_case_work(kMaxArms, kMaxParticles, kMaxPsoIterations, kMaxIkIterations, kMaxSpheresPerArm, kMaxObstacles,
                    kMaxRobots* kMaxStaticSpheres, false, kMaxPeerSpheres);
inline constexpr CycleWork kMaxCycleWorkCfk =
    worst_case_work(kMaxArms, kMaxParticles, kMaxPsoIterations, kMaxIkIterations, kMaxSpheresPerArm, kMaxObstacles,
                    kMaxRobots* kMaxStaticSpheres, true, kMaxPeerSpheres);

/// The multi-arm collision-free control cycle (paper §V-VI and firmware/DESIGN.md §2). Each cycle: every
/// arm's spheres from its measured joints, the flat list of what they may meet, the input checks,
/// then each arm planned: by the cfk planner (one QP per arm, ORCA shares of 1/2 against the other
/// arms of this controller: order does not matter) or by the paper's (PSO over IK seeds, in
/// Gauss-Seidel order: an arm planned earlier in the cycle is a known mover for the later ones).
/// An arm without a usable target holds: the cfk planner keeps avoiding around where it held,
/// the paper's stops in place.
class Controller {
 public:
  [[nodiscard]] SetupStatus configure(const Setup& setup) noexcept;
  /// One control cycle. Never blocks, never allocates; outputs are always finite.
  void step(const Inputs& inputs, Outputs& outputs) noexcept;

  [[nodiscard]] const CellModel& model() const noexcept { return model_; }
  [[nodiscard]] int num_arms() const noexcept { return model_.num_arms(); }
  [[nodiscard]] const ArmModel& arm_model(int arm) const noexcept { return model_.arm(arm); }
  /// Sphere centres of `arm` at joints q (world frame), for tests and tools; at most
  /// kMaxSpheresPerArm are written; returns the count (0 before configure).
  int arm_spheres(int arm, const JointVector& q, ArmSpheres& out) const noexcept {
    return control::arm_spheres(model_, arm, q, out);
  }
  [[nodiscard]] const StaticSpheres& static_spheres() const noexcept { return model_.statics(); }
  /// After step(): the spheres of every arm planned here at their commanded setpoints, with the
  /// velocities of the planned step — what this controller broadcasts to the others in a cell
  /// (where its arms will be when they read it, and how fast they go). Returns the count
  /// (at most `capacity`).
  int planned_spheres(WorldSphere* out, int capacity) const noexcept;
  [[nodiscard]] bool plans_arm(int arm) const noexcept { return model_.plans_arm(arm); }

 private:
  /// One arm's state in the controller: this cycle's joints, what it commanded last, the cfk
  /// planner's memory.
  struct ArmState {
    JointVector q = JointVector::Zero();  ///< measured joints, clamped to the limits (this cycle)
    bool joints_valid = false;            ///< this cycle
    JointVector last_qd = JointVector::Zero();
    JointVector last_q_cmd = JointVector::Zero();
    bool last_q_cmd_valid = false;
    CfkMemory memory{};
  };

  void hold_arm(int arm, const JointVector& q, ArmStatus status, ArmOutput& out) noexcept;
  /// Every arm's spheres from its measured joints (velocities J_m qd), then the one list of what
  /// they may meet.
  void measure_spheres(const Inputs& inputs) noexcept;
  /// The arm whose evasion search runs this cycle (-1: the first that wants one now).
  [[nodiscard]] int search_arm() const noexcept;
  /// Plans one arm with the world's fault `world`; returns whether it searched for an evasion.
  bool step_arm(int arm, const Inputs& inputs, InputFault world, bool may_search, ArmOutput& out) noexcept;
  /// The cfk planner's aim: the target, or where the arm came to rest (stopping until then).
  [[nodiscard]] Aim cfk_aim(int arm, const ArmInput& in, InputFault target) noexcept;
  /// The arm's spheres at its commanded setpoint, with the step's velocities: known to the arms
  /// planned after it (the paper planner) and to the broadcast.
  void publish_plan(int arm, const ArmOutput& out) noexcept;

  CellModel model_{};
  bool configured_ = false;
  std::uint64_t cycle_ = 0;
  // Per cycle.
  CycleSpheres spheres_{};
  PlannedSpheres planned_{};
  std::array<ArmState, kMaxArms> arms_{};
};

}  // namespace cfk::control
