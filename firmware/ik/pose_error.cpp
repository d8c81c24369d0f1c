#include "ik/pose_error.hpp"

#include <cmath>

#include "math/trig.hpp"

namespace cfk {

Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) noexcept {
  Eigen::Vector3d v(0.5 * (R(2, 1) - R(1, 2)), 0.5 * (R(0, 2) - R(2, 0)),
                    0.5 * (R(1, 0) - R(0, 1)));  // sin(angle) * axis
  double c = 0.5 * (R.trace() - 1.0);
  c = c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c);
  const double s = v.norm();
  if (c > -0.9) {
    if (s < 1e-12) return v;  // angle/sin(angle) = 1 to double precision
    return (atan2(s, c) / s) * v;
  }
  // Near pi the antisymmetric part vanishes; the axis comes from the symmetric part
  // (R + R^T)/2 - c I = (1 - c) a a^T, its largest column, signed to agree with v.
  const Eigen::Matrix3d B = 0.5 * (R + R.transpose()) - c * Eigen::Matrix3d::Identity();
  int k = 0;
  if (B(1, 1) > B(k, k)) k = 1;
  if (B(2, 2) > B(k, k)) k = 2;
  Eigen::Vector3d axis = B.col(k) / std::sqrt(B(k, k) * (1.0 - c));
  if (axis.dot(v) < 0.0) axis = -axis;
  return atan2(s, c) * axis;
}

Twist pose_error(const Pose& target, const Pose& current) noexcept {
  Twist e;
  e.head<3>() = target.p - current.p;
  e.tail<3>() = rotation_log(target.R * current.R.transpose());
  return e;
}

double pose_error_max_component(const Pose& target, const Twist& error) noexcept {
  const Eigen::Vector3d dp = target.R.transpose() * error.head<3>();
  const Eigen::Vector3d dr = target.R.transpose() * error.tail<3>();
  return dp.cwiseAbs().maxCoeff() > dr.cwiseAbs().maxCoeff() ? dp.cwiseAbs().maxCoeff() : dr.cwiseAbs().maxCoeff();
}

}  // namespace cfk
