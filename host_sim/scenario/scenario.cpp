#include "scenario/scenario.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "generated/baxter_model.hpp"
#include "ik/pose_error.hpp"
#include "kinematics/kinematics.hpp"

namespace cfk::sim {
namespace {

using Json = nlohmann::json;

/// A JSON value with the path that leads to it, for messages that name the field.
class Field {
 public:
  Field(const Json& j, std::string path, const std::string& file) : j_(j), path_(std::move(path)), file_(file) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw ScenarioError(file_ + ": field '" + path_ + "': " + what);
  }
  const Json& json() const { return j_; }
  const std::string& path() const { return path_; }

  /// Only these keys may appear (catches misspelt fields).
  void keys(std::initializer_list<const char*> allowed) const {
    if (!j_.is_object()) fail("must be an object");
    const std::set<std::string> ok(allowed.begin(), allowed.end());
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!ok.count(it.key())) Field(*it, path_ + "." + it.key(), file_).fail("unknown field");
    }
  }
  bool has(const char* key) const { return j_.is_object() && j_.contains(key); }
  Field at(const char* key) const {
    if (!has(key)) Field(Json(), path_.empty() ? key : path_ + "." + key, file_).fail("is missing");
    return Field(j_.at(key), path_.empty() ? key : path_ + "." + key, file_);
  }
  Field at(std::size_t i) const { return Field(j_.at(i), path_ + "[" + std::to_string(i) + "]", file_); }
  std::size_t size() const {
    if (!j_.is_array()) fail("must be an array");
    return j_.size();
  }

  double number() const {
    if (!j_.is_number()) fail("must be a number");
    const double v = j_.get<double>();
    if (!std::isfinite(v)) fail("must be finite");
    return v;
  }
  double positive() const {
    const double v = number();
    if (!(v > 0.0)) fail("must be positive");
    return v;
  }
  double non_negative() const {
    const double v = number();
    if (!(v >= 0.0)) fail("must not be negative");
    return v;
  }
  int integer(int lo, int hi) const {
    if (!j_.is_number_integer()) fail("must be an integer");
    const long long v = j_.get<long long>();
    if (v < lo || v > hi) fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  std::string text() const {
    if (!j_.is_string()) fail("must be a string");
    return j_.get<std::string>();
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector() const {
    if (!j_.is_array() || j_.size() != static_cast<std::size_t>(N))
      fail("must be an array of " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v(i) = at(static_cast<std::size_t>(i)).number();
    return v;
  }

 private:
  const Json& j_;
  std::string path_;
  const std::string& file_;
};

Pose parse_pose(const Field& f) {
  f.keys({"xyz", "rpy"});
  const Eigen::Vector3d xyz = f.at("xyz").vector<3>();
  const Eigen::Vector3d rpy = f.has("rpy") ? f.at("rpy").vector<3>() : Eigen::Vector3d::Zero();
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  return Pose{R, xyz};
}

/// Joints within the URDF limits of arm side `side` (a joint configuration the arm cannot take is
/// known to be unreachable before the run: refused, naming the joint).
JointVector joints_within_limits(const Field& f, int side) {
  const JointVector q = f.vector<kNumJoints>();
  const ArmTable& arm = generated::kBaxter.arms[static_cast<std::size_t>(side)];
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

ArmTask parse_arm(const Field& f, int side) {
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

/// The planner block ("planner": {...}) onto the scenario's planner name and parameters.
void parse_planner(const Field& pl, Scenario& s) {
  control::Parameters& p = s.parameters;
  pl.keys({"type", "rate", "tau", "particles", "iterations", "alpha", "beta", "lambda", "spheres", "margin",
           "acceleration_limit", "ik_iterations", "seed", "cfk"});
  if (pl.has("type")) s.planner_name = pl.at("type").text();
  if (pl.has("rate")) p.period_s = 1.0 / pl.at("rate").positive();
  if (pl.has("tau")) p.tau_s = pl.at("tau").positive();
  if (pl.has("particles")) p.particles = pl.at("particles").integer(1, kMaxParticles);
  if (pl.has("iterations")) p.pso_iterations = pl.at("iterations").integer(0, kMaxPsoIterations);
  if (pl.has("alpha")) p.alpha = pl.at("alpha").number();
  if (pl.has("beta")) p.beta = pl.at("beta").number();
  if (pl.has("lambda")) p.lambda = pl.at("lambda").vector<kNumJoints>();
  if (pl.has("margin")) p.margin_m = pl.at("margin").number();
  if (pl.has("acceleration_limit")) p.acceleration_limit_radps2 = pl.at("acceleration_limit").positive();
  if (pl.has("ik_iterations")) p.ik_iterations = pl.at("ik_iterations").integer(2, kMaxIkIterations);
  if (pl.has("seed")) p.random_seed = static_cast<std::uint64_t>(pl.at("seed").integer(0, 1 << 30));
  if (pl.has("spheres")) {
    const std::string set = pl.at("spheres").text();
    if (set != "paper" && set != "tight") pl.at("spheres").fail("must be 'paper' or 'tight'");
    p.spheres = set == "paper" ? control::SphereModel::kPaper : control::SphereModel::kTight;
  }
  if (pl.has("cfk")) {
    // The cfk planner's own parameters (control::CfkParameters); the others above are the paper planner's.
    const Field cf = pl.at("cfk");
    cf.keys({"tau",
             "margin",
             "orca_rate",
             "orientation_weight",
             "smoothness",
             "jerk_limit",
             "acceleration_margin",
             "deviation",
             "reference_damping",
             "slack_weight",
             "slack_linear",
             "convergence_time",
             "task_speed",
             "task_acceleration",
             "task_rate",
             "task_angular_acceleration",
             "stall_time",
             "escape_rate",
             "escape_time",
             "clearance_distance",
             "clearance_rate"});
    control::CfkParameters& c = p.cfk;
    if (cf.has("tau")) c.tau_s = cf.at("tau").positive();
    if (cf.has("margin")) c.margin_m = cf.at("margin").non_negative();
    if (cf.has("orca_rate")) {
      c.orca_rate = cf.at("orca_rate").positive();
      if (c.orca_rate > 1.0) cf.at("orca_rate").fail("must be in (0, 1]");
    }
    if (cf.has("orientation_weight")) c.orientation_weight_m = cf.at("orientation_weight").non_negative();
    if (cf.has("smoothness")) c.smoothness_weight = cf.at("smoothness").non_negative();
    if (cf.has("jerk_limit")) c.jerk_limit_radps3 = cf.at("jerk_limit").positive();
    if (cf.has("acceleration_margin")) c.acceleration_margin_radps2 = cf.at("acceleration_margin").non_negative();
    if (cf.has("deviation")) c.deviation_weight = cf.at("deviation").positive();
    if (cf.has("reference_damping")) c.reference_damping = cf.at("reference_damping").positive();
    if (cf.has("slack_weight")) c.slack_weight = cf.at("slack_weight").positive();
    if (cf.has("slack_linear")) c.slack_linear = cf.at("slack_linear").non_negative();
    if (cf.has("convergence_time")) c.convergence_time_s = cf.at("convergence_time").positive();
    if (cf.has("task_speed")) c.task_speed_mps = cf.at("task_speed").positive();
    if (cf.has("task_acceleration")) c.task_acceleration_mps2 = cf.at("task_acceleration").positive();
    if (cf.has("task_angular_acceleration"))
      c.task_angular_acceleration_radps2 = cf.at("task_angular_acceleration").positive();
    if (cf.has("task_rate")) c.task_rate_radps = cf.at("task_rate").positive();
    if (cf.has("stall_time")) c.stall_time_s = cf.at("stall_time").positive();
    if (cf.has("escape_rate")) c.escape_rate_radps = cf.at("escape_rate").non_negative();
    if (cf.has("clearance_distance")) c.clearance_distance_m = cf.at("clearance_distance").positive();
    if (cf.has("clearance_rate")) c.clearance_rate_radps = cf.at("clearance_rate").non_negative();
    if (cf.has("escape_time")) c.escape_time_s = cf.at("escape_time").non_negative();
  }
  if (!apply_planner(s.planner_name, p)) pl.at("type").fail("must be 'cfk', 'paper' or 'none'");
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

bool apply_planner(const std::string& name, control::Parameters& p) {
  if (name == "cfk") {
    p.planner = control::Planner::kCfk;
  } else if (name == "paper") {
    p.planner = control::Planner::kPaper;
  } else if (name == "none") {
    p.planner = control::Planner::kPaper;
    p.alpha = 0.0;  // IK only: no collision term
    p.pso_iterations = 0;
    p.particles = 1;
  } else {
    return false;
  }
  return true;
}

/// Follows the path (in Field's notation: `robots[0].base.xyz[2]`) of the value a SAX parse is
/// reading, so that a parse error can name the field it happened in.
class PathTracker : public nlohmann::json_sax<Json> {
 public:
  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override { return open(false); }
  bool key(string_t& k) override {
    frames_.back().key = k;
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t) override { return open(true); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }

  /// The path of the value being read when the parse stopped.
  std::string path() const {
    std::string p;
    for (const Frame& f : frames_) {
      if (f.array)
        p += "[" + std::to_string(f.index) + "]";
      else if (!f.key.empty())
        p += (p.empty() ? "" : ".") + f.key;
    }
    return p;
  }

 private:
  struct Frame {
    bool array;
    std::size_t index;
    std::string key;
  };
  bool value() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
    return true;
  }
  bool open(bool array) {
    frames_.push_back({array, 0, {}});
    return true;
  }
  bool close() {
    frames_.pop_back();
    return value();
  }
  std::vector<Frame> frames_;
};

Json parse_json(const std::string& text, const std::string& file) {
  try {
    return Json::parse(text);
  } catch (const Json::out_of_range& e) {  // a number beyond double (found by fuzzing): name its field
    PathTracker tracker;
    std::string path;
    try {
      (void)Json::sax_parse(text, &tracker);
      path = tracker.path();
    } catch (const Json::exception&) {  // the second pass only names the field; the error is the first's
    }
    const std::string what = "a number beyond the range of a double (" + std::string(e.what()) + ")";
    if (path.empty()) throw ScenarioError(file + ": not valid JSON: " + what);
    throw ScenarioError(file + ": field '" + path + "': " + what);
  } catch (const Json::exception& e) {
    throw ScenarioError(file + ": not valid JSON: " + e.what());
  }
}

Scenario parse_scenario(const std::string& text, const std::string& file) {
  const Json root = parse_json(text, file);
  const Field f(root, "", file);
  f.keys({"name", "description", "duration", "planner", "robots", "obstacles"});
  Scenario s;
  s.name = f.at("name").text();
  s.description = f.has("description") ? f.at("description").text() : "";
  s.duration_s = f.at("duration").positive();

  if (f.has("planner")) parse_planner(f.at("planner"), s);

  const Field robots = f.at("robots");
  if (robots.size() < 1 || robots.size() > static_cast<std::size_t>(kMaxRobots)) {
    robots.fail("needs 1 to " + std::to_string(kMaxRobots) + " robots");
  }
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Field r = robots.at(i);
    r.keys({"name", "base", "arms"});
    RobotSpec spec;
    spec.name = r.has("name") ? r.at("name").text() : "baxter" + std::to_string(i);
    spec.base = r.has("base") ? parse_pose(r.at("base")) : Pose{};
    const Field arms = r.at("arms");
    arms.keys({"left", "right"});
    const char* sides[kArmsPerRobot] = {"left", "right"};
    for (int a = 0; a < kArmsPerRobot; ++a) {
      if (!arms.has(sides[a])) arms.at(sides[a]).fail("is missing (give at least its initial_joints)");
      spec.arms[static_cast<unsigned>(a)] = parse_arm(arms.at(sides[a]), a);
    }
    s.robots.push_back(spec);
  }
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

void apply_planner_settings(const std::string& text, Scenario& scenario) {
  const std::string name = "planner settings";
  const Json root = parse_json(text, name);
  parse_planner(Field(root, "planner", name), scenario);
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
  for (std::size_t r = 0; r < sc.robots.size() && r < kMaxRobots; ++r) setup.robot_base[r] = sc.robots[r].base;
  setup.parameters = sc.parameters;
  return setup;
}

std::unique_ptr<control::Controller> make_controller(const Scenario& sc) {
  auto controller = std::make_unique<control::Controller>();
  if (controller->configure(controller_setup(sc)) != control::SetupStatus::kOk) {
    throw ScenarioError(sc.name + ": the controller refused the scenario's robots or parameters");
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
    const ArmTask& task = arm_task(sc, a);
    const ArmModel& model = controller.arm_model(a);
    const Pose target = task_target(task, t_s + dt_s, [&model](const JointVector& q) {
      ArmData d;
      forward_kinematics(model, d, q);
      return d.tool;
    });
    in.has_target = controller.plans_arm(a) && !task.waypoints.empty();
    in.target = ik::Target{target.p, Eigen::Quaterniond(target.R).normalized()};
  }
  inputs.obstacles.clear();
  for (const ObstacleSpec& o : sc.obstacles) {
    // The reader refuses more than kMaxObstacles.
    if (!inputs.obstacles.push_back(measured_obstacle(o, t_s, dt_s))) throw ScenarioError("too many obstacles");
  }
}

ArmModel world_arm_model(const Scenario& scenario, int arm) {
  ArmModel m;
  if (make_arm_model(generated::kBaxter.arms[static_cast<std::size_t>(arm % kArmsPerRobot)], m) != ModelStatus::kOk) {
    throw ScenarioError("the generated Baxter model is invalid");
  }
  m.mount = scenario.robots.at(static_cast<std::size_t>(arm / kArmsPerRobot)).base * m.mount;
  return m;
}

const ArmTask& arm_task(const Scenario& scenario, int arm) {
  return scenario.robots.at(static_cast<std::size_t>(arm / kArmsPerRobot))
      .arms[static_cast<std::size_t>(arm % kArmsPerRobot)];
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
