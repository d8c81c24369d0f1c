#pragma once

#include <string>
#include <vector>

#include "control/types.hpp"
#include "linux/config/json_field.hpp"
#include "linux/dds/dds_settings.hpp"
#include "node/controller_node.hpp"

/// The controller's own configuration file (JSON): the cell's robots and their bases, the
/// planner and its parameters, the node timings. Everything cfk-controller needs and nothing it
/// must not know — no task, no obstacle: those come from the bus (README "Driving cfk from
/// outside"). Every field is checked and an error names it; a scenario file is refused with a
/// message that says what it is. `cfk-config SCENARIO` writes the config of a scenario's cell.
///
///   {"cfk_controller_config": 1, "name": "...",
///    "robots": [{"name": "baxter0", "type": "baxter", "base": {"xyz": [0, 0, 0], "rpy": [0, 0, 0]},
///                "nodes": [1, 2]}],
///    "planner": {"type": "cfk", "rate": 100, ...},          // as in a scenario
///    "timeouts": {"state": 0.05, "target_stale": 0.2, "target_max_validity": 600,
///                 "tracker_stale": 0.15, "tracker_silent": 0.5, "peer_stale": 0.03, "peer_silent": 0.2},
///    "tracker": {"max_speed": 2.0, "inflation": 0.01}, "peers": {"max_sphere_speed": 3.0},
///    "max_sequence_delta": 3,
///    "cell": {"transport": "dds", "dds": {"domain": 0, "namespace": "cfk", "interface": "lo",
///                                         "peers": ["127.0.0.1"]}}}
///
/// "cell" (absent: {"transport": "can"}): how the cell's controllers exchange their sphere
/// broadcasts — on the one CAN bus they share (at most kMaxRobotsPerBus robots), or over DDS with
/// each robot's drives on their own bus (README, "A cell over DDS").
///
/// "type" is a robot type the firmware is built with (robots/robot_types.hpp; absent: "baxter").
/// "nodes" are fixed by the protocol: the cell's arms are numbered robot by robot (a Baxter's left
/// then right, a Panda's one arm) and cell arm a is node a + 1 (firmware/DESIGN.md §4); the file
/// names them so a reader sees them, and different ones are refused.

namespace cfk::config {

inline constexpr int kConfigFormat = 1;

struct RobotEntry {
  std::string name;
  RobotType type = RobotType::kBaxter;
  Pose base{};
};

struct ControllerConfig {
  std::string name;
  std::vector<RobotEntry> robots;
  std::string planner_name = "cfk";
  control::Parameters parameters{};
  /// Timings and limits; `robot` and `lockstep` are the program's to set.
  node::NodeConfig node{};
  dds::CellTransport cell{};
};

/// Reads and checks a config file. Throws FieldError naming the field at fault.
ControllerConfig load_controller_config(const std::string& path);
ControllerConfig parse_controller_config(const std::string& text, const std::string& file);

/// The file's JSON (every field written, so it reads back exactly).
Json config_json(const ControllerConfig& config);

/// The controller setup the config describes (every robot planned; the node narrows it).
control::Setup controller_setup(const ControllerConfig& config);

/// How the config's arms are numbered (and so their nodes).
CellLayout cell_layout(const ControllerConfig& config);

}  // namespace cfk::config
