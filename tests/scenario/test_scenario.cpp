// Scenario files: every bad field gets a message that names it; good files load as written.

#include <string>

#include <gtest/gtest.h>

#include "scenario/scenario.hpp"

namespace cfk::sim {
namespace {

const std::string kGood = R"({
  "name": "t", "duration": 2.0,
  "planner": {"type": "paper", "rate": 200, "tau": 4.0, "particles": 2, "iterations": 2, "spheres": "paper"},
  "robots": [{"base": {"xyz": [1, 0, 0], "rpy": [0, 0, 3.14159]}, "arms": {
    "left": {"initial_joints": [0, -0.55, 0, 0.75, 0, 1.26, 0]},
    "right": {"initial_joints": [0, -0.55, 0, 0.75, 0, 1.26, 0],
              "waypoints": [{"t": 1.0, "xyz": [0.6, -0.6, 0.1], "rpy": [3.14, 0, 0]},
                            {"t": 2.0, "joints": [0, 0, 0, 0, 0, 0, 0]}]}}}],
  "obstacles": [{"radius": 0.1, "trajectory": {"type": "circle", "center": [0.7, 0, 0.2], "radius": 0.3, "period": 4}}]
})";

std::string with(const std::string& from, const std::string& to) {
  std::string s = kGood;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

void expect_error(const std::string& text, const std::string& field, const std::string& what) {
  try {
    parse_scenario(text, "bad.json");
    ADD_FAILURE() << "accepted; expected an error about " << field;
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.json"), std::string::npos) << m;
    EXPECT_NE(m.find(field), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
  }
}

TEST(Scenario, GoodFileLoadsAsWritten) {
  const Scenario s = parse_scenario(kGood, "good.json");
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.planner_name, "paper");
  EXPECT_EQ(s.parameters.planner, control::Planner::kPaper);
  EXPECT_EQ(s.parameters.spheres, control::SphereModel::kPaper);
  EXPECT_DOUBLE_EQ(s.parameters.period_s, 0.005);
  EXPECT_EQ(s.parameters.particles, 2);
  ASSERT_EQ(s.robots.size(), 1u);
  EXPECT_DOUBLE_EQ(s.robots[0].base.p.x(), 1.0);
  EXPECT_EQ(s.robots[0].arms[1].waypoints.size(), 2u);
  EXPECT_TRUE(s.robots[0].arms[1].waypoints[1].is_joints);
  ASSERT_EQ(s.obstacles.size(), 1u);
  EXPECT_NEAR((s.obstacles[0].trajectory.position(1.0) - Eigen::Vector3d(0.7, 0, 0.2)).norm(), 0.3, 1e-12);
}

TEST(Scenario, BadFieldsAreNamed) {
  expect_error("{", "", "not valid JSON");
  expect_error(with(R"("name": "t", )", ""), "name", "is missing");
  expect_error(with(R"("duration": 2.0)", R"("duration": -1)"), "duration", "must be positive");
  expect_error(with(R"("duration": 2.0)", R"("duration": 2.0, "durations": 3)"), "durations", "unknown field");
  expect_error(with(R"("type": "paper")", R"("type": "fast")"), "planner.type", "must be 'cfk', 'paper' or 'none'");
  expect_error(with(R"("particles": 2)", R"("particles": 99)"), "planner.particles", "must be in [1, 8]");
  expect_error(with(R"("spheres": "paper")", R"("spheres": "round")"), "planner.spheres", "must be 'paper' or 'tight'");
  expect_error(with(R"("initial_joints": [0, -0.55, 0, 0.75, 0, 1.26, 0]},)", R"("initial_joints": [0, 1]},)"),
               "robots[0].arms.left.initial_joints", "must be an array of 7 numbers");
  expect_error(with(R"({"t": 2.0, "joints")", R"({"t": 0.5, "joints")"), "robots[0].arms.right.waypoints[1].t",
               "must not decrease");
  expect_error(with(R"("xyz": [0.6, -0.6, 0.1], "rpy": [3.14, 0, 0])", R"("xyz": [0.6, -0.6, 0.1])"),
               "robots[0].arms.right.waypoints[0].rpy", "is missing");
  expect_error(with(R"("radius": 0.1,)", R"("radius": 0,)"), "obstacles[0].radius", "must be positive");
  expect_error(with(R"("type": "circle")", R"("type": "spiral")"), "obstacles[0].trajectory.type", "must be one of");
  expect_error(with(R"("robots": [)", R"("robots": [], "x": [)"), "", "unknown field");
  expect_error(with(R"("xyz": [1, 0, 0])", R"("xyz": [1, 0, "a"])"), "robots[0].base.xyz[2]", "must be a number");
  // Joints the arm cannot take are known to be unreachable before the run (issue 13, defect 10).
  expect_error(with(R"("joints": [0, 0, 0, 0, 0, 0, 0])", R"("joints": [0, 0, 0, 2.9, 0, 0, 0])"),
               "field 'robots[0].arms.right.waypoints[1].joints[3]'", "beyond right_e1's limits [-0.0500, 2.6180] rad");
  expect_error(with(R"("left": {"initial_joints": [0, -0.55, 0, 0.75, 0, 1.26, 0]})",
                    R"("left": {"initial_joints": [-1.8, -0.55, 0, 0.75, 0, 1.26, 0]})"),
               "field 'robots[0].arms.left.initial_joints[0]'", "beyond left_s0's limits");
}

// Regressions found by fuzzing (tests/fuzz): each input is refused with a ScenarioError.
TEST(Scenario, FuzzFindingsAreClearErrors) {
  // A number beyond double: nlohmann throws out_of_range (406), which used to escape the parser.
  expect_error("1111111e111111111111111111111111111111111111111111111111111111111{\n  \"na", "", "not valid JSON");
  // Named by its field, as every other scenario error is (issue 13, defect 9).
  expect_error(with(R"("duration": 2.0)", R"("duration": 1e999)"), "field 'duration'", "beyond the range of a double");
  expect_error(with(R"("radius": 0.1,)", R"("radius": 1e999,)"), "field 'obstacles[0].radius'",
               "beyond the range of a double");
  expect_error(with(R"("xyz": [1, 0, 0])", R"("xyz": [1, 0, -1e999])"), "field 'robots[0].base.xyz[2]'",
               "beyond the range of a double");
}

const std::string kMixed = R"({
  "name": "m", "duration": 1.0,
  "robots": [{"type": "panda", "base": {"xyz": [1.2, 0, 0], "rpy": [0, 0, 3.14159]}, "arms": {
               "arm": {"initial_joints": [0, -0.785, 0, -2.356, 0, 1.571, 0.785]}}},
             {"arms": {"left": {"initial_joints": [0, -0.55, 0, 0.75, 0, 1.26, 0]},
                       "right": {"initial_joints": [0, -0.55, 0, 0.75, 0, 1.26, 0]}}},
             {"type": "iiwa14", "base": {"xyz": [0.6, 1.2, 0]},
              "arms": {"arm": {"initial_joints": [0, 0, 0, 0, 0, 0, 0]}}}]
})";

