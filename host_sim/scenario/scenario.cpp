#include "scenario/scenario.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "linux/config/json_field.hpp"

#include "ik/pose_error.hpp"
#include "kinematics/kinematics.hpp"

namespace cfk::sim {
namespace {

using config::Field;
using config::Json;
using config::parse_json;
using config::parse_pose;

/// Joints within the URDF limits of `arm` (a joint configuration the arm cannot take is known to
/// be unreachable before the run: refused, naming the joint).
JointVector joints_within_limits(const Field& f, const ArmTable& arm) {
  const JointVector q = f.vector<kNumJoints>();
  for (int j = 0; j < kNumJoints; ++j) {
    const JointTable& joint = arm.joints[static_cast<std::size_t>(j)];
    if (q(j) < joint.lower_rad || q(j) > joint.upper_rad) {
      char range[96];
      std::snprintf(range, sizeof range, " [%.4f, %.4f] rad", joint.lower_rad, joint.upper_rad);
      f.at(static_cast<std::size_t>(j))
          .fail(std::to_string(q(j)) + " rad is beyond " + joint.name + "'s limits" + range);
    }
  }
  return q;
}

ArmTask parse_arm(const Field& f, const ArmTable& side) {
  f.keys({"initial_joints", "waypoints"});
  ArmTask task;
  task.initial_rad = joints_within_limits(f.at("initial_joints"), side);
  if (f.has("waypoints")) {
    const Field list = f.at("waypoints");
    double last_t = 0.0;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Field w = list.at(i);
      w.keys({"t", "joints", "xyz", "rpy"});
      Waypoint wp;
      wp.t_s = w.at("t").number();
      if (wp.t_s < last_t) w.at("t").fail("waypoint times must not decrease");
      last_t = wp.t_s;
      if (w.has("joints") == w.has("xyz")) w.fail("needs exactly one of 'joints' or 'xyz' (with 'rpy')");
      if (w.has("joints")) {
        wp.is_joints = true;
        wp.q_rad = joints_within_limits(w.at("joints"), side);
      } else {
        wp.xyz_m = w.at("xyz").vector<3>();
        wp.rpy_rad = w.at("rpy").vector<3>();
      }
      task.waypoints.push_back(wp);
    }
  }
  return task;
}

Trajectory parse_trajectory(const Field& f) {
  Trajectory t;
  const std::string type = f.at("type").text();
  if (type == "static") {
    f.keys({"type", "position"});
    t.kind = Trajectory::Kind::kStatic;
    t.start_m = f.at("position").vector<3>();
  } else if (type == "linear") {
    f.keys({"type", "start", "velocity", "t0"});
    t.kind = Trajectory::Kind::kLinear;
    t.start_m = f.at("start").vector<3>();
    t.velocity_mps = f.at("velocity").vector<3>();
    t.t0_s = f.has("t0") ? f.at("t0").number() : 0.0;
  } else if (type == "waypoints") {
    f.keys({"type", "points"});
    t.kind = Trajectory::Kind::kWaypoints;
    const Field points = f.at("points");
    if (points.size() == 0) points.fail("needs at least one point");
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Field p = points.at(i);
      p.keys({"t", "xyz"});
      const double time = p.at("t").number();
      if (!t.points.empty() && time < t.points.back().first) p.at("t").fail("times must not decrease");
      t.points.emplace_back(time, p.at("xyz").vector<3>());
    }
  } else if (type == "circle") {
    f.keys({"type", "center", "radius", "axis", "period", "phase"});
    t.kind = Trajectory::Kind::kCircle;
    t.center_m = f.at("center").vector<3>();
    t.radius_m = f.at("radius").positive();
    t.axis = f.has("axis") ? f.at("axis").vector<3>() : Eigen::Vector3d::UnitZ();
    if (!(t.axis.norm() > 0.0)) f.at("axis").fail("must not be zero");
    t.axis.normalize();
    t.period_s = f.at("period").positive();
    t.phase_rad = f.has("phase") ? f.at("phase").number() : 0.0;
  } else {
    f.at("type").fail("must be one of static, linear, waypoints, circle");
  }
  return t;
}

}  // namespace

