#pragma once

#include <vector>

#include <Eigen/Core>

#include "control/controller.hpp"
#include "scenario/scenario.hpp"

/// The sphere model of a scenario over time, as the avoidability oracle judges it: every arm's
/// spheres (the planner's own set, through the controller's cell model), the obstacles on their
/// whole known trajectories, the base-fixed spheres, and every pair of them that counts — an arm
/// sphere with an obstacle, with a base-fixed sphere it is not masked from, with another arm's
/// sphere. Contact is a gap below 0 (margin 0).

namespace cfk::sim::oracle {

enum class PairKind : std::uint8_t { kObstacle, kStatic, kArm };

/// One pair: sphere `sphere` of arm `arm` and obstacle / base-fixed sphere `other`, or sphere
/// `other_sphere` of arm `other` (> arm).
struct Pair {
  int arm = 0, sphere = 0;
  PairKind kind = PairKind::kObstacle;
  int other = 0, other_sphere = 0;
};

/// One arm at one configuration: its kinematics and its spheres' centres (world frame).
struct ArmState {
  ArmData data;
  std::vector<Eigen::Vector3d> centers;
};

class SphereWorld {
 public:
  /// The scenario's cell (its robots, its planner's sphere set). Throws ScenarioError when the
  /// controller refuses the scenario.
  explicit SphereWorld(const Scenario& scenario);

  [[nodiscard]] int num_arms() const { return controller_->num_arms(); }
  [[nodiscard]] const ArmModel& arm_model(int arm) const { return controller_->arm_model(arm); }
  [[nodiscard]] double period_s() const { return scenario_.parameters.period_s; }
  [[nodiscard]] double duration_s() const { return scenario_.duration_s; }
  [[nodiscard]] const std::vector<Pair>& pairs() const { return pairs_; }
  [[nodiscard]] int body_of(int arm, int sphere) const;
  [[nodiscard]] double radius(int arm, int sphere) const;
  /// The combined radius of a pair.
  [[nodiscard]] double radii(const Pair& p) const;
  [[nodiscard]] Eigen::Vector3d obstacle(int index, double t_s) const;

  void arm_state(int arm, const JointVector& q, ArmState& out) const;
  /// The other sphere's centre of pair p at time t (obstacle, base-fixed, or the other arm's).
  [[nodiscard]] Eigen::Vector3d other_center(const Pair& p, const std::vector<ArmState>& states, double t_s) const;
  /// Distance between the pair's centres less their radii (m).
  [[nodiscard]] double gap(const Pair& p, const std::vector<ArmState>& states, double t_s) const;

  /// The smallest gap over every pair with the arms at `q` (per arm) at time t; `worst` (optional)
  /// gets that pair's index.
  [[nodiscard]] double min_gap(const std::vector<JointVector>& q, double t_s, int* worst = nullptr) const;

 private:
  Scenario scenario_;
  std::unique_ptr<control::Controller> controller_;
  std::vector<Pair> pairs_;
};

}  // namespace cfk::sim::oracle
