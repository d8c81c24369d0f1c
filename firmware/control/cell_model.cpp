#include "control/cell_model.hpp"

#include <cmath>

#include "control/parameter_check.hpp"
#include "kinematics/kinematics.hpp"

namespace cfk::control {
namespace {

const SphereSetTable& sphere_set(RobotType type, SphereModel m) {
  const RobotModelTables& t = robot_model(type);
  return m == SphereModel::kPaper ? *t.paper_spheres : *t.tight_spheres;
}

bool statics_overlap(const Setup& setup, int a, int b) {
  const SphereSetTable& set_a = sphere_set(setup.robot_type[static_cast<unsigned>(a)], setup.parameters.spheres);
  const SphereSetTable& set_b = sphere_set(setup.robot_type[static_cast<unsigned>(b)], setup.parameters.spheres);
  for (int i = 0; i < set_a.num_static_spheres; ++i) {
    const SphereTable& si = set_a.static_spheres[static_cast<unsigned>(i)];
    const Eigen::Vector3d ci =
        transform_point(setup.robot_base[static_cast<unsigned>(a)], vector_from_table(si.center_m));
    for (int j = 0; j < set_b.num_static_spheres; ++j) {
      const SphereTable& sj = set_b.static_spheres[static_cast<unsigned>(j)];
      const Eigen::Vector3d cj =
          transform_point(setup.robot_base[static_cast<unsigned>(b)], vector_from_table(sj.center_m));
      if ((ci - cj).norm() < si.radius_m + sj.radius_m) return true;
    }
  }
  return false;
}

}  // namespace

bool overlapping_robots(const Setup& setup, int& first, int& second) noexcept {
  const int robots = setup.num_robots < kMaxRobots ? setup.num_robots : kMaxRobots;
  for (int a = 0; a < robots; ++a) {
    for (int b = a + 1; b < robots; ++b) {
      if (statics_overlap(setup, a, b)) {
        first = a;
        second = b;
        return true;
      }
    }
  }
  return false;
}

SetupStatus CellModel::build(const Setup& setup) noexcept {
  built_ = false;
  for (int r = 0; r < setup.num_robots && r < kMaxRobots; ++r) {
    if (static_cast<int>(setup.robot_type[static_cast<unsigned>(r)]) >= kNumRobotTypes) {
      return SetupStatus::kUnknownRobotType;
    }
  }
  if (!make_cell_layout(setup.robot_type, setup.num_robots, layout_)) return SetupStatus::kBadRobotCount;
  if (check_parameters(setup.parameters) != ParameterFault::kNone) return SetupStatus::kBadParameters;
  setup_ = setup;
  const double dv = setup.parameters.acceleration_limit_radps2 * setup.parameters.period_s;
  statics_.clear();
  for (int r = 0; r < setup.num_robots; ++r) {
    const Pose& base = setup.robot_base[static_cast<unsigned>(r)];
    if (!base.R.allFinite() || !base.p.allFinite()) return SetupStatus::kBadParameters;
    const SphereSetTable& spheres = sphere_set(setup.robot_type[static_cast<unsigned>(r)], setup.parameters.spheres);
    spheres_[static_cast<unsigned>(r)] = &spheres;
    for (int side = 0; side < layout_.arms_of(r); ++side) {
      const auto ua = static_cast<unsigned>(layout_.arm(r, side));
      ArmModel& model = models_[ua];
      if (make_arm_model(arm_table(static_cast<int>(ua)), model) != ModelStatus::kOk) return SetupStatus::kBadModel;
      for (int m = 0; m < spheres.num_arm_spheres[static_cast<unsigned>(side)]; ++m) {
        const SphereTable& t = spheres.arm_spheres[static_cast<unsigned>(side)][static_cast<unsigned>(m)];
        on_first_axis_[ua][static_cast<unsigned>(m)] =
            t.body == 0 && model.axis[0].cross(vector_from_table(t.center_m)).norm() < 1e-12;
      }
      model.mount = base * model.mount;
      // Reach: the shoulder (joint 0's origin) to the tool can be no longer than the chain's links.
      shoulder_[ua] = (model.mount * model.origin[0]).p;
      double reach = model.tool.p.norm();
      for (int k = 1; k < kNumJoints; ++k) reach += model.origin[static_cast<unsigned>(k)].p.norm();
      reach_m_[ua] = reach;
      speed_margin_mps_[ua] = reach * std::sqrt(static_cast<double>(kNumJoints)) * dv;
    }
    static_first_[static_cast<unsigned>(r)] = statics_.size();
    for (int s = 0; s < spheres.num_static_spheres; ++s) {
      const SphereTable& t = spheres.static_spheres[static_cast<unsigned>(s)];
      if (!statics_.push_back(
              WorldSphere{transform_point(base, vector_from_table(t.center_m)), t.radius_m, Eigen::Vector3d::Zero()})) {
        return SetupStatus::kBadModel;  // codegen keeps each robot's set within kMaxStaticSpheres
      }
      static_robot_[static_cast<unsigned>(statics_.size() - 1)] = r;
    }
  }
  int first = 0, second = 0;
  if (overlapping_robots(setup, first, second)) return SetupStatus::kRobotsOverlap;
  built_ = true;
  return SetupStatus::kOk;
}

const ArmTable& CellModel::arm_table(int arm) const noexcept {
  const auto ua = static_cast<unsigned>(arm);
  return robot_model(setup_.robot_type[static_cast<unsigned>(layout_.robot_of[ua])])
      .robot->arms[static_cast<unsigned>(layout_.side_of[ua])];
}

int CellModel::num_arm_spheres(int arm) const noexcept {
  const auto ua = static_cast<unsigned>(arm);
  const SphereSetTable* set = spheres_[static_cast<unsigned>(layout_.robot_of[ua])];
  return set == nullptr ? 0 : set->num_arm_spheres[static_cast<unsigned>(layout_.side_of[ua])];
}

const SphereTable& CellModel::arm_sphere(int arm, int sphere) const noexcept {
  const auto ua = static_cast<unsigned>(arm);
  return spheres_[static_cast<unsigned>(layout_.robot_of[ua])]
      ->arm_spheres[static_cast<unsigned>(layout_.side_of[ua])][static_cast<unsigned>(sphere)];
}

bool CellModel::masked(int arm, int sphere, int s) const noexcept {
  if (on_first_axis_[static_cast<unsigned>(arm)][static_cast<unsigned>(sphere)]) return true;
  const int robot = robot_of(arm);
  if (static_robot_[static_cast<unsigned>(s)] != robot) return false;
  const int local = s - static_first_[static_cast<unsigned>(robot)];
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