Eigen::Vector3d Trajectory::position(double t_s) const {
  switch (kind) {
    case Kind::kStatic:
      return start_m;
    case Kind::kLinear:
      return start_m + velocity_mps * (t_s > t0_s ? t_s - t0_s : 0.0);
    case Kind::kWaypoints: {
      if (t_s <= points.front().first) return points.front().second;
      for (std::size_t i = 1; i < points.size(); ++i) {
        if (t_s <= points[i].first) {
          const double span = points[i].first - points[i - 1].first;
          const double u = span > 0.0 ? (t_s - points[i - 1].first) / span : 1.0;
          return points[i - 1].second + u * (points[i].second - points[i - 1].second);
        }
      }
      return points.back().second;
    }
    case Kind::kCircle: {
      const Eigen::Vector3d a = axis.unitOrthogonal();
      const Eigen::Vector3d b = axis.cross(a);
      const double angle = 6.283185307179586 * t_s / period_s + phase_rad;
      return center_m + radius_m * (std::cos(angle) * a + std::sin(angle) * b);
    }
  }
  return start_m;
}

Scenario parse_scenario(const std::string& text, const std::string& file) {
  const Json root = parse_json(text, file);
  const Field f(root, "", file);
  f.keys({"name", "description", "duration", "planner", "robots", "obstacles"});
  Scenario s;
  s.name = f.at("name").text();
  s.description = f.has("description") ? f.at("description").text() : "";
  s.duration_s = f.at("duration").positive();

  if (f.has("planner")) config::parse_planner(f.at("planner"), s.planner_name, s.parameters);

  const Field robots = f.at("robots");
  if (robots.size() < 1 || robots.size() > static_cast<std::size_t>(kMaxRobots)) {
    robots.fail("needs 1 to " + std::to_string(kMaxRobots) + " robots");
  }
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Field r = robots.at(i);
    r.keys({"name", "type", "base", "arms"});
    RobotSpec spec;
    spec.type = config::parse_robot_type(r);
    spec.name = r.has("name") ? r.at("name").text() : to_string(spec.type) + std::to_string(i);
    spec.base = r.has("base") ? parse_pose(r.at("base")) : Pose{};
    const RobotTable& table = *robot_model(spec.type).robot;
    const Field arms = r.at("arms");
    std::vector<std::string> names;
    std::string listed;
    for (int a = 0; a < table.num_arms; ++a) {
      names.emplace_back(table.arms[static_cast<unsigned>(a)].name);
      listed += (a ? "', '" : "") + names.back();
    }
    arms.keys(names, std::string(" (a ") + table.name + "'s arms: '" + listed + "')");
    for (int a = 0; a < table.num_arms; ++a) {
      const ArmTable& arm = table.arms[static_cast<unsigned>(a)];
      if (!arms.has(arm.name)) arms.at(arm.name).fail("is missing (give at least its initial_joints)");
      spec.arms[static_cast<unsigned>(a)] = parse_arm(arms.at(arm.name), arm);
    }
    s.robots.push_back(spec);
  }
  std::vector<config::RobotPlacement> placements;
  for (const RobotSpec& r : s.robots) placements.push_back({r.type, r.base});
  config::check_robot_bases(robots, placements, s.parameters.spheres);
  if (f.has("obstacles")) {
    const Field obstacles = f.at("obstacles");
    if (obstacles.size() > static_cast<std::size_t>(kMaxObstacles)) {
      obstacles.fail("at most " + std::to_string(kMaxObstacles) + " obstacles (kMaxObstacles)");
    }
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      const Field o = obstacles.at(i);
      o.keys({"radius", "trajectory"});
      ObstacleSpec spec;
      spec.radius_m = o.at("radius").positive();
      spec.trajectory = parse_trajectory(o.at("trajectory"));
      s.obstacles.push_back(spec);
    }
  }
  return s;
}

