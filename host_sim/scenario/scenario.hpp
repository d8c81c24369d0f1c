#pragma once

#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/controller.hpp"
#include "linux/config/json_field.hpp"

/// Scenario files (JSON): robots with base poses, arm tasks as timed end-effector waypoints,
/// obstacles as spheres with trajectories, the planner and its parameters. Host code: it may
/// allocate and throw; the firmware never sees a scenario, only Controller inputs.

namespace cfk::sim {

/// A bad scenario: the message names the file and the field ("robots[0].arms.right.waypoints[2].t").
using ScenarioError = config::FieldError;

/// A timed target: either a tool pose (position m, roll-pitch-yaw rad, world frame) or a joint
/// configuration whose tool pose is the target (convenient for reachable tasks).
struct Waypoint {
  double t_s = 0.0;
  bool is_joints = false;
  JointVector q_rad = JointVector::Zero();
  Eigen::Vector3d xyz_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_rad = Eigen::Vector3d::Zero();
};

struct ArmTask {
  JointVector initial_rad = JointVector::Zero();
  std::vector<Waypoint> waypoints;  ///< sorted by time; empty: the arm holds
};

struct RobotSpec {
  std::string name;
  RobotType type = RobotType::kBaxter;
  Pose base;
  /// The type's arms in its table's order (Baxter: left, right; a one-arm robot: arms[0]); the
  /// file names each by its table name ("left", "right", "arm").
  std::array<ArmTask, kMaxArmsPerRobot> arms;
};

/// An obstacle's centre over time; nothing of it is told to the controller but the measured
/// position and velocity of each instant.
struct Trajectory {
  enum class Kind { kStatic, kLinear, kWaypoints, kCircle } kind = Kind::kStatic;
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();       ///< static, linear
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  ///< linear
  double t0_s = 0.0;                                       ///< linear: starts moving at t0
  std::vector<std::pair<double, Eigen::Vector3d>> points;  ///< waypoints (t, xyz), linear between
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();      ///< circle
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double radius_m = 0.0, period_s = 1.0, phase_rad = 0.0;

  [[nodiscard]] Eigen::Vector3d position(double t_s) const;
};

struct ObstacleSpec {
  double radius_m = 0.1;
  Trajectory trajectory;
};

struct Scenario {
  std::string name;
  std::string description;
  double duration_s = 10.0;
  std::string planner_name = "cfk";  ///< cfk, paper, or none (the paper planner with alpha = 0)
  control::Parameters parameters;
  std::vector<RobotSpec> robots;
  std::vector<ObstacleSpec> obstacles;
};

/// Reads and checks a scenario file. Throws ScenarioError naming the field at fault.
Scenario load_scenario(const std::string& path);

/// Parses scenario text (the file's content); `name` is used in messages.
Scenario parse_scenario(const std::string& text, const std::string& name);

/// The scenario as a scenario file (JSON) that parse_scenario reads back to the same scenario
/// (numbers at full precision): a generated episode kept as a file, for cfk-run, cfk-sim or HIL.
std::string scenario_json(const Scenario& scenario);

/// A planner block as in a scenario file ({"type": "cfk", "cfk": {"tau": 0.8}, ...}) applied on top
/// of the scenario's planner (the programs' --planner-settings). Throws ScenarioError naming the field.
void apply_planner_settings(const std::string& json_text, Scenario& scenario);

using config::apply_planner;

/// The controller setup the scenario describes (every robot planned).
control::Setup controller_setup(const Scenario& scenario);

/// The controller the scenario describes (its robots and planner parameters). Throws ScenarioError
/// when the controller refuses them.
std::unique_ptr<control::Controller> make_controller(const Scenario& scenario);

/// Obstacle `spec` as a tracker would measure it at time t: its position, and its velocity as the
/// backward difference over the control period dt (zero at t = 0).
control::Obstacle measured_obstacle(const ObstacleSpec& spec, double t_s, double dt_s);

/// How the scenario's arms are numbered: robot by robot, each robot's arms in its type's order.
CellLayout cell_layout(const Scenario& scenario);

/// Arm `arm` of the scenario's cell with its robot's base folded into the mount, so that forward
/// kinematics gives world-frame poses. Throws on a bad generated model.
ArmModel world_arm_model(const Scenario& scenario, int arm);
/// The generated table of arm `arm`.
const ArmTable& arm_table(const Scenario& scenario, int arm);
/// The task of arm `arm`.
const ArmTask& arm_task(const Scenario& scenario, int arm);

/// How far an arm at joints q is from its task's final target (world frame).
struct GoalError {
  double position_m = 0.0;
  double orientation_rad = 0.0;
  /// The goal criterion of every run: within 1 cm and 0.05 rad.
  [[nodiscard]] bool reached() const { return control::at_goal(position_m, orientation_rad); }
};
GoalError goal_error(const ArmTask& task, const ArmModel& world_model, const JointVector& q);

/// The task side of one control cycle's inputs at time t: every arm `controller` plans gets its
/// task's target for t + dt (has_target when the task has waypoints; the others none), and the
/// obstacles are as measured at t. Joints and peer spheres are the caller's. One place for
/// cfk-run, cfk-controller and the fault suite's in-memory cell.
void set_task_inputs(const Scenario& scenario, const control::Controller& controller, double t_s, double dt_s,
                     control::Inputs& inputs);

/// Arm `arm`'s task target at time t as the controller takes it (world frame, unit quaternion);
/// `world_model` is world_arm_model(scenario, arm). One place for set_task_inputs, cfk-task and the
/// fault suite's task source.
ik::Target task_target_at(const Scenario& scenario, const ArmModel& world_model, int arm, double t_s);

/// The target pose of an arm's task at time t (smoothstep between waypoints, slerp for the
/// orientation); `fk_tool` gives the tool pose of a joint configuration (world frame).
template <typename Fk>
Pose task_target(const ArmTask& task, double t_s, Fk fk_tool);

}  // namespace cfk::sim

#include "scenario/scenario_inl.hpp"
