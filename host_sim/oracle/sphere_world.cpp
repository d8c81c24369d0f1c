#include "oracle/sphere_world.hpp"

#include "kinematics/kinematics.hpp"

namespace cfk::sim::oracle {

SphereWorld::SphereWorld(const Scenario& scenario) : scenario_(scenario), controller_(make_controller(scenario)) {
  const control::CellModel& m = controller_->model();
  for (int a = 0; a < num_arms(); ++a) {
    for (int s = 0; s < m.num_arm_spheres(a); ++s) {
      for (int o = 0; o < static_cast<int>(scenario_.obstacles.size()); ++o)
        pairs_.push_back({a, s, PairKind::kObstacle, o, 0});
      for (int st = 0; st < m.statics().size(); ++st) {
        if (!m.masked(a, s, st)) pairs_.push_back({a, s, PairKind::kStatic, st, 0});
      }
      for (int b = a + 1; b < num_arms(); ++b) {
        for (int t = 0; t < m.num_arm_spheres(b); ++t) pairs_.push_back({a, s, PairKind::kArm, b, t});
      }
    }
  }
}

int SphereWorld::body_of(int arm, int sphere) const { return controller_->model().arm_sphere(arm, sphere).body; }

double SphereWorld::radius(int arm, int sphere) const { return controller_->model().arm_sphere(arm, sphere).radius_m; }

double SphereWorld::radii(const Pair& p) const {
  const double own = radius(p.arm, p.sphere);
  switch (p.kind) {
    case PairKind::kObstacle:
      return own + scenario_.obstacles[static_cast<std::size_t>(p.other)].radius_m;
    case PairKind::kStatic:
      return own + controller_->model().statics()[p.other].radius_m;
    case PairKind::kArm:
      return own + radius(p.other, p.other_sphere);
  }
  return own;
}

Eigen::Vector3d SphereWorld::obstacle(int index, double t_s) const {
  return scenario_.obstacles[static_cast<std::size_t>(index)].trajectory.position(t_s);
}

void SphereWorld::arm_state(int arm, const JointVector& q, ArmState& out) const {
  const control::CellModel& m = controller_->model();
  forward_kinematics(m.arm(arm), out.data, q);
  out.centers.resize(static_cast<std::size_t>(m.num_arm_spheres(arm)));
  for (int s = 0; s < m.num_arm_spheres(arm); ++s) {
    const SphereTable& t = m.arm_sphere(arm, s);
    out.centers[static_cast<std::size_t>(s)] =
        transform_point(out.data.body[static_cast<std::size_t>(t.body)], vector_from_table(t.center_m));
  }
}

Eigen::Vector3d SphereWorld::other_center(const Pair& p, const std::vector<ArmState>& states, double t_s) const {
  switch (p.kind) {
    case PairKind::kObstacle:
      return obstacle(p.other, t_s);
    case PairKind::kStatic:
      return controller_->model().statics()[p.other].center_m;
    case PairKind::kArm:
      return states[static_cast<std::size_t>(p.other)].centers[static_cast<std::size_t>(p.other_sphere)];
  }
  return Eigen::Vector3d::Zero();
}

double SphereWorld::gap(const Pair& p, const std::vector<ArmState>& states, double t_s) const {
  const Eigen::Vector3d& c = states[static_cast<std::size_t>(p.arm)].centers[static_cast<std::size_t>(p.sphere)];
  return (c - other_center(p, states, t_s)).norm() - radii(p);
}

double SphereWorld::min_gap(const std::vector<JointVector>& q, double t_s, int* worst) const {
  std::vector<ArmState> states(static_cast<std::size_t>(num_arms()));
  for (int a = 0; a < num_arms(); ++a)
    arm_state(a, q[static_cast<std::size_t>(a)], states[static_cast<std::size_t>(a)]);
  double best = 1e9;
  for (std::size_t i = 0; i < pairs_.size(); ++i) {
    const double g = gap(pairs_[i], states, t_s);
    if (g < best) {
      best = g;
      if (worst != nullptr) *worst = static_cast<int>(i);
    }
  }
  return best;
}

}  // namespace cfk::sim::oracle