namespace {

template <int N>
Json vector_json(const Eigen::Matrix<double, N, 1>& v) {
  Json out = Json::array();
  for (int i = 0; i < N; ++i) out.push_back(v(i));
  return out;
}

Json trajectory_json(const Trajectory& t) {
  switch (t.kind) {
    case Trajectory::Kind::kStatic:
      return Json{{"type", "static"}, {"position", vector_json<3>(t.start_m)}};
    case Trajectory::Kind::kLinear:
      return Json{{"type", "linear"},
                  {"start", vector_json<3>(t.start_m)},
                  {"velocity", vector_json<3>(t.velocity_mps)},
                  {"t0", t.t0_s}};
    case Trajectory::Kind::kWaypoints: {
      Json points = Json::array();
      for (const auto& [time, xyz] : t.points) points.push_back(Json{{"t", time}, {"xyz", vector_json<3>(xyz)}});
      return Json{{"type", "waypoints"}, {"points", points}};
    }
    case Trajectory::Kind::kCircle:
      return Json{{"type", "circle"},     {"center", vector_json<3>(t.center_m)},
                  {"radius", t.radius_m}, {"axis", vector_json<3>(t.axis)},
                  {"period", t.period_s}, {"phase", t.phase_rad}};
  }
  return Json{};
}

}  // namespace

std::string scenario_json(const Scenario& s) {
  Json robots = Json::array();
  for (const RobotSpec& r : s.robots) {
    const Eigen::Vector3d ypr = r.base.R.eulerAngles(2, 1, 0);  // parse_pose: R = Rz(yaw) Ry(pitch) Rx(roll)
    Json arms = Json::object();
    const RobotTable& table = *robot_model(r.type).robot;
    for (int a = 0; a < table.num_arms; ++a) {
      const ArmTask& task = r.arms[static_cast<std::size_t>(a)];
      Json arm{{"initial_joints", vector_json<kNumJoints>(task.initial_rad)}};
      if (!task.waypoints.empty()) {
        Json waypoints = Json::array();
        for (const Waypoint& w : task.waypoints) {
          if (w.is_joints) {
            waypoints.push_back(Json{{"t", w.t_s}, {"joints", vector_json<kNumJoints>(w.q_rad)}});
          } else {
            waypoints.push_back(
                Json{{"t", w.t_s}, {"xyz", vector_json<3>(w.xyz_m)}, {"rpy", vector_json<3>(w.rpy_rad)}});
          }
        }
        arm["waypoints"] = waypoints;
      }
      arms[table.arms[static_cast<std::size_t>(a)].name] = arm;
    }
    robots.push_back(Json{{"name", r.name},
                          {"type", to_string(r.type)},
                          {"base", {{"xyz", vector_json<3>(r.base.p)}, {"rpy", {ypr.z(), ypr.y(), ypr.x()}}}},
                          {"arms", arms}});
  }
  Json obstacles = Json::array();
  for (const ObstacleSpec& o : s.obstacles)
    obstacles.push_back(Json{{"radius", o.radius_m}, {"trajectory", trajectory_json(o.trajectory)}});
  const Json root{{"name", s.name},           {"description", s.description},
                  {"duration", s.duration_s}, {"planner", config::planner_json(s.planner_name, s.parameters)},
                  {"robots", robots},         {"obstacles", obstacles}};
  return root.dump(2) + "\n";
}

void apply_planner_settings(const std::string& text, Scenario& scenario) {
  const std::string name = "planner settings";
  const Json root = parse_json(text, name);
  config::parse_planner(Field(root, "planner", name), scenario.planner_name, scenario.parameters);
}

Scenario load_scenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path + ": cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scenario(text.str(), path);
}

control::Setup controller_setup(const Scenario& sc) {
  control::Setup setup;
  setup.num_robots = static_cast<int>(sc.robots.size());
  for (std::size_t r = 0; r < sc.robots.size() && r < kMaxRobots; ++r) {
    setup.robot_base[r] = sc.robots[r].base;
    setup.robot_type[r] = sc.robots[r].type;
  }
  setup.parameters = sc.parameters;
  return setup;
}

std::unique_ptr<control::Controller> make_controller(const Scenario& sc) {
  auto controller = std::make_unique<control::Controller>();
  if (const control::SetupStatus s = controller->configure(controller_setup(sc)); s != control::SetupStatus::kOk) {
    throw ScenarioError(sc.name + ": the controller refused the set-up: " + control::to_string(s));
  }
  return controller;
}

