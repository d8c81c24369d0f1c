// The controller's config file (issue 14): it reads back what it writes, every field is checked
// and an error names it, and a scenario is refused with a message that says what it is.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "linux/config/controller_config.hpp"

namespace cfk::config {
namespace {

ControllerConfig sample() {
  ControllerConfig c;
  c.name = "two Baxters";
  c.robots.push_back({"left one", RobotType::kBaxter, Pose{}});
  Pose b;
  b.p = Eigen::Vector3d(1.5, 0.2, 0.0);
  b.R = Eigen::AngleAxisd(3.14159, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  c.robots.push_back({"right one", RobotType::kBaxter, b});
  c.planner_name = "paper";
  c.parameters.particles = 5;
  c.parameters.cfk.tau_s = 0.4;
  c.node.tracker.inflation_m = 0.02;
  c.node.targets.stale_after_ns = 300'000'000;
  return c;
}

/// The error parse_controller_config gives for `text` ("" when it is accepted).
std::string error_of(const std::string& text) {
  try {
    (void)parse_controller_config(text, "cfg.json");
  } catch (const FieldError& e) {
    return e.what();
  }
  return "";
}

/// The sample config's JSON with one change.
std::string with(const std::function<void(Json&)>& change) {
  Json j = config_json(sample());
  change(j);
  return j.dump();
}

TEST(ControllerConfig, ReadsBackWhatItWrites) {
  const ControllerConfig c = parse_controller_config(config_json(sample()).dump(), "cfg.json");
  EXPECT_EQ(c.name, "two Baxters");
  ASSERT_EQ(c.robots.size(), 2U);
  EXPECT_EQ(c.robots[1].name, "right one");
  EXPECT_TRUE(c.robots[1].base.p.isApprox(Eigen::Vector3d(1.5, 0.2, 0.0)));
  EXPECT_TRUE(c.robots[1].base.R.isApprox(sample().robots[1].base.R, 1e-12));
  EXPECT_EQ(c.planner_name, "paper");
  EXPECT_EQ(c.parameters.planner, control::Planner::kPaper);
  EXPECT_EQ(c.parameters.particles, 5);
  EXPECT_DOUBLE_EQ(c.parameters.cfk.tau_s, 0.4);
  EXPECT_DOUBLE_EQ(c.parameters.period_s, 0.01);
  EXPECT_DOUBLE_EQ(c.node.tracker.inflation_m, 0.02);
  EXPECT_EQ(c.node.targets.stale_after_ns, 300'000'000U);
  EXPECT_EQ(config_json(c), config_json(sample()));
  const control::Setup s = controller_setup(c);
  EXPECT_EQ(s.num_robots, 2);
}

// A mixed cell: each robot's type read back, nodes by the cell's arms (Panda 1, Baxter 2 and 3).
TEST(ControllerConfig, RobotTypesReadBackAndNumberTheNodes) {
  ControllerConfig c = sample();
  c.robots[0].type = RobotType::kPanda;
  const Json j = config_json(c);
  EXPECT_EQ(j["robots"][0]["type"], "panda");
  EXPECT_EQ(j["robots"][0]["nodes"], Json::array({1}));
  EXPECT_EQ(j["robots"][1]["nodes"], Json::array({2, 3}));
  const ControllerConfig back = parse_controller_config(j.dump(), "cfg.json");
  EXPECT_EQ(back.robots[0].type, RobotType::kPanda);
  EXPECT_EQ(back.robots[1].type, RobotType::kBaxter);
  EXPECT_EQ(cell_layout(back).num_arms, 3);
  EXPECT_EQ(controller_setup(back).robot_type[0], RobotType::kPanda);
}

TEST(ControllerConfig, TheExampleFileLoads) {
  const ControllerConfig c = load_controller_config(CFK_EXAMPLE_CONFIG);
  EXPECT_EQ(c.robots.size(), 1U);
  EXPECT_EQ(c.parameters.planner, control::Planner::kCfk);
}

TEST(ControllerConfig, TheMixedCellsFileLoads) {
  const ControllerConfig c = load_controller_config(CFK_MIXED_CONFIG);
  ASSERT_EQ(c.robots.size(), 3U);
  EXPECT_EQ(c.robots[0].type, RobotType::kBaxter);
  EXPECT_EQ(c.robots[1].type, RobotType::kPanda);
  EXPECT_EQ(c.robots[2].type, RobotType::kPanda);
  EXPECT_EQ(cell_layout(c).num_arms, 4);
}

TEST(ControllerConfig, AScenarioIsRefusedForWhatItIs) {
  const std::string e = error_of(R"({"name": "x", "duration": 5, "robots": [], "obstacles": []})");
  EXPECT_NE(e.find("this is a scenario"), std::string::npos) << e;
  EXPECT_NE(e.find("cfk-config cfg.json"), std::string::npos) << e;
  EXPECT_NE(error_of(R"({"robots": []})").find("'cfk_controller_config': is missing"), std::string::npos);
}

/// `n` Baxters 3 m apart along y.
Json baxters_in_a_row(int n) {
  Json j = config_json(sample());
  j["robots"] = Json::array();
  for (int k = 0; k < n; ++k) {
    j["robots"].push_back({{"name", "baxter" + std::to_string(k)},
                           {"base", {{"xyz", {0.0, 3.0 * k, 0.0}}, {"rpy", {0, 0, 0}}}},
                           {"nodes", {2 * k + 1, 2 * k + 2}}});
  }
  return j;
}

TEST(ControllerConfig, ACellBeyondOneBusGoesOverDds) {
  // Three Baxters share one CAN bus; a fourth does not fit it (README, "A cell over DDS").
  EXPECT_EQ(error_of(baxters_in_a_row(kMaxRobotsPerBus).dump()), "");
  Json four = baxters_in_a_row(kMaxRobotsPerBus + 1);
  EXPECT_NE(error_of(four.dump()).find("'robots': a cell on one CAN bus holds at most 3 robots"), std::string::npos)
      << error_of(four.dump());
  four["cell"] = {{"transport", "dds"}};
  const ControllerConfig c = parse_controller_config(four.dump(), "cfg.json");
  EXPECT_TRUE(c.cell.dds);
  EXPECT_EQ(c.cell.settings.ros_namespace, "cfk");
  EXPECT_EQ(c.cell.settings.interface, "lo");
  // What it writes reads back, the DDS settings with it.
  EXPECT_FALSE(c.cell.settings.targets_from_dds);  // the targets stay on each robot's bus by default
  four["cell"]["dds"] = {{"domain", 7},
                         {"namespace", "plant/cell_1"},
                         {"interface", "veth0"},
                         {"peers", {"10.0.0.2"}},
                         {"targets", "dds"}};
  const ControllerConfig d = parse_controller_config(four.dump(), "cfg.json");
  EXPECT_EQ(d.cell.settings.domain, 7);
  EXPECT_TRUE(d.cell.settings.targets_from_dds);
  EXPECT_EQ(d.cell.settings.ros_namespace, "plant/cell_1");
  EXPECT_EQ(d.cell.settings.peers, std::vector<std::string>{"10.0.0.2"});
  EXPECT_EQ(config_json(parse_controller_config(config_json(d).dump(), "cfg.json")), config_json(d));
  EXPECT_FALSE(parse_controller_config(config_json(sample()).dump(), "cfg.json").cell.dds);
}

TEST(ControllerConfig, ACellsSecurityFolderIsTheConfigsOwnAndNeedsTheCellsFiles) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("cfk_security_" + std::to_string(::getpid()));
  fs::create_directories(dir / "certs");
  for (const char* f : {"ca.cert.pem", "governance.p7s"}) std::ofstream(dir / "certs" / f) << "x";
  Json cell = baxters_in_a_row(2);
  cell["cell"] = {{"transport", "dds"}, {"dds", {{"security", "certs"}}}};
  const std::string file = (dir / "cfg.json").string();
  const ControllerConfig c = parse_controller_config(cell.dump(), file);
  EXPECT_EQ(c.cell.settings.security, (dir / "certs").string());  // beside the config, wherever it is read from
  EXPECT_EQ(config_json(parse_controller_config(config_json(c).dump(), file)), config_json(c));
  // Cyclone reads a governance's domains up to 230 only.
  cell["cell"]["dds"]["domain"] = 231;
  try {
    (void)parse_controller_config(cell.dump(), file);
    ADD_FAILURE() << "domain 231 with security was taken";
  } catch (const FieldError& e) {
    EXPECT_NE(std::string(e.what()).find("'cell.dds.domain': must be at most 230 with \"security\""), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(ControllerConfig, EveryFieldIsCheckedAndNamed) {
  struct Case {
    std::function<void(Json&)> change;
    std::string message;
  };
  const Case cases[] = {
      {[](Json& j) { j["cfk_controller_config"] = 2; }, "'cfk_controller_config': must be in [1, 1]"},
      {[](Json& j) { j["colour"] = "red"; }, "'colour': unknown field"},
      {[](Json& j) { j["robots"] = Json::array(); }, "'robots': needs 1 to " + std::to_string(kMaxRobots) + " robots"},
      {[](Json& j) {
         j["robots"][1]["nodes"] = {1, 2};
       },
       "'robots[1].nodes': robot 1's arms are nodes [3, 4]"},
      {[](Json& j) { j["robots"][0]["base"]["xyz"][2] = "up"; }, "'robots[0].base.xyz[2]': must be a number"},
      {[](Json& j) { j["planner"]["type"] = "fast"; }, "'planner.type': must be 'cfk', 'paper' or 'none'"},
      {[](Json& j) { j["planner"]["cfk"]["orca_rate"] = 2.0; }, "'planner.cfk.orca_rate': must be in (0, 1]"},
      {[](Json& j) { j["timeouts"]["target_stale"] = -1.0; }, "'timeouts.target_stale': must be positive"},
      {[](Json& j) { j["timeouts"]["tracker_silent"] = 0.1; },
       "'timeouts.tracker_silent': must be longer than tracker_stale"},
      {[](Json& j) { j["timeouts"]["peer_silent"] = 0.01; }, "'timeouts.peer_silent': must be longer than peer_stale"},
      {[](Json& j) { j["timeouts"]["target_max_validity"] = 1000.0; },
       "'timeouts.target_max_validity': must be at most 655.35 s"},
      {[](Json& j) { j["tracker"]["max_speed"] = 5.0; },
       "'tracker': max_speed x timeouts.tracker_silent + inflation must stay below 1.5 m"},
      {[](Json& j) { j["tracker"]["inflation"] = -0.1; }, "'tracker.inflation': must not be negative"},
      {[](Json& j) { j["tracker"]["position_noise"] = 0.0; }, "'tracker.position_noise': must be positive"},
      {[](Json& j) { j["peers"]["max_sphere_speed"] = 0; }, "'peers.max_sphere_speed': must be positive"},
      {[](Json& j) { j["max_sequence_delta"] = 0; }, "'max_sequence_delta': must be in [1, 127]"},
      {[](Json& j) { j["timeouts"]["state"] = 50; },
       "'timeouts.state': must be at most 1 s (seconds, not milliseconds?)"},
      {[](Json& j) { j["timeouts"]["target_stale"] = 200; }, "'timeouts.target_stale': must be at most 10 s"},
      {[](Json& j) {
         j["planner"]["rate"] = 1000;
         j["timeouts"]["tracker_silent"] = 0.2;
       },
       "'timeouts.tracker_silent': must be shorter than 120 control periods"},
      // The rules of the controller's set-up (control::check_parameters), named by the reader.
      {[](Json& j) { j["planner"]["rate"] = 1e6; }, "'planner.rate': must be in [10, 1000] Hz"},
      {[](Json& j) { j["planner"]["rate"] = 5; }, "'planner.rate': must be in [10, 1000] Hz"},
      {[](Json& j) { j["planner"]["margin"] = -0.01; }, "'planner.margin': must not be negative"},
      {[](Json& j) {
         j["planner"]["acceleration_limit"] = 1.0;
         j["planner"]["cfk"].erase("acceleration_margin");
       },
       "'planner.cfk.acceleration_margin' (its default): must not be negative and must stay below acceleration_limit"},
      {[](Json& j) { j["planner"]["cfk"]["station_gain"] = 0; }, "'planner.cfk.station_gain': must be positive"},
      // Robot types: a name the firmware is not built with, nodes by the cell's arms.
      {[](Json& j) { j["robots"][1]["type"] = "ur5e"; },
       "'robots[1].type': 'ur5e' is not a robot type this build has (baxter, panda, iiwa14)"},
      {[](Json& j) {
         j["robots"][0]["type"] = "panda";
         j["robots"][0]["nodes"] = {1};
       },
       "'robots[1].nodes': robot 1's arms are nodes [2, 3] (firmware/DESIGN.md §4: the cell's arms robot by robot"},
      {[](Json& j) {
         j["robots"][0]["type"] = "iiwa14";
         j["robots"][0]["nodes"] = {1, 2};
       },
       "'robots[0].nodes': robot 0's arms are nodes [1]"},
      // Two robots on one base: refused for what it is.
      {[](Json& j) { j["robots"][1]["base"] = j["robots"][0]["base"]; },
       "'robots[1].base': robot 1's body overlaps robot 0's (bases 0.000000 m apart"},
      {[](Json& j) {
         j["robots"][1]["base"]["xyz"] = {0.3, 0.0, 0.0};
       },
       "'robots[1].base': robot 1's body overlaps"},
      // How the cell's controllers meet: one CAN bus, or DDS (hal/linux/dds).
      {[](Json& j) {
         j["cell"] = {{"transport", "udp"}};
       },
       "'cell.transport': must be \"can\" or \"dds\""},
      {[](Json& j) {
         j["cell"] = {{"transport", "can"}, {"dds", Json::object()}};
       },
       "'cell.dds': is for \"transport\": \"dds\""},
      {[](Json& j) {
         j["cell"] = {{"transport", "dds"}, {"dds", {{"domain", 300}}}};
       },
       "'cell.dds.domain': must be in [0, 232]"},
      {[](Json& j) {
         j["cell"] = {{"transport", "dds"}, {"dds", {{"security", "no_such_folder"}}}};
       },
       "'cell.dds.security': has no ca.cert.pem in"},
      {[](Json& j) {
         j["cell"] = {{"transport", "dds"}, {"dds", {{"targets", "ros"}}}};
       },
       "'cell.dds.targets': must be \"can\" (each robot's bus) or \"dds\""},
      {[](Json& j) {
         j["cell"] = {{"transport", "dds"}, {"dds", {{"namespace", "/cfk"}}}};
       },
       "'cell.dds.namespace': must be a ROS 2 namespace"},
      {[](Json& j) {
         j["cell"] = {{"transport", "dds"}, {"dds", {{"namespace", "cell/1st"}}}};
       },
       "'cell.dds.namespace': must be a ROS 2 namespace"},
      {[](Json& j) {
         j["cell"] = {{"transport", "dds"}, {"dds", {{"peers", Json::array()}}}};
       },
       "'cell.dds.peers': needs at least one host"},
      {[](Json& j) {
         j["cell"] = {{"transport", "dds"}, {"dds", {{"interface", "lo<"}}}};
       },
       "'cell.dds.interface': must be a non-empty name"},
      {[](Json& j) {
         j["cell"] = {{"transport", "dds"}, {"dds", {{"colour", 1}}}};
       },
       "'cell.dds.colour': unknown field"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(with(c.change));
    EXPECT_NE(e.find(c.message), std::string::npos) << "want \"" << c.message << "\", got \"" << e << "\"";
    EXPECT_EQ(e.rfind("cfg.json: ", 0), 0U) << e;
  }
  EXPECT_NE(error_of("{\"cfk_controller_config\": 1,").find("not valid JSON"), std::string::npos);
  // The default tracker_silent (0.5 s) does not fit 120 periods at 1 kHz: the error says so.
  EXPECT_NE(error_of(R"({"cfk_controller_config": 1, "robots": [{}], "planner": {"rate": 1000}})")
                .find("'timeouts.tracker_silent' (default 0.5 s): must be shorter than 120 control periods"),
            std::string::npos);
}

}  // namespace
}  // namespace cfk::config
