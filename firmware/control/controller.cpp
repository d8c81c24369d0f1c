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
    ArmState& st = arms_[ua];
    st.last_qd.setZero();
    st.last_q_cmd_valid = false;
    st.memory = CfkMemory{};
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
  JointVector qd = arms_[ua].last_qd;
  for (int i = 0; i < kNumJoints; ++i) qd(i) = qd(i) > dv ? qd(i) - dv : (qd(i) < -dv ? qd(i) + dv : 0.0);
  out.q_cmd_rad = (q + qd * p.period_s).cwiseMax(model.lower_rad).cwiseMin(model.upper_rad);
  out.qd_cmd_radps = (out.q_cmd_rad - q) / p.period_s;
  out.status = status;
  out.diagnostics = ArmDiagnostics{};
}

void Controller::measure_spheres(const Inputs& inputs) noexcept {
  for (int a = 0; a < num_arms(); ++a) {
    const auto ua = static_cast<unsigned>(a);
    const ArmInput& in = inputs.arms[ua];
    ArmState& st = arms_[ua];
    planned_.planned[ua] = false;
    st.joints_valid = in.q_rad.allFinite() && in.qd_radps.allFinite();
    const bool usable = plans_arm(a) && st.joints_valid;
    if (usable) st.q = in.q_rad.cwiseMax(model_.arm(a).lower_rad).cwiseMin(model_.arm(a).upper_rad);
    set_arm_spheres(model_, a, usable, st.q, in.qd_radps, spheres_);
  }
  collect_others(model_, inputs, spheres_);
}

int Controller::search_arm() const noexcept {
  // The cfk planner's evasion search runs for one arm a cycle (a bounded cycle): the first, in
  // turn from this cycle's, of those that wanted it last cycle, or if none did, the first that
  // wants it now. The others go on with the evasion under way.
  for (int i = 0; i < num_arms(); ++i) {
    const int a = static_cast<int>((cycle_ + static_cast<std::uint64_t>(i)) % static_cast<std::uint64_t>(num_arms()));
    if (plans_arm(a) && arms_[static_cast<unsigned>(a)].memory.wants_search) return a;
  }
  return -1;
}

Aim Controller::cfk_aim(int arm, const ArmInput& in, InputFault target) noexcept {
  const auto ua = static_cast<unsigned>(arm);
  CfkMemory& m = arms_[ua].memory;
  Aim aim;
  if (in.has_target && target == InputFault::kNone) {
    aim.pose = Pose{in.target.orientation.toRotationMatrix(), in.target.position_m};
    m.holding = false;
    return aim;
  }
  // Where it holds is where it comes to rest: until then it stops (not a way back); from then on
  // it holds that tool pose and returns there after yielding.
  if (!m.holding) {
    m.hold_pose = spheres_.kinematics[ua].tool;
    m.holding = arms_[ua].last_qd.cwiseAbs().maxCoeff() < kAtRest_radps;
  }
  aim.pose = m.hold_pose;
  aim.holding = true;
  aim.stopping = !m.holding;
  return aim;
}

bool Controller::step_arm(int a, const Inputs& inputs, InputFault world, bool may_search, ArmOutput& out) noexcept {
  const auto ua = static_cast<unsigned>(a);
  const ArmInput& in = inputs.arms[ua];
  ArmState& st = arms_[ua];
  if (!st.joints_valid) {
    // No trustworthy joint reading: repeat the last command, at rest.
    out.q_cmd_rad = st.last_q_cmd_valid ? st.last_q_cmd : joint_midpoint(model_.arm(a));
    out.qd_cmd_radps.setZero();
    out.status = ArmStatus::kInvalidInput;
    out.diagnostics = ArmDiagnostics{};
    out.diagnostics.input_fault = InputFault::kNonFiniteJoints;
    st.last_qd.setZero();
    return false;
  }
  const JointVector& q = st.q;
  const InputFault target = in.has_target ? target_fault(model_, a, in.target) : InputFault::kNone;
  bool searched = false;
  if (world != InputFault::kNone) {
    // Nothing about the world can be trusted: stop in place.
    hold_arm(a, q, ArmStatus::kInvalidInput, out);
    out.diagnostics.input_fault = world;
  } else if (model_.parameters().planner == Planner::kPaper) {
    if (target != InputFault::kNone) {
      hold_arm(a, q, ArmStatus::kInvalidInput, out);
      out.diagnostics.input_fault = target;
    } else if (!in.has_target) {
      hold_arm(a, q, ArmStatus::kHolding, out);
    } else {
      plan_paper(model_, spheres_, planned_, inputs, a, q, st.last_qd, cycle_, out);
    }
  } else {
    // The cfk planner: the target, or (none, or refused) where the arm began to hold — it still
    // yields to what comes at it and returns there.
    const Aim aim = cfk_aim(a, in, target);
    searched = plan_cfk(model_, spheres_, a, q, st.last_qd, aim, may_search, st.memory, out);
    if (target != InputFault::kNone) {
      out.status = ArmStatus::kInvalidInput;
      out.diagnostics.input_fault = target;
    }
  }
  if (!out.q_cmd_rad.allFinite() || !out.qd_cmd_radps.allFinite()) {
    hold_arm(a, q, ArmStatus::kInvalidInput, out);
    out.diagnostics.input_fault = InputFault::kNonFiniteOutput;
  }
  st.last_qd = out.qd_cmd_radps;
  st.last_q_cmd = out.q_cmd_rad;
  st.last_q_cmd_valid = true;
  return searched;
}

void Controller::publish_plan(int a, const ArmOutput& out) noexcept {
  const auto ua = static_cast<unsigned>(a);
  const double dt = model_.parameters().period_s;
  ArmSpheres at_setpoint;
  const int n = arm_spheres(a, out.q_cmd_rad, at_setpoint);
  for (int m = 0; m < n; ++m) {
    Sphere& w = planned_.arm[ua][static_cast<unsigned>(m)];
    w = spheres_.arm[ua][m];
    w.velocity_mps = (at_setpoint[m].center_m - w.center_m) / dt;
  }
  planned_.planned[ua] = true;
}

void Controller::step(const Inputs& inputs, Outputs& outputs) noexcept {
  if (!configured_) {
    for (auto& arm : outputs.arms) arm = ArmOutput{};
    return;
  }
  ++cycle_;
  const InputFault world = world_fault(inputs);
  measure_spheres(inputs);
  const int searcher = search_arm();
  bool searched = false;
  for (int a = 0; a < num_arms(); ++a) {
    ArmOutput& out = outputs.arms[static_cast<unsigned>(a)];
    if (!plans_arm(a)) {
      // Another controller's arm: nothing to command here (its spheres came in as peer spheres).
      out = ArmOutput{};
      out.q_cmd_rad = joint_midpoint(model_.arm(a));
      continue;
    }
    const bool may_search = searcher >= 0 ? a == searcher : !searched;
    searched = step_arm(a, inputs, world, may_search, out) || searched;
    if (arms_[static_cast<unsigned>(a)].joints_valid) publish_plan(a, out);
  }
}

}  // namespace cfk::control