control::Obstacle measured_obstacle(const ObstacleSpec& spec, double t_s, double dt_s) {
  const Eigen::Vector3d now = spec.trajectory.position(t_s);
  if (t_s <= 0.0) return control::Obstacle{now, spec.radius_m, Eigen::Vector3d::Zero()};
  const Eigen::Vector3d before = spec.trajectory.position(t_s > dt_s ? t_s - dt_s : 0.0);
  return control::Obstacle{now, spec.radius_m, Eigen::Vector3d((now - before) / dt_s)};
}

void set_task_inputs(const Scenario& sc, const control::Controller& controller, double t_s, double dt_s,
                     control::Inputs& inputs) {
  for (int a = 0; a < controller.num_arms(); ++a) {
    control::ArmInput& in = inputs.arms[static_cast<std::size_t>(a)];
    in.has_target = controller.plans_arm(a) && !arm_task(sc, a).waypoints.empty();
    in.target = task_target_at(sc, controller.arm_model(a), a, t_s + dt_s);
  }
  inputs.obstacles.clear();
  for (const ObstacleSpec& o : sc.obstacles) {
    // The reader refuses more than kMaxObstacles.
    if (!inputs.obstacles.push_back(measured_obstacle(o, t_s, dt_s))) throw ScenarioError("too many obstacles");
  }
}

ik::Target task_target_at(const Scenario& sc, const ArmModel& model, int arm, double t_s) {
  const Pose target = task_target(arm_task(sc, arm), t_s, [&model](const JointVector& q) {
    ArmData d;
    forward_kinematics(model, d, q);
    return d.tool;
  });
  return ik::Target{target.p, Eigen::Quaterniond(target.R).normalized()};
}

CellLayout cell_layout(const Scenario& scenario) {
  const control::Setup setup = controller_setup(scenario);
  CellLayout layout;
  if (!make_cell_layout(setup.robot_type, setup.num_robots, layout)) {
    throw ScenarioError(scenario.name + ": needs 1 to " + std::to_string(kMaxRobots) + " robots");
  }
  return layout;
}

namespace {

/// The robot and side of cell arm `arm`; throws when the cell has no such arm.
std::pair<std::size_t, std::size_t> robot_and_side(const Scenario& scenario, int arm) {
  const CellLayout layout = cell_layout(scenario);
  if (arm < 0 || arm >= layout.num_arms) {
    throw ScenarioError(scenario.name + ": no arm " + std::to_string(arm) + " (the cell has " +
                        std::to_string(layout.num_arms) + ")");
  }
  return {static_cast<std::size_t>(layout.robot_of[static_cast<std::size_t>(arm)]),
          static_cast<std::size_t>(layout.side_of[static_cast<std::size_t>(arm)])};
}

}  // namespace

const ArmTable& arm_table(const Scenario& scenario, int arm) {
  const auto [robot, side] = robot_and_side(scenario, arm);
  return robot_model(scenario.robots[robot].type).robot->arms[side];
}

ArmModel world_arm_model(const Scenario& scenario, int arm) {
  ArmModel m;
  if (make_arm_model(arm_table(scenario, arm), m) != ModelStatus::kOk) {
    throw ScenarioError(std::string("the generated ") +
                        to_string(scenario.robots[robot_and_side(scenario, arm).first].type) + " model is invalid");
  }
  m.mount = scenario.robots[robot_and_side(scenario, arm).first].base * m.mount;
  return m;
}

const ArmTask& arm_task(const Scenario& scenario, int arm) {
  const auto [robot, side] = robot_and_side(scenario, arm);
  return scenario.robots[robot].arms[side];
}

GoalError goal_error(const ArmTask& task, const ArmModel& world_model, const JointVector& q) {
  auto fk = [&world_model](const JointVector& x) {
    ArmData d;
    forward_kinematics(world_model, d, x);
    return d.tool;
  };
  const Twist e = pose_error(task_target(task, 1e9, fk), fk(q));
  return GoalError{e.head<3>().norm(), e.tail<3>().norm()};
}

}  // namespace cfk::sim
