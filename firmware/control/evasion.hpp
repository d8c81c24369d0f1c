#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "control/cell_model.hpp"
#include "control/neighbours.hpp"
#include "control/types.hpp"
#include "kinematics/kinematics.hpp"

/// Evasion (issue 19): when an arm's rows cannot hold, the QP's least-violating step is the best
/// *next* step, not the best way out — against something fast and head-on it moves ahead of it
/// along the line of centres. Evasion looks further: a fixed set of manoeuvres, each a joint
/// velocity the arm turns to at its acceleration limit, is run forward over a horizon on the
/// sphere model (the arm's spheres to first order through their Jacobians, the obstacles and peers
/// at their velocities, the base-fixed spheres where they are), and the one that keeps the most
/// clearance is taken — the paper's idea of trying several candidates (its swarm), with constant
/// work. The manoeuvres: the QP's step held (so evading is chosen only when it is better), a
/// brake, the threatened sphere across its line of approach either way, and sideways either way,
/// back along it, and across with the tool kept (the elbow makes room in the null space).

namespace cfk::control {

/// The pair an evasion steps away from: which of the arm's spheres, the unit directions across
/// the line of approach (toward the side it is already on) and along it (the way the other
/// comes), and how soon they touch.
struct Threat {
  bool valid = false;
  int sphere = 0;
  Eigen::Vector3d across = Eigen::Vector3d::UnitX();
  Eigen::Vector3d along = Eigen::Vector3d::UnitY();
  double time_to_contact_s = 0.0;
  double escape_s = 0.0;  ///< its escape time (control::escape_time)
};

inline constexpr int kNumManoeuvres = 9;
/// Points of the horizon each manoeuvre is checked at, and the neighbour pairs it is checked
/// against (the most critical of the arm's kept neighbours).
inline constexpr int kEvasionSamples = 2;
inline constexpr int kEvasionPairs = 16;

enum class Manoeuvre : std::uint8_t {
  kPlan,        ///< the QP's step, held
  kBrake,       ///< every joint to rest
  kAcross,      ///< the threatened sphere across the line of approach, the way it already leans
  kAcrossBack,  ///< ... the other way
  kSideways,    ///< across, perpendicular to both
  kSidewaysBack,
  kBack,        ///< back along the line of approach (away, ahead of what comes)
  kAcrossTool,  ///< across, in the tool's null space (the tool stays)
  kCommitted,   ///< the joint velocity the evasion under way turns to (what it predicted last cycle)
};
[[nodiscard]] const char* to_string(Manoeuvre m) noexcept;

/// An evasion under way: the manoeuvre taken and the joint velocity (rad/s) it turns to, which
/// the next cycles keep unless another is better by the gain (a manoeuvre re-derived every cycle
/// from the threat's changing geometry would not be the one that was predicted).
struct Commitment {
  bool active = false;
  Manoeuvre manoeuvre = Manoeuvre::kPlan;
  JointVector target_radps = JointVector::Zero();
};

struct Evasion {
  bool evade = false;                      ///< a manoeuvre replaces the QP's step
  Manoeuvre manoeuvre = Manoeuvre::kPlan;  ///< the best one (kCommitted: the one under way)
  Commitment commitment{};                 ///< what to keep next cycle (inactive when not evading)
  double clearance_m = 0.0;                ///< its smallest predicted gap over the horizon (margin included)
  double plan_clearance_m = 0.0;           ///< the QP's step's
  JointVector dq = JointVector::Zero();    ///< its first step (within the step box)
};

/// One period of the evasion under way without searching again (the step an arm takes on a cycle
/// another arm has the search): its joint velocity approached at the acceleration limit, within
/// the step box.
[[nodiscard]] JointVector committed_step(const Parameters& p, const Commitment& committed, const JointVector& qd_last,
                                         const JointVector& lower, const JointVector& upper) noexcept;

/// Runs the manoeuvres for `arm` (its spheres and kinematics in `cycle`) at joints q (measured,
/// clamped), last commanded velocity qd_last,
/// against its kept `neighbours`, and chooses. `dq_plan` is the QP's step, [lower, upper] the step
/// box (position, velocity and acceleration limits; the cfk planner gives its jerk-limited box, as
/// for the QP's step, so that evasions chosen afresh each cycle do not swing the acceleration
/// from one limit to the other), `committed` the evasion under way (kept unless
/// another manoeuvre is better by the gain). Work:
/// kNumManoeuvres forward kinematics (each manoeuvre's last sample; the ones before are first
/// order), kNumManoeuvres x kEvasionSamples predictions of at most kEvasionPairs pairs, six 3x3 and
/// one 6x6 factorisation.
[[nodiscard]] Evasion evade(const CellModel& model, const CycleSpheres& cycle, int arm, const Neighbours& neighbours,
                            const Threat& threat, const JointVector& q, const JointVector& qd_last,
                            const JointVector& dq_plan, const JointVector& lower, const JointVector& upper,
                            const Commitment& committed) noexcept;

}  // namespace cfk::control
