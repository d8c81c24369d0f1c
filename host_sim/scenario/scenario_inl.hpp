#pragma once

#include <functional>

#include <Eigen/Geometry>

namespace cfk::sim {

namespace detail {
inline Pose waypoint_pose(const Waypoint& w, const std::function<Pose(const JointVector&)>& fk) {
  if (w.is_joints) return fk(w.q_rad);
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(w.rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(w.rpy_rad.y(), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(w.rpy_rad.x(), Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return Pose{R, w.xyz_m};
}
}  // namespace detail

template <typename Fk>
Pose task_target(const ArmTask& task, double t_s, Fk fk_tool) {
  const std::function<Pose(const JointVector&)> fk = fk_tool;
  if (task.waypoints.empty()) return fk(task.initial_rad);
  // Before the first waypoint the task moves from the initial pose toward it.
  Pose from = fk(task.initial_rad);
  double t_from = 0.0;
  for (const Waypoint& w : task.waypoints) {
    const Pose to = detail::waypoint_pose(w, fk);
    if (t_s <= w.t_s) {
      const double span = w.t_s - t_from;
      double u = span > 0.0 ? (t_s - t_from) / span : 1.0;
      u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
      const double s = u * u * (3.0 - 2.0 * u);  // smoothstep: at rest at every waypoint
      const Eigen::Quaterniond qa(from.R), qb(to.R);
      return Pose{qa.slerp(s, qb).toRotationMatrix(), from.p + s * (to.p - from.p)};
    }
    from = to;
    t_from = w.t_s;
  }
  return from;
}

}  // namespace cfk::sim
