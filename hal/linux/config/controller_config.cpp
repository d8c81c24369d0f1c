#include "linux/config/controller_config.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hal/time.hpp"

namespace cfk::config {
namespace {

/// A robot's "nodes": its arms' nodes, as the cell's arm numbering gives them.
void check_nodes(const Field& nodes, int robot, int first_arm, int arms) {
  std::string want;
  for (int side = 0; side < arms; ++side)
    want += (side ? ", " : "") + std::to_string(proto::node_of_arm(first_arm + side));
  bool same = nodes.size() == static_cast<std::size_t>(arms);
  for (int side = 0; same && side < arms; ++side) {
    same =
        nodes.at(static_cast<std::size_t>(side)).integer(1, proto::kMaxNodes) == proto::node_of_arm(first_arm + side);
  }
  if (!same) {
    nodes.fail("robot " + std::to_string(robot) + "'s arms are nodes [" + want +
               "] (firmware/DESIGN.md §4: the cell's arms robot by robot, arm a on node a + 1)");
  }
}

using hal::ns_of;
double s_of(std::uint64_t ns) { return hal::seconds_of(ns); }

Json pose_json(const Pose& p) {
  const Eigen::Vector3d rpy = p.R.eulerAngles(2, 1, 0);  // yaw, pitch, roll
  return Json{{"xyz", {p.p.x(), p.p.y(), p.p.z()}}, {"rpy", {rpy(2), rpy(1), rpy(0)}}};
}

/// A timeout in seconds, positive and at most `max_s` (a value typed in milliseconds is refused,
/// not trusted for minutes).
std::uint64_t timeout_ns(const Field& f, double max_s) {
  const double v = f.positive();
  if (v > max_s)
    f.fail("must be at most " + std::to_string(static_cast<int>(max_s)) + " s (seconds, not milliseconds?)");
  return ns_of(v);
}

void parse_timeouts(const Field& f, node::NodeConfig& n) {
  f.keys(
      {"state", "target_stale", "target_max_validity", "tracker_stale", "tracker_silent", "peer_stale", "peer_silent"});
  if (f.has("state")) n.state_fresh_ns = timeout_ns(f.at("state"), 1.0);
  if (f.has("target_stale")) n.targets.stale_after_ns = timeout_ns(f.at("target_stale"), 10.0);
  if (f.has("target_max_validity")) n.targets.max_validity_ns = timeout_ns(f.at("target_max_validity"), 1000.0);
  if (f.has("tracker_stale")) n.tracker.stale_after_ns = timeout_ns(f.at("tracker_stale"), 10.0);
  if (f.has("tracker_silent")) n.tracker.silent_after_ns = timeout_ns(f.at("tracker_silent"), 10.0);
  if (f.has("peer_stale")) n.peers.stale_after_ns = timeout_ns(f.at("peer_stale"), 10.0);
  if (f.has("peer_silent")) n.peers.silent_after_ns = timeout_ns(f.at("peer_silent"), 10.0);
  if (n.tracker.silent_after_ns <= n.tracker.stale_after_ns)
    f.at("tracker_silent").fail("must be longer than tracker_stale");
  if (n.peers.silent_after_ns <= n.peers.stale_after_ns) f.at("peer_silent").fail("must be longer than peer_stale");
  if (n.targets.max_validity_ns > ns_of(65535 * proto::kTargetValidityLsb_s))
    f.at("target_max_validity").fail("must be at most 655.35 s (the target frame's validity field)");
}

/// A ROS 2 namespace: tokens of letters, digits and '_' (not starting with a digit) joined by '/'.
bool ros_namespace_ok(const std::string& ns) {
  bool token_start = true;
  for (const char c : ns) {
    if (c == '/') {
      if (token_start) return false;
      token_start = true;
      continue;
    }
    const bool digit = c >= '0' && c <= '9';
    if (!(digit || c == '_' || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z')) || (token_start && digit))
      return false;
    token_start = false;
  }
  return !ns.empty() && !token_start;
}

/// A name Cyclone's XML configuration can carry as it is.
std::string plain_text(const Field& f) {
  const std::string s = f.text();
  if (s.empty() || s.find_first_of("<>&\"' ") != std::string::npos)
    f.fail("must be a non-empty name without spaces or <>&\"'");
  return s;
}

/// "security": the folder of the cell's DDS Security files, relative to the config's own folder.
std::string security_folder(const Field& f, const std::string& file) {
  namespace fs = std::filesystem;
  const std::string text = plain_text(f);
  fs::path dir(text);
  if (dir.is_relative()) dir = fs::path(file).parent_path() / dir;
  for (const char* name : {"ca.cert.pem", "governance.p7s"}) {
    std::error_code ec;
    if (!fs::is_regular_file(dir / name, ec))
      f.fail("has no " + std::string(name) + " in " + dir.string() + " (tools/cell-certs " + dir.string() +
             " --robots N makes the cell's files)");
  }
  // Absolute: a config read again (cfk-controller --rate) or written back names the same folder.
  return fs::absolute(dir).lexically_normal().string();
}

void parse_cell(const Field& f, const std::string& file, dds::CellTransport& cell) {
  f.keys({"transport", "dds"});
  const std::string transport = f.has("transport") ? f.at("transport").text() : "can";
  if (transport != "can" && transport != "dds") f.at("transport").fail("must be \"can\" or \"dds\"");
  cell.dds = transport == "dds";
  if (!cell.dds && f.has("dds")) f.at("dds").fail("is for \"transport\": \"dds\"");
  if (cell.dds && f.has("dds")) {
    const Field d = f.at("dds");
    d.keys({"domain", "namespace", "interface", "peers", "targets", "security"});
    dds::DdsSettings& s = cell.settings;
    if (d.has("domain")) s.domain = static_cast<int>(d.at("domain").integer(0, 232));
    if (d.has("namespace")) {
      s.ros_namespace = d.at("namespace").text();
      if (!ros_namespace_ok(s.ros_namespace))
        d.at("namespace").fail("must be a ROS 2 namespace without the leading '/' (\"cfk\", \"plant/cell_1\")");
    }
    if (d.has("interface")) s.interface = plain_text(d.at("interface"));
    if (d.has("peers")) {
      const Field p = d.at("peers");
      if (p.size() < 1) p.fail("needs at least one host (\"127.0.0.1\")");
      s.peers.clear();
      for (std::size_t i = 0; i < p.size(); ++i) s.peers.push_back(plain_text(p.at(i)));
    }
    if (d.has("targets")) {
      const std::string targets = d.at("targets").text();
      if (targets != "can" && targets != "dds")
        d.at("targets").fail("must be \"can\" (each robot's bus) or \"dds\" (the plant's PoseStamped topics)");
      s.targets_from_dds = targets == "dds";
    }
    if (d.has("security")) {
      s.security = security_folder(d.at("security"), file);
      // Cyclone reads a governance's domain ids up to 230 only.
      if (s.domain > 230) d.at("domain").fail("must be at most 230 with \"security\" (DDS Security's governance)");
    }
  }
}

}  // namespace

ControllerConfig parse_controller_config(const std::string& text, const std::string& file) {
  const Json root = parse_json(text, file);
  const Field f(root, "", file);
  if (!root.is_object()) f.fail("must be an object");
  if (!f.has("cfk_controller_config")) {
    if (f.has("obstacles") || f.has("duration") || f.has("description"))
      throw FieldError(file +
                       ": this is a scenario (it has tasks or obstacles), not a controller config: "
                       "cfk-controller takes its targets and obstacles from the bus; write its config "
                       "with `cfk-config " +
                       file + "`");
    f.at("cfk_controller_config").fail("is missing (a controller config begins with \"cfk_controller_config\": 1)");
  }
  f.keys({"cfk_controller_config", "name", "robots", "planner", "timeouts", "tracker", "peers", "max_sequence_delta",
          "cell"});
  if (f.at("cfk_controller_config").integer(kConfigFormat, kConfigFormat) != kConfigFormat) f.fail("unknown format");
  ControllerConfig c;
  c.name = f.has("name") ? f.at("name").text() : file;
  const Field robots = f.at("robots");
  if (robots.size() < 1 || robots.size() > static_cast<std::size_t>(kMaxRobots))
    robots.fail("needs 1 to " + std::to_string(kMaxRobots) + " robots");
  int first_arm = 0;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Field r = robots.at(i);
    r.keys({"name", "type", "base", "nodes"});
    RobotEntry e;
    e.type = parse_robot_type(r);
    e.name = r.has("name") ? r.at("name").text() : to_string(e.type) + std::to_string(i);
    e.base = r.has("base") ? parse_pose(r.at("base")) : Pose{};
    const int arms = robot_model(e.type).robot->num_arms;
    if (r.has("nodes")) check_nodes(r.at("nodes"), static_cast<int>(i), first_arm, arms);
    first_arm += arms;
    c.robots.push_back(e);
  }
  if (f.has("planner")) parse_planner(f.at("planner"), c.planner_name, c.parameters);
  std::vector<RobotPlacement> placements;
  for (const RobotEntry& e : c.robots) placements.push_back({e.type, e.base});
  check_robot_bases(robots, placements, c.parameters.spheres);
  if (f.has("timeouts")) parse_timeouts(f.at("timeouts"), c.node);
  // A list's measurement time is a SYNC counter (1..240) placed within half its range of the last
  // SYNC: a list older than 120 periods would be placed wrongly, so it must count as silent before.
  if (s_of(c.node.tracker.silent_after_ns) >= 0.5 * proto::kSyncCounterMax * c.parameters.period_s) {
    const std::string why = "must be shorter than 120 control periods (" +
                            std::to_string(0.5 * proto::kSyncCounterMax * c.parameters.period_s) +
                            " s at this rate): the obstacle list's SYNC counter wraps at 240";
    if (f.has("timeouts") && f.at("timeouts").has("tracker_silent")) f.at("timeouts").at("tracker_silent").fail(why);
    throw FieldError(file + ": field 'timeouts.tracker_silent' (default 0.5 s): " + why);
  }
  if (f.has("tracker")) {
    const Field t = f.at("tracker");
    t.keys({"max_speed", "inflation", "position_noise", "velocity_noise", "acceleration_noise"});
    if (t.has("max_speed")) c.node.tracker.max_speed_mps = t.at("max_speed").positive();
    if (t.has("inflation")) c.node.tracker.inflation_m = t.at("inflation").non_negative();
    // The track filter's noises (1 sigma): the tracker's positions and velocities, objects' accelerations.
    node::TrackNoise& noise = c.node.tracker.filter;
    if (t.has("position_noise")) noise.position_sigma_m = t.at("position_noise").positive();
    if (t.has("velocity_noise")) noise.velocity_sigma_mps = t.at("velocity_noise").positive();
    if (t.has("acceleration_noise")) noise.acceleration_sigma_mps2 = t.at("acceleration_noise").positive();
  }
  // A stale obstacle grows by max_speed x age until the tracker counts as silent; it must stay a
  // body the controller accepts (kMaxObstacleRadius_m) for obstacles up to 0.5 m.
  if (0.5 + c.node.tracker.inflation_m + c.node.tracker.max_speed_mps * s_of(c.node.tracker.silent_after_ns) >=
      control::kMaxObstacleRadius_m) {
    (f.has("tracker") ? f.at("tracker") : f)
        .fail(
            "max_speed x timeouts.tracker_silent + inflation must stay below 1.5 m (a stale obstacle would grow beyond "
            "the largest radius the controller accepts)");
  }
  if (f.has("peers")) {
    const Field p = f.at("peers");
    p.keys({"max_sphere_speed"});
    if (p.has("max_sphere_speed")) c.node.peers.max_sphere_speed_mps = p.at("max_sphere_speed").positive();
  }
  if (f.has("max_sequence_delta"))
    c.node.max_sequence_delta = static_cast<std::uint8_t>(f.at("max_sequence_delta").integer(1, 127));
  if (f.has("cell")) parse_cell(f.at("cell"), file, c.cell);
  if (!c.cell.dds && c.robots.size() > static_cast<std::size_t>(kMaxRobotsPerBus)) {
    f.at("robots").fail("a cell on one CAN bus holds at most " + std::to_string(kMaxRobotsPerBus) +
                        " robots (the bus is full); a larger one keeps each robot's drives on their own bus: "
                        "\"cell\": {\"transport\": \"dds\"}");
  }
  return c;
}

ControllerConfig load_controller_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FieldError(path + ": cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_controller_config(text.str(), path);
}

namespace {

Json cell_json(const dds::CellTransport& cell) {
  if (!cell.dds) return Json{{"transport", "can"}};
  const dds::DdsSettings& s = cell.settings;
  Json dds = {{"domain", s.domain},
              {"namespace", s.ros_namespace},
              {"interface", s.interface},
              {"peers", s.peers},
              {"targets", s.targets_from_dds ? "dds" : "can"}};
  if (!s.security.empty()) dds["security"] = s.security;
  return Json{{"transport", "dds"}, {"dds", dds}};
}

}  // namespace

Json config_json(const ControllerConfig& c) {
  Json robots = Json::array();
  const CellLayout layout = cell_layout(c);
  for (std::size_t i = 0; i < c.robots.size(); ++i) {
    Json nodes = Json::array();
    for (int side = 0; side < layout.arms_of(static_cast<int>(i)); ++side) {
      nodes.push_back(proto::node_of_arm(layout.arm(static_cast<int>(i), side)));
    }
    robots.push_back({{"name", c.robots[i].name},
                      {"type", to_string(c.robots[i].type)},
                      {"base", pose_json(c.robots[i].base)},
                      {"nodes", nodes}});
  }
  const node::NodeConfig& n = c.node;
  return Json{{"cfk_controller_config", kConfigFormat},
              {"name", c.name},
              {"robots", robots},
              {"planner", planner_json(c.planner_name, c.parameters)},
              {"timeouts",
               {{"state", s_of(n.state_fresh_ns)},
                {"target_stale", s_of(n.targets.stale_after_ns)},
                {"target_max_validity", s_of(n.targets.max_validity_ns)},
                {"tracker_stale", s_of(n.tracker.stale_after_ns)},
                {"tracker_silent", s_of(n.tracker.silent_after_ns)},
                {"peer_stale", s_of(n.peers.stale_after_ns)},
                {"peer_silent", s_of(n.peers.silent_after_ns)}}},
              {"tracker",
               {{"max_speed", n.tracker.max_speed_mps},
                {"inflation", n.tracker.inflation_m},
                {"position_noise", n.tracker.filter.position_sigma_m},
                {"velocity_noise", n.tracker.filter.velocity_sigma_mps},
                {"acceleration_noise", n.tracker.filter.acceleration_sigma_mps2}}},
              {"peers", {{"max_sphere_speed", n.peers.max_sphere_speed_mps}}},
              {"max_sequence_delta", n.max_sequence_delta},
              {"cell", cell_json(c.cell)}};
}

control::Setup controller_setup(const ControllerConfig& c) {
  control::Setup setup;
  setup.num_robots = static_cast<int>(c.robots.size());
  for (std::size_t r = 0; r < c.robots.size() && r < kMaxRobots; ++r) {
    setup.robot_base[r] = c.robots[r].base;
    setup.robot_type[r] = c.robots[r].type;
  }
  setup.parameters = c.parameters;
  return setup;
}

CellLayout cell_layout(const ControllerConfig& c) {
  const control::Setup setup = controller_setup(c);
  CellLayout layout;
  if (!make_cell_layout(setup.robot_type, setup.num_robots, layout)) throw FieldError(c.name + ": no robots");
  return layout;
}

}  // namespace cfk::config
