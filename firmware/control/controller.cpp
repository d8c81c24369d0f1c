#include "control/controller.hpp"

#include "control/input_checks.hpp"

namespace cfk::control {
namespace {

/// An arm whose commanded joint speeds are all below this (rad/s) has come to rest.
constexpr double kAtRest_radps = 1e-3;

}  // namespace

SetupStatus Controller::configure(const Setup& setup) noexcept {
  configured_ = false;
  const SetupStatus status = model_.build(setup);
  if (status != SetupStatus::kOk) return status;
  for (int a = 0; a < kMaxArms; ++a) {
    const auto ua = static_cast<unsigned>(a);
    last_qd_[ua].setZero();
    last_q_cmd_valid_[ua] = false;
    holding_[ua] = false;
    memory_[ua] = CfkMemory{};
    planned_.planned[ua] = false;
    spheres_.arm[ua].clear();
  }
  cycle_ = 0;
  configured_ = true;
  return SetupStatus::kOk;
}

int Controller::planned_spheres(WorldSphere* out, int capacity) const noexcept {
  const double dt = model_.parameters().period_s;
  int n = 0;
  for (int a = 0; a < num_arms(); ++a) {
    const auto ua = static_cast<unsigned>(a);
    if (!planned_.planned[ua]) continue;
    for (int m = 0; m < spheres_.arm[ua].size() && n < capacity; ++m) {
      const Sphere& p = planned_.arm[ua][static_cast<unsigned>(m)];
      out[n] = p;
      out[n].center_m = p.center_m + p.velocity_mps * dt;  // the sphere at the commanded setpoint
      ++n;
    }
  }
  return n;
}

void Controller::hold_arm(int arm, const JointVector& q, ArmStatus status, ArmOutput& out) noexcept {
  const auto ua = static_cast<unsigned>(arm);
  const ArmModel& model = model_.arm(arm);
  const Parameters& p = model_.parameters();
  const double dv = p.acceleration_limit_radps2 * p.period_s;
  JointVector qd = last_qd_[ua];
  for (int i = 0; i < kNumJoints; ++i) qd(i) = qd(i) > dv ? qd(i) - dv : (qd(i) < -dv ? qd(i) + dv : 0.0);
  out.q_cmd_rad = (q + qd * p.period_s).cwiseMax(model.lower_rad).cwiseMin(model.upper_rad);
  out.qd_cmd_radps = (out.q_cmd_rad - q) / p.period_s;
  out.status = status;
  out.diagnostics = ArmDiagnostics{};
}

void Controller::step(const Inputs& inputs, Outputs& outputs) noexcept {
  if (!configured_) {
    for (auto& arm : outputs.arms) arm = ArmOutput{};
    return;
  }
  ++cycle_;
  const Parameters& p = model_.parameters();
  const InputFault world = world_fault(inputs);

  // Every arm's spheres now: positions from the measured joints, velocities J_m qd; then the one
  // list of what they may meet.
  for (int a = 0; a < num_arms(); ++a) {
    const auto ua = static_cast<unsigned>(a);
    const ArmInput& in = inputs.arms[ua];
    planned_.planned[ua] = false;
    joints_valid_[ua] = in.q_rad.allFinite() && in.qd_radps.allFinite();
    const bool usable = plans_arm(a) && joints_valid_[ua];
    if (usable) current_q_[ua] = in.q_rad.cwiseMax(model_.arm(a).lower_rad).cwiseMin(model_.arm(a).upper_rad);
    set_arm_spheres(model_, a, usable, current_q_[ua], in.qd_radps, spheres_);
  }
  collect_others(model_, inputs, spheres_);

  // The cfk planner's evasion search runs for one arm a cycle (a bounded cycle): the first, in
  // turn from this cycle's, of those that wanted it last cycle, or if none did, the first that
  // wants it now. The others go on with the evasion under way.
  int search_arm = -1;
  for (int i = 0; i < num_arms() && search_arm < 0; ++i) {
    const int a = static_cast<int>((cycle_ + static_cast<std::uint64_t>(i)) % static_cast<std::uint64_t>(num_arms()));
    if (plans_arm(a) && memory_[static_cast<unsigned>(a)].wants_search) search_arm = a;
  }
  bool searched = false;

  for (int a = 0; a < num_arms(); ++a) {
    const auto ua = static_cast<unsigned>(a);
    const ArmInput& in = inputs.arms[ua];
    ArmOutput& out = outputs.arms[ua];
    if (!plans_arm(a)) {
      // Another controller's arm: nothing to command here (its spheres came in as peer spheres).
      out = ArmOutput{};
      out.q_cmd_rad = joint_midpoint(model_.arm(a));
      continue;
    }
    if (!joints_valid_[ua]) {
      // No trustworthy joint reading: repeat the last command, at rest.
      out.q_cmd_rad = last_q_cmd_valid_[ua] ? last_q_cmd_[ua] : joint_midpoint(model_.arm(a));
      out.qd_cmd_radps.setZero();
      out.status = ArmStatus::kInvalidInput;
      out.diagnostics = ArmDiagnostics{};
      out.diagnostics.input_fault = InputFault::kNonFiniteJoints;
      last_qd_[ua].setZero();
      continue;
    }
    const JointVector& q = current_q_[ua];
    const InputFault target = in.has_target ? target_fault(model_, a, in.target) : InputFault::kNone;
    if (world != InputFault::kNone) {
      // Nothing about the world can be trusted: stop in place.
      hold_arm(a, q, ArmStatus::kInvalidInput, out);
      out.diagnostics.input_fault = world;
    } else if (p.planner == Planner::kPaper) {
      if (target != InputFault::kNone) {
        hold_arm(a, q, ArmStatus::kInvalidInput, out);
        out.diagnostics.input_fault = target;
      } else if (!in.has_target) {
        hold_arm(a, q, ArmStatus::kHolding, out);
      } else {
        plan_paper(model_, spheres_, planned_, inputs, a, q, last_qd_[ua], cycle_, out);
      }
    } else {
      // The cfk planner: the target, or (none, or refused) where the arm began to hold — it
      // still yields to what comes at it and returns there.
      Aim aim;
      if (in.has_target && target == InputFault::kNone) {
        aim.pose = Pose{in.target.orientation.toRotationMatrix(), in.target.position_m};
        holding_[ua] = false;
      } else {
        // Where it holds is where it comes to rest: until then it stops (not a way back); from
        // then on it holds that tool pose and returns there after yielding.
        if (!holding_[ua]) {
          hold_pose_[ua] = spheres_.kinematics[ua].tool;
          holding_[ua] = last_qd_[ua].cwiseAbs().maxCoeff() < kAtRest_radps;
        }
        aim.pose = hold_pose_[ua];
        aim.holding = true;
        aim.stopping = !holding_[ua];
      }
      const bool may_search = search_arm >= 0 ? a == search_arm : !searched;
      searched = plan_cfk(model_, spheres_, a, q, last_qd_[ua], aim, may_search, memory_[ua], out) || searched;
      if (target != InputFault::kNone) {
        out.status = ArmStatus::kInvalidInput;
        out.diagnostics.input_fault = target;
      }
    }
    if (!out.q_cmd_rad.allFinite() || !out.qd_cmd_radps.allFinite()) {
      hold_arm(a, q, ArmStatus::kInvalidInput, out);
      out.diagnostics.input_fault = InputFault::kNonFiniteOutput;
    }
    last_qd_[ua] = out.qd_cmd_radps;
    last_q_cmd_[ua] = out.q_cmd_rad;
    last_q_cmd_valid_[ua] = true;

    // This arm's plan is now known to the arms after it (the paper planner) and to the broadcast.
    ArmSpheres at_setpoint;
    const int n = arm_spheres(a, out.q_cmd_rad, at_setpoint);
    for (int m = 0; m < n; ++m) {
      Sphere& w = planned_.arm[ua][static_cast<unsigned>(m)];
      w = spheres_.arm[ua][m];
      w.velocity_mps = (at_setpoint[m].center_m - w.center_m) / p.period_s;
    }
    planned_.planned[ua] = true;
  }
}

}  // namespace cfk::control
