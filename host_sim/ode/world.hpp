#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "drive/drive_node.hpp"
#include "scenario/scenario.hpp"

/// The physical stand-in for the Baxters of a scenario, on ODE: every arm body a rigid body with the
/// URDF's mass and inertia, joints as limited hinges, each driven by a position servo (ODE's hinge
/// motor with the URDF's velocity and effort limits) toward its drive's setpoint; gravity acts on
/// every body and is compensated exactly (an upward m·g at each centre of mass), the limit of
/// Baxter's model-based compensation. Torso, head and pedestal are static geometry; obstacles are
/// spheres moved along the scenario's trajectories. Collisions use the URDF's collision geometry
/// (cylinders), not the controller's spheres; contacts are detected and reported, and produce no
/// contact forces: a run with any contact has failed, and pushing bodies apart would hide it.

namespace cfk::sim {

enum class ContactKind { kArmArm, kArmObstacle, kArmBody };

struct ContactEvent {
  double t_s = 0.0;
  ContactKind kind = ContactKind::kArmArm;
  int arm = 0, body = 0;  ///< the arm part
  int other = 0;          ///< other arm, obstacle index, or robot whose static body was touched
  int other_body = 0;     ///< other arm's body (arm-arm)
  double depth_m = 0.0;
};

struct ContactReport {
  int contact_steps = 0;               ///< physics steps with at least one contact
  std::array<int, 3> pairs_by_kind{};  ///< contact pairs summed over steps, by ContactKind
  std::vector<int> pairs_by_arm;       ///< contact pairs summed over steps that involve each arm
  double max_depth_m = 0.0;
  std::vector<ContactEvent> first;  ///< the first kMaxEvents contacts
  static constexpr std::size_t kMaxEvents = 20;
};

class OdeWorld {
 public:
  /// Builds the scenario's robots at their initial joints. `physics_dt_s` is the step of the
  /// physics (the servo rate); `servo_gain` (1/s) the proportional gain of the position servo.
  OdeWorld(const Scenario& scenario, double physics_dt_s, double servo_gain = 300.0);
  ~OdeWorld();
  OdeWorld(const OdeWorld&) = delete;
  OdeWorld& operator=(const OdeWorld&) = delete;

  [[nodiscard]] int num_arms() const;
  void set_setpoint(int arm, const drive::Setpoint& setpoint);
  /// Physics from t_s to t_s + period_s: servos interpolate their setpoints linearly over the
  /// period, obstacles follow their trajectories, contacts are checked every step.
  void advance(double t_s, double period_s);

  [[nodiscard]] JointVector q(int arm) const;
  [[nodiscard]] JointVector qd(int arm) const;
  [[nodiscard]] JointVector effort(int arm) const;
  /// Pose of body `body` of `arm` in the world as ODE has it (to check against FK).
  [[nodiscard]] Pose body_pose(int arm, int body) const;
  [[nodiscard]] const ContactReport& contacts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cfk::sim
