#pragma once

#include <array>
#include <cstdint>

#include "config.hpp"
#include "control/cell_model.hpp"
#include "control/types.hpp"
#include "kinematics/kinematics.hpp"

namespace cfk::control {

/// A sphere an arm sphere may meet this cycle, as the planners see it.
struct OtherSphere {
  Sphere sphere;            ///< centre, radius (no margin), velocity
  double speed_mps = 0.0;   ///< |velocity|
  bool reciprocal = false;  ///< it avoids too (another arm of this controller, a fresh peer): the avoidance is shared
  SphereSource source = SphereSource::kObstacle;
  std::int16_t arm = -1;   ///< kArm: the arm it belongs to
  std::int16_t index = 0;  ///< kArm: its index in the arm; kStatic: the base-fixed sphere; else the input's index
};

inline constexpr int kMaxOtherSpheres =
    kMaxObstacles + kMaxPeerSpheres + kMaxRobots * kMaxStaticSpheres + kMaxArms * kMaxSpheresPerArm;

/// The spheres of one control cycle (Pinocchio's Data for the collision part): every arm's spheres
/// at its measured joints with their velocities J_m qd, the forward kinematics they came from, and
/// the one flat list, in one order (obstacles, peers, base-fixed, arms), of every sphere an arm
/// may meet. Built once per cycle; both planners read it.
struct CycleSpheres {
  std::array<ArmData, kMaxArms> kinematics{};                          ///< FK at each arm's measured (clamped) joints
  std::array<FixedVector<Sphere, kMaxSpheresPerArm>, kMaxArms> arm{};  ///< empty for an arm without valid joints
  FixedVector<OtherSphere, kMaxOtherSpheres> others{};
  bool stale_peers = false;  ///< some of `others` are a stale peer's (see is_stale_peer)
};

/// A stale peer's sphere: where the peer may be (its last sphere grown by its age), not where it is.
[[nodiscard]] constexpr bool is_stale_peer(const OtherSphere& o) noexcept {
  return o.source == SphereSource::kPeer && !o.reciprocal;
}

/// Fills `cycle.kinematics` and `cycle.arm` for `arm` at joints q (clamped) and velocities qd;
/// the arm's spheres are empty when `valid` is false.
void set_arm_spheres(const CellModel& model, int arm, bool valid, const JointVector& q, const JointVector& qd,
                     CycleSpheres& cycle) noexcept;

/// Fills `cycle.others` from the inputs and the arms' spheres (call after set_arm_spheres for
/// every arm). Another arm of this controller and a fresh peer avoid too (reciprocal); obstacles,
/// base-fixed spheres and stale peers do not.
void collect_others(const CellModel& model, const Inputs& inputs, CycleSpheres& cycle) noexcept;

/// How far ahead an arm's neighbour pass looks (issue 19: anticipation by time to contact). Every
/// pair looks tau ahead; a pair with something that moves of its own accord (an obstacle, a peer's
/// sphere) looks at least `anticipation` times its escape time ahead, up to max_tau: the time the
/// arm's sphere needs at its acceleration to get clear — to step the combined radius aside,
/// sqrt(2 R / a) (as if it came dead-on: a window that followed the miss distance of the moment
/// would shrink as the arm leans aside and let the task pull it back), or to match the closing
/// speed, v_c / a, whichever is shorter — where a is the sphere's lever from the shoulder times the
/// joint acceleration an escape may use. A slow pair's escape time is short, so it keeps tau.
struct Lookahead {
  double tau_s = 0.3;
  double margin_m = 0.01;
  double anticipation = 0.0;  ///< 0: tau for every pair
  double max_tau_s = 0.0;
  double escape_acceleration_radps2 = 0.0;  ///< joint acceleration an escape is assumed to use
};

/// The cfk planner's lookahead from its parameters.
[[nodiscard]] Lookahead lookahead(const Parameters& p) noexcept;

/// The acceleration (m/s^2) a sphere `lever_m` from its arm's shoulder gets from the lookahead's
/// escape_acceleration_radps2 (at least 5 cm of lever: a sphere at the shoulder escapes by nothing).
[[nodiscard]] double sphere_acceleration(const Lookahead& l, double lever_m) noexcept;

/// The escape time (s) of a sphere of acceleration `a_mps2` from a pair that closes at `closing_mps`
/// and must move `aside_m` across its line of approach to pass: min(sqrt(2 aside / a), closing / a),
/// 0 for a pair that opens or will pass anyway.
[[nodiscard]] double escape_time(double aside_m, double closing_mps, double a_mps2) noexcept;

/// A pair's window: tau, or for an anticipated pair anticipation x its escape time, within [tau, max_tau].
[[nodiscard]] double pair_window(const Lookahead& l, bool anticipated, double escape_s) noexcept;

/// One neighbour of an arm: one of its spheres and one other sphere inside the neighbour region.
struct Neighbour {
  double key_m = 0.0;        ///< clearance less what the closing speed uses up within its window: most critical first
  double clearance_m = 0.0;  ///< gap between the spheres now, margin included (negative: overlapping)
  double tau_s = 0.0;        ///< the pair's window (pair_window of its escape time)
  double escape_s = 0.0;     ///< its escape time, as if it came dead-on (0: not anticipated, or opening)
  std::int16_t sphere = 0;   ///< in the arm
  std::int16_t other = 0;    ///< in CycleSpheres::others
};

/// Of an arm's kMaxOrcaConstraints rows, at most this many are kept for its most critical pairs
/// with the robot's own body (base-fixed spheres) whatever else crowds in: a large sphere near the
/// arm (a stale peer's, grown by its age) makes a pair with every sphere of the arm, and its pairs
/// alone would fill the rows and leave the arm free to move into its own torso.
inline constexpr int kBodyRows = 8;

/// Of an arm's rows, at most this many are kept for its most critical pairs with what was measured
/// (an obstacle, a fresh peer, another arm of this controller, a robot's body) while a stale
/// peer's spheres are near: theirs are a guess of where the peer may be, grown by 3 m/s x their
/// age, and make a pair with every sphere of the arm; alone they would fill the rows and hide an
/// obstacle coming at the arm (hil.dds_partition in CI, 2026-12-21: an arm inside a stale peer's
/// spheres saw the obstacle beside it only once the peer fell silent, 0.1 s later, and was struck).
inline constexpr int kMeasuredRows = 24;
static_assert(kBodyRows <= kMeasuredRows && kMeasuredRows <= kMaxOrcaConstraints);

/// An arm's neighbours this cycle (RVO2-3D's computeNeighbors, for all of an arm's spheres at
/// once): every pair of one of its spheres and another sphere inside paper §VI's region R_m
/// (they could meet within the pair's window at their speeds, the arm's grown by what one
/// period's acceleration adds), the kMaxOrcaConstraints most critical kept, sorted by key — among
/// them the kMeasuredRows most critical with what is not a stale peer's and the kBodyRows most
/// critical with the body, even when more critical pairs would crowd them out.
struct Neighbours {
  FixedVector<Neighbour, kMaxOrcaConstraints> items{};
  int in_region = 0;             ///< pairs inside R_m, kept or not
  int tested = 0;                ///< pairs tested against R_m
  double clearance_min_m = 1e9;  ///< over every pair in R_m
  int nearest_other = -1;        ///< the other sphere of that pair (in CycleSpheres::others)
};

void gather_neighbours(const CellModel& model, const CycleSpheres& cycle, int arm, const Lookahead& look,
                       Neighbours& out) noexcept;

/// Whether a pair with this other sphere is anticipated (it moves of its own accord: an obstacle,
/// a peer's sphere), not just looked at tau ahead.
[[nodiscard]] constexpr bool anticipated(const OtherSphere& o) noexcept {
  return o.source == SphereSource::kObstacle || o.source == SphereSource::kPeer;
}

}  // namespace cfk::control
