#pragma once

#include <Eigen/Core>

namespace cfk {

/// The truncated velocity obstacle of sphere S_m (centre o_m, radius r_m) induced by sphere A
/// (centre o_A, radius r_A) for the time window tau (paper eq. 4-7):
///   RVO^tau_{m|A} = { v : |(o_A - o_m) - t v| < r_m + r_A for some t in [0, tau] },
/// a cone with apex at the origin of relative-velocity space, cut off by the sphere of centre
/// (o_A - o_m)/tau and radius (r_m + r_A)/tau.
struct VelocityObstacle {
  /// Signed clearance of the relative velocity v = v_m - v_A from the obstacle (m/s):
  /// positive outside (no collision within tau), negative inside. cfk's reading of eq. 9, whose
  /// sign as printed contradicts the text (firmware/DESIGN.md §2). When the spheres already overlap, psi is
  /// (|o_A - o_m| - r_m - r_A) / tau < 0 whatever v is.
  double psi;
  /// Eq. 8: the smallest change of the relative velocity that reaches the boundary (m/s);
  /// omega = -psi * normal outside the obstacle, +|psi| * normal inside.
  Eigen::Vector3d omega;
  /// Unit outward normal of the boundary at the closest point: the direction in which the
  /// relative velocity must grow to leave (or stay out of) the obstacle.
  Eigen::Vector3d normal;
  /// The spheres overlap now; omega and normal then follow ORCA's one-control-period escape.
  bool overlapping;
};

/// The velocity obstacle of S_m induced by A for relative velocity `v_rel` = v_m - v_A (m/s),
/// window `tau_s` and control period `dt_s` (used only when the spheres already overlap, as
/// ORCA does: leave within one period). Requires tau_s > 0, dt_s > 0.
[[nodiscard]] VelocityObstacle velocity_obstacle(const Eigen::Vector3d& o_m, double r_m, const Eigen::Vector3d& o_A,
                                                 double r_A, const Eigen::Vector3d& v_rel, double tau_s,
                                                 double dt_s) noexcept;

/// An ORCA half-space on a velocity: normal . v >= offset (m/s).
struct HalfSpace {
  Eigen::Vector3d normal;
  double offset;
};

/// ORCA's permitted half-space for the velocity S_m takes next, given its current velocity v_m and the
/// share of the avoidance S_m takes: 0.5 for a sphere of another controller's robot (that robot
/// takes the other half), 1 for an obstacle that does not avoid. normal . v_m' >= normal .
/// (v_m + share * omega).
[[nodiscard]] HalfSpace orca_half_space(const VelocityObstacle& vo, const Eigen::Vector3d& v_m, double share) noexcept;

/// The same constraint written on the relative velocity v_m' - v_A' (both spheres planned by
/// one controller, which takes the whole avoidance jointly): normal . (v_m' - v_A') >= normal .
/// (v_rel + omega).
[[nodiscard]] HalfSpace orca_relative_half_space(const VelocityObstacle& vo, const Eigen::Vector3d& v_rel) noexcept;

/// How a pair of spheres approaches at constant relative velocity: sphere S_m (centre o_m) and A
/// (centre o_A = o_m + p), relative velocity v_rel = v_m - v_A, combined radius R.
struct Approach {
  /// When they first touch (s): 0 when they overlap now, kNever_s when they never do.
  double time_to_contact_s;
  /// The distance of closest approach of the centres (m): below R they will touch; the gap R -
  /// miss is how far S_m must move across the line of approach to pass.
  double miss_m;
  /// Speed at which the gap closes now (m/s; negative: opening).
  double closing_mps;
  /// Unit vector across the line of approach, from A's path toward S_m (the side S_m is already
  /// on); any unit vector across the line when the approach is dead-on.
  Eigen::Vector3d across;
};

/// A time longer than any window: the pair never touches.
inline constexpr double kNever_s = 1e9;

[[nodiscard]] Approach pair_approach(const Eigen::Vector3d& p, const Eigen::Vector3d& v_rel, double R) noexcept;

/// Paper §VI's neighbour region R_m: whether A can reach S_m within tau when each moves at no
/// more than its speed bound (m/s). Pairs outside it cannot collide within the window and are
/// culled before any velocity obstacle is computed.
[[nodiscard]] bool in_neighbour_region(const Eigen::Vector3d& o_m, double r_m, double speed_m,
                                       const Eigen::Vector3d& o_A, double r_A, double speed_A, double tau_s) noexcept;

}  // namespace cfk
