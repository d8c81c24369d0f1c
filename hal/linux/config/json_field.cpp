#include "linux/config/json_field.hpp"

#include <cmath>
#include <vector>

#include "control/cell_model.hpp"
#include "control/parameter_check.hpp"

namespace cfk::config {
namespace {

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

}  // namespace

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
    if (path.empty()) throw FieldError(file + ": not valid JSON: " + what);
    throw FieldError(file + ": field '" + path + "': " + what);
  } catch (const Json::exception& e) {
    throw FieldError(file + ": not valid JSON: " + e.what());
  }
}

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

void parse_planner(const Field& pl, std::string& planner_name, control::Parameters& p) {
  pl.keys({"type", "rate", "tau", "particles", "iterations", "alpha", "beta", "lambda", "spheres", "margin",
           "acceleration_limit", "ik_iterations", "seed", "cfk"});
  if (pl.has("type")) planner_name = pl.at("type").text();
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
             "clearance_rate",
             "anticipation",
             "max_tau",
             "escape_acceleration_share",
             "evasion_horizon",
             "evasion_gain",
             "station_rate",
             "station_gain"});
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
    if (cf.has("anticipation")) {
      c.anticipation = cf.at("anticipation").non_negative();
      if (c.anticipation > 0.0 && c.anticipation <= 1.0)
        cf.at("anticipation").fail("must be 0 (off) or more than 1 (a multiple of the escape time)");
    }
    if (cf.has("max_tau")) c.max_tau_s = cf.at("max_tau").positive();
    if (c.max_tau_s < c.tau_s) cf.at(cf.has("max_tau") ? "max_tau" : "tau").fail("max_tau must not be below tau");
    if (cf.has("escape_acceleration_share")) {
      c.escape_acceleration_share = cf.at("escape_acceleration_share").positive();
      if (c.escape_acceleration_share > 1.0) cf.at("escape_acceleration_share").fail("must be in (0, 1]");
    }
    if (cf.has("evasion_horizon")) c.evasion_horizon_s = cf.at("evasion_horizon").positive();
    if (cf.has("evasion_gain")) c.evasion_gain_m = cf.at("evasion_gain").non_negative();
    if (cf.has("station_rate")) c.station_rate_radps = cf.at("station_rate").non_negative();
    if (cf.has("station_gain")) c.station_gain = cf.at("station_gain").positive();
  }
  if (!apply_planner(planner_name, p)) pl.at("type").fail("must be 'cfk', 'paper' or 'none'");
  // Every rule the controller's set-up applies (control::check_parameters), named here.
  const control::ParameterFault fault = control::check_parameters(p);
  if (fault != control::ParameterFault::kNone)
    pl.fail_at(control::parameter_key(fault), control::parameter_rule(fault));
}

RobotType parse_robot_type(const Field& robot) {
  if (!robot.has("type")) return RobotType::kBaxter;
  const Field f = robot.at("type");
  const std::string name = f.text();
  RobotType type = RobotType::kBaxter;
  if (robot_type_named(name.c_str(), type)) return type;
  std::string known;
  for (int i = 0; i < kNumRobotTypes; ++i) known += std::string(i ? ", " : "") + to_string(robot_type_at(i));
  f.fail("'" + name + "' is not a robot type this build has (" + known + ")");
}

void check_robot_bases(const Field& robots, const std::vector<RobotPlacement>& placements,
                       control::SphereModel spheres) {
  control::Setup setup;
  setup.num_robots = static_cast<int>(std::min(placements.size(), static_cast<std::size_t>(kMaxRobots)));
  for (int r = 0; r < setup.num_robots; ++r) {
    setup.robot_base[static_cast<std::size_t>(r)] = placements[static_cast<std::size_t>(r)].base;
    setup.robot_type[static_cast<std::size_t>(r)] = placements[static_cast<std::size_t>(r)].type;
  }
  setup.parameters.spheres = spheres;
  int first = 0, second = 0;
  if (!control::overlapping_robots(setup, first, second)) return;
  const double apart =
      (placements[static_cast<std::size_t>(second)].base.p - placements[static_cast<std::size_t>(first)].base.p).norm();
  const std::string why = "robot " + std::to_string(second) + "'s body overlaps robot " + std::to_string(first) +
                          "'s (bases " + std::to_string(apart) +
                          " m apart: their base-fixed spheres (torso, head, pedestal, base link) intersect)";
  const Field r = robots.at(static_cast<std::size_t>(second));
  if (r.has("base")) r.at("base").fail(why);
  r.fail(why);
}

Json planner_json(const std::string& planner_name, const control::Parameters& p) {
  const control::CfkParameters& c = p.cfk;
  auto vector_json = [](const JointVector& v) {
    Json a = Json::array();
    for (int j = 0; j < kNumJoints; ++j) a.push_back(v(j));
    return a;
  };
  const Json lambda = vector_json(p.lambda);
  return Json{{"type", planner_name},
              {"rate", 1.0 / p.period_s},
              {"tau", p.tau_s},
              {"particles", p.particles},
              {"iterations", p.pso_iterations},
              {"alpha", p.alpha},
              {"beta", p.beta},
              {"lambda", lambda},
              {"spheres", p.spheres == control::SphereModel::kPaper ? "paper" : "tight"},
              {"margin", p.margin_m},
              {"acceleration_limit", p.acceleration_limit_radps2},
              {"ik_iterations", p.ik_iterations},
              {"seed", p.random_seed},
              {"cfk",
               {{"tau", c.tau_s},
                {"margin", c.margin_m},
                {"orca_rate", c.orca_rate},
                {"orientation_weight", c.orientation_weight_m},
                {"smoothness", c.smoothness_weight},
                {"jerk_limit", c.jerk_limit_radps3},
                {"acceleration_margin", c.acceleration_margin_radps2},
                {"deviation", c.deviation_weight},
                {"reference_damping", c.reference_damping},
                {"slack_weight", c.slack_weight},
                {"slack_linear", c.slack_linear},
                {"convergence_time", c.convergence_time_s},
                {"task_speed", c.task_speed_mps},
                {"task_acceleration", c.task_acceleration_mps2},
                {"task_rate", c.task_rate_radps},
                {"task_angular_acceleration", c.task_angular_acceleration_radps2},
                {"stall_time", c.stall_time_s},
                {"escape_rate", c.escape_rate_radps},
                {"escape_time", c.escape_time_s},
                {"clearance_distance", c.clearance_distance_m},
                {"clearance_rate", c.clearance_rate_radps},
                {"anticipation", c.anticipation},
                {"max_tau", c.max_tau_s},
                {"escape_acceleration_share", c.escape_acceleration_share},
                {"evasion_horizon", c.evasion_horizon_s},
                {"evasion_gain", c.evasion_gain_m},
                {"station_rate", c.station_rate_radps},
                {"station_gain", c.station_gain}}}};
}

}  // namespace cfk::config