// A cell of robot types: arms numbered robot by robot in each model's order, each arm its type's.
TEST(Scenario, RobotTypesNumberTheCellsArms) {
  const Scenario s = parse_scenario(kMixed, "mixed.json");
  ASSERT_EQ(s.robots.size(), 3u);
  EXPECT_EQ(s.robots[0].type, RobotType::kPanda);
  EXPECT_EQ(s.robots[1].type, RobotType::kBaxter);
  EXPECT_EQ(s.robots[2].type, RobotType::kIiwa14);
  EXPECT_EQ(s.robots[0].name, "panda0");
  const CellLayout layout = cell_layout(s);
  EXPECT_EQ(layout.num_arms, 4);
  const int robot_of[] = {0, 1, 1, 2}, side_of[] = {0, 0, 1, 0};
  const char* names[] = {"arm", "left", "right", "arm"};
  for (int a = 0; a < 4; ++a) {
    EXPECT_EQ(layout.robot_of[static_cast<std::size_t>(a)], robot_of[a]);
    EXPECT_EQ(layout.side_of[static_cast<std::size_t>(a)], side_of[a]);
    EXPECT_STREQ(arm_table(s, a).name, names[a]);
  }
  EXPECT_EQ(layout.arm(1, 1), 2);
  EXPECT_EQ(layout.arm(0, 1), -1);  // a Panda has one arm
  // World models carry each robot's base and type: the Panda's first joint 0.333 m above its base.
  const ArmModel panda = world_arm_model(s, 0);
  EXPECT_NEAR(((panda.mount * panda.origin[0]).p - Eigen::Vector3d(1.2, 0, 0.333)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(panda.velocity_limit_radps(6), 2.61, 1e-12);
  // The controller builds the same cell, and the file written from it reads back the same.
  EXPECT_EQ(make_controller(s)->num_arms(), 4);
  const Scenario again = parse_scenario(scenario_json(s), "again.json");
  for (std::size_t r = 0; r < 3; ++r) EXPECT_EQ(again.robots[r].type, s.robots[r].type);
}

TEST(Scenario, RobotTypeErrorsAreNamed) {
  auto mixed = [](const std::string& from, const std::string& to) {
    std::string t = kMixed;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  expect_error(with(R"("robots": [{)", R"("robots": [{"type": "ur5e", )"), "field 'robots[0].type'",
               "'ur5e' is not a robot type this build has (baxter, panda, iiwa14)");
  expect_error(with(R"("robots": [{)", R"("robots": [{"type": 3, )"), "field 'robots[0].type'", "must be");
  // A Panda has one arm, named "arm"; Baxter's arm names are refused for it, and it needs its own.
  expect_error(mixed(R"("arm": {"initial_joints": [0, -0.785)", R"("left": {"initial_joints": [0, -0.785)"),
               "robots[0].arms.left", "unknown field (a panda's arms: 'arm')");
  expect_error(mixed(R"("arms": {"arm": {"initial_joints": [0, 0, 0, 0, 0, 0, 0]}})", R"("arms": {})"),
               "robots[2].arms.arm", "is missing");
  // Limits are the type's: the iiwa's A2 stops at 120 deg.
  expect_error(mixed(R"("arms": {"arm": {"initial_joints": [0, 0, 0, 0, 0, 0, 0]}})",
                     R"("arms": {"arm": {"initial_joints": [0, 2.2, 0, 0, 0, 0, 0]}})"),
               "robots[2].arms.arm.initial_joints[1]", "beyond iiwa14_a2's limits [-2.0944, 2.0944] rad");
  // Two robots of different types whose bases overlap.
  expect_error(mixed(R"("xyz": [1.2, 0, 0])", R"("xyz": [0.1, 0, 0])"), "robots[1]",
               "robot 1's body overlaps robot 0's");
}

TEST(Scenario, MissingFileIsAClearError) {
  try {
    load_scenario("/nonexistent/scenario.json");
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

TEST(Scenario, TargetsInterpolateAndRestAtWaypoints) {
  const Scenario s = parse_scenario(kGood, "good.json");
  const ArmTask& task = s.robots[0].arms[1];
  auto fk = [](const JointVector& q) { return Pose{Eigen::Matrix3d::Identity(), q.head<3>()}; };
  const Pose at_start = task_target(task, 0.0, fk);
  EXPECT_NEAR(at_start.p.norm(), task.initial_rad.head<3>().norm(), 1e-12);
  const Pose at_first = task_target(task, 1.0, fk);
  EXPECT_NEAR((at_first.p - Eigen::Vector3d(0.6, -0.6, 0.1)).norm(), 0.0, 1e-12);
  const Pose near_first = task_target(task, 1.001, fk);
  EXPECT_LT((near_first.p - at_first.p).norm(), 1e-4) << "smoothstep: at rest at a waypoint";
  const Pose after = task_target(task, 99.0, fk);
  EXPECT_NEAR(after.p.norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace cfk::sim
