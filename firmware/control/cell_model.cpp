#include "control/cell_model.hpp"

#include <cmath>

#include "generated/baxter_model.hpp"
#include "kinematics/kinematics.hpp"

namespace cfk::control {
namespace {

bool finite(const CfkParameters& c) {
  return std::isfinite(c.tau_s) && c.tau_s > 0.0 && std::isfinite(c.orca_rate) && c.orca_rate > 0.0 &&
         c.orca_rate <= 1.0 && std::isfinite(c.margin_m) && c.margin_m >= 0.0 &&
         std::isfinite(c.orientation_weight_m) && c.orientation_weight_m >= 0.0 && std::isfinite(c.smoothness_weight) &&
         c.smoothness_weight >= 0.0 && std::isfinite(c.jerk_limit_radps3) && c.jerk_limit_radps3 > 0.0 &&
         std::isfinite(c.acceleration_margin_radps2) && c.acceleration_margin_radps2 >= 0.0 &&
         std::isfinite(c.deviation_weight) && c.deviation_weight > 0.0 && std::isfinite(c.reference_damping) &&
         c.reference_damping > 0.0 && std::isfinite(c.slack_weight) && c.slack_weight > 0.0 &&
         std::isfinite(c.slack_linear) && c.slack_linear >= 0.0 && std::isfinite(c.convergence_time_s) &&
         c.convergence_time_s > 0.0 && std::isfinite(c.task_speed_mps) && c.task_speed_mps > 0.0 &&
         std::isfinite(c.task_rate_radps) && c.task_rate_radps > 0.0 && std::isfinite(c.task_acceleration_mps2) &&
         c.task_acceleration_mps2 > 0.0 && std::isfinite(c.task_angular_acceleration_radps2) &&
         c.task_angular_acceleration_radps2 > 0.0 && std::isfinite(c.stall_time_s) && c.stall_time_s > 0.0 &&
         std::isfinite(c.escape_rate_radps) && c.escape_rate_radps >= 0.0 && std::isfinite(c.clearance_distance_m) &&
         c.clearance_distance_m > 0.0 && std::isfinite(c.clearance_rate_radps) && c.clearance_rate_radps >= 0.0 &&
         std::isfinite(c.escape_time_s) && c.escape_time_s >= 0.0 && std::isfinite(c.anticipation) &&
         (c.anticipation == 0.0 || c.anticipation > 1.0) && std::isfinite(c.max_tau_s) && c.max_tau_s >= c.tau_s &&
         std::isfinite(c.escape_acceleration_share) && c.escape_acceleration_share > 0.0 &&
         c.escape_acceleration_share <= 1.0 && std::isfinite(c.evasion_horizon_s) && c.evasion_horizon_s > 0.0 &&
         std::isfinite(c.evasion_gain_m) && c.evasion_gain_m >= 0.0;
}

bool finite(const Parameters& p) {
  return std::isfinite(p.period_s) && p.period_s > 0.0 && std::isfinite(p.tau_s) && p.tau_s > 0.0 && p.particles >= 1 &&
         p.particles <= kMaxParticles && p.pso_iterations >= 0 && p.pso_iterations <= kMaxPsoIterations &&
         std::isfinite(p.alpha) && std::isfinite(p.beta) && p.lambda.allFinite() && std::isfinite(p.epsilon_mps) &&
         std::isfinite(p.margin_m) && p.margin_m >= 0.0 && std::isfinite(p.c1) && std::isfinite(p.c2) &&
         std::isfinite(p.seed_spread_rad) && p.seed_spread_rad >= 0.0 && std::isfinite(p.acceleration_limit_radps2) &&
         p.acceleration_limit_radps2 > 0.0 && p.ik_iterations >= 2 && p.ik_iterations <= kMaxIkIterations &&
         finite(p.cfk) && p.cfk.acceleration_margin_radps2 < p.acceleration_limit_radps2;
}

}  // namespace

SetupStatus CellModel::build(const Setup& setup) noexcept {
  built_ = false;
  if (setup.num_robots < 1 || setup.num_robots > kMaxRobots) return SetupStatus::kBadRobotCount;
  if (!finite(setup.parameters)) return SetupStatus::kBadParameters;
  setup_ = setup;
  num_arms_ = kArmsPerRobot * setup.num_robots;
  spheres_ = setup.parameters.spheres == SphereModel::kPaper ? &generated::kBaxterSpheresPaper
                                                             : &generated::kBaxterSpheresTight;
  const double dv = setup.parameters.acceleration_limit_radps2 * setup.parameters.period_s;
  statics_.clear();
  for (int r = 0; r < setup.num_robots; ++r) {
    const Pose& base = setup.robot_base[static_cast<unsigned>(r)];
    if (!base.R.allFinite() || !base.p.allFinite()) return SetupStatus::kBadParameters;
    for (int side = 0; side < kArmsPerRobot; ++side) {
      const auto ua = static_cast<unsigned>(kArmsPerRobot * r + side);
      ArmModel& model = models_[ua];
      if (make_arm_model(generated::kBaxter.arms[static_cast<unsigned>(side)], model) != ModelStatus::kOk) {
        return SetupStatus::kBadModel;
      }
      model.mount = base * model.mount;
      // Reach: the shoulder (joint 0's origin) to the tool can be no longer than the chain's links.
      shoulder_[ua] = (model.mount * model.origin[0]).p;
      double reach = model.tool.p.norm();
      for (int k = 1; k < kNumJoints; ++k) reach += model.origin[static_cast<unsigned>(k)].p.norm();
      reach_m_[ua] = reach;
      speed_margin_mps_[ua] = reach * std::sqrt(static_cast<double>(kNumJoints)) * dv;
    }
    for (int s = 0; s < spheres_->num_static_spheres; ++s) {
      const SphereTable& t = spheres_->static_spheres[static_cast<unsigned>(s)];
      if (!statics_.push_back(
              WorldSphere{transform_point(base, vector_from_table(t.center_m)), t.radius_m, Eigen::Vector3d::Zero()})) {
        return SetupStatus::kBadModel;  // codegen keeps each robot's set within kMaxStaticSpheres
      }
      static_robot_[static_cast<unsigned>(statics_.size() - 1)] = r;
    }
  }
  for (int side = 0; side < kArmsPerRobot; ++side) {
    for (int m = 0; m < spheres_->num_arm_spheres[static_cast<unsigned>(side)]; ++m) {
      const SphereTable& t = spheres_->arm_spheres[static_cast<unsigned>(side)][static_cast<unsigned>(m)];
      on_first_axis_[static_cast<unsigned>(side)][static_cast<unsigned>(m)] =
          t.body == 0 &&
          models_[static_cast<unsigned>(side)].axis[0].cross(vector_from_table(t.center_m)).norm() < 1e-12;
    }
  }
  built_ = true;
  return SetupStatus::kOk;
}

int CellModel::num_arm_spheres(int arm) const noexcept {
  return spheres_ == nullptr ? 0 : spheres_->num_arm_spheres[static_cast<unsigned>(arm % kArmsPerRobot)];
}

const SphereTable& CellModel::arm_sphere(int arm, int sphere) const noexcept {
  return spheres_->arm_spheres[static_cast<unsigned>(arm % kArmsPerRobot)][static_cast<unsigned>(sphere)];
}

bool CellModel::masked(int arm, int sphere, int s) const noexcept {
  if (on_first_axis_[static_cast<unsigned>(arm % kArmsPerRobot)][static_cast<unsigned>(sphere)]) return true;
  const int robot = arm / kArmsPerRobot;
  if (static_robot_[static_cast<unsigned>(s)] != robot) return false;
  const int local = s - robot * spheres_->num_static_spheres;
  return ((arm_sphere(arm, sphere).static_mask >> local) & 1U) != 0U;
}

int arm_spheres(const CellModel& model, int arm, const JointVector& q, ArmSpheres& out) noexcept {
  out.clear();
  if (!model.built() || arm < 0 || arm >= model.num_arms()) return 0;
  ArmData data;
  forward_kinematics(model.arm(arm), data, q);
  for (int m = 0; m < model.num_arm_spheres(arm); ++m) {
    const SphereTable& t = model.arm_sphere(arm, m);
    const WorldSphere w{transform_point(data.body[static_cast<unsigned>(t.body)], vector_from_table(t.center_m)),
                        t.radius_m, Eigen::Vector3d::Zero()};
    if (!out.push_back(w)) break;  // codegen refuses a sphere set beyond kMaxSpheresPerArm
  }
  return out.size();
}

}  // namespace cfk::control
