#include "collision/rvo.hpp"

#include <cmath>

#include <Eigen/Geometry>

namespace cfk {

VelocityObstacle velocity_obstacle(const Eigen::Vector3d& o_m, double r_m, const Eigen::Vector3d& o_A, double r_A,
                                   const Eigen::Vector3d& v_rel, double tau_s, double dt_s) noexcept {
  // The construction follows RVO2-3D's Agent::computeNewVelocity, written for signed distances.
  const Eigen::Vector3d p = o_A - o_m;
  const double dist_sq = p.squaredNorm();
  const double radius = r_m + r_A;
  const double radius_sq = radius * radius;
  VelocityObstacle vo{};

  if (dist_sq <= radius_sq) {
    // Already overlapping: escape within one control period.
    const Eigen::Vector3d w = v_rel - p / dt_s;
    const double w_length = w.norm();
    vo.normal = w_length > 0.0 ? Eigen::Vector3d(w / w_length) : Eigen::Vector3d(-p.normalized());
    if (!vo.normal.allFinite()) vo.normal = Eigen::Vector3d::UnitX();  // coincident centres
    vo.omega = (radius / dt_s - w_length) * vo.normal;
    vo.psi = (std::sqrt(dist_sq) - radius) / tau_s;
    vo.overlapping = true;
    return vo;
  }

  const Eigen::Vector3d w = v_rel - p / tau_s;  // from the cut-off centre to v
  const double w_length_sq = w.squaredNorm();
  const double dot = w.dot(p);
  double signed_distance;
  if (dot < 0.0 && dot * dot > radius_sq * w_length_sq) {
    // Closest boundary point is on the cut-off sphere (centre p/tau, radius R/tau).
    const double w_length = std::sqrt(w_length_sq);
    vo.normal = w / w_length;
    signed_distance = w_length - radius / tau_s;
  } else {
    // Closest boundary point is on the cone's side: v - t p is the offset from the axis point.
    const double a = dist_sq;
    const double b = p.dot(v_rel);
    const double c = v_rel.squaredNorm() - p.cross(v_rel).squaredNorm() / (dist_sq - radius_sq);
    const double discriminant = b * b - a * c;
    const double t = (b + std::sqrt(discriminant > 0.0 ? discriminant : 0.0)) / a;
    const Eigen::Vector3d side = v_rel - t * p;
    const double side_length = side.norm();
    if (side_length > 0.0) {
      vo.normal = side / side_length;
    } else {
      // v on the cone's axis: any direction perpendicular to p leaves equally fast.
      const Eigen::Vector3d any =
          std::abs(p.x()) < 0.9 * std::sqrt(dist_sq) ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
      vo.normal = p.cross(any).normalized();
    }
    signed_distance = side_length - radius * t;
  }
  vo.psi = signed_distance;
  vo.omega = -signed_distance * vo.normal;
  vo.overlapping = false;
  return vo;
}

HalfSpace orca_half_space(const VelocityObstacle& vo, const Eigen::Vector3d& v_m, double share) noexcept {
  return HalfSpace{vo.normal, vo.normal.dot(v_m + share * vo.omega)};
}

HalfSpace orca_relative_half_space(const VelocityObstacle& vo, const Eigen::Vector3d& v_rel) noexcept {
  return HalfSpace{vo.normal, vo.normal.dot(v_rel + vo.omega)};
}

Approach pair_approach(const Eigen::Vector3d& p, const Eigen::Vector3d& v_rel, double R) noexcept {
  Approach a{kNever_s, 0.0, 0.0, Eigen::Vector3d::UnitZ()};
  const double d2 = p.squaredNorm(), vv = v_rel.squaredNorm(), pv = p.dot(v_rel);
  const double d = std::sqrt(d2);
  a.closing_mps = d > 0.0 ? pv / d : 0.0;
  // Closest approach: S_m's offset from A's path (relative to A) at the moment of least distance.
  // (Opening: the closest is now.)
  const Eigen::Vector3d offset = pv > 0.0 ? Eigen::Vector3d(-p + (pv / vv) * v_rel) : Eigen::Vector3d(-p);
  a.miss_m = offset.norm();
  if (a.miss_m > 1e-12) {
    a.across = offset / a.miss_m;
  } else {
    const Eigen::Vector3d axis = vv > 0.0 ? Eigen::Vector3d(v_rel / std::sqrt(vv)) : Eigen::Vector3d::UnitX();
    a.across = axis.unitOrthogonal();
  }
  if (d2 <= R * R) {
    a.time_to_contact_s = 0.0;
    return a;
  }
  const double disc = pv * pv - vv * (d2 - R * R);
  if (pv > 0.0 && disc >= 0.0 && vv > 0.0) a.time_to_contact_s = (pv - std::sqrt(disc)) / vv;
  return a;
}

bool in_neighbour_region(const Eigen::Vector3d& o_m, double r_m, double speed_m, const Eigen::Vector3d& o_A, double r_A,
                         double speed_A, double tau_s) noexcept {
  const double reach = r_m + r_A + tau_s * (speed_m + speed_A);
  return (o_A - o_m).squaredNorm() <= reach * reach;
}

}  // namespace cfk
