// cfk-config: the controller config of a scenario's cell — its robots and bases, its planner and
// parameters, the default timings (hal/linux/config/controller_config.hpp). What an integrator
// writes once for a cell; here derived from the scenario so the simulated world and the
// controller agree on where the robots stand. Nothing of the tasks or obstacles goes into it.
//
//   cfk-config SCENARIO [--planner cfk|paper|none] [--rate HZ] [--tracker-stale S] [--tracker-silent S]
//              [--transport can|dds] [--targets can|dds] [--security DIR] [--out FILE]   (stdout without --out)
//
// --transport: how the cell's controllers exchange their sphere broadcasts (the config's "cell"):
// on their one CAN bus, or over DDS on loopback with a bus per robot. Default: can for up to
// three robots, dds beyond (one bus cannot hold them). --targets dds: the arms' targets from the
// plant's ROS 2 topics (PoseStamped); --security DIR: DDS Security with tools/cell-certs' files.
// The tracker timeouts default to 0.15 s and 0.5 s; at a control rate above 240 Hz the silent one
// must be set below 120 periods (the controller refuses the config otherwise and says so).

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "linux/cli.hpp"
#include "linux/config/controller_config.hpp"
#include "scenario/scenario.hpp"

namespace {
constexpr const char* kProgram = "cfk-config";
constexpr const char* kUsage =
    "usage: cfk-config SCENARIO [--planner cfk|paper|none] [--rate HZ] [--tracker-stale S] [--tracker-silent S]\n"
    "                  [--transport can|dds] [--targets can|dds] [--security DIR] [--namespace NS] [--out FILE]\n"
    "                  [--help] [--version]\n"
    "--targets dds: a DDS cell's arms take their targets from the plant's PoseStamped topics\n"
    "--security DIR: a DDS cell with DDS Security, the files tools/cell-certs made in DIR\n";
}  // namespace

int main(int argc, char** argv) {
  using namespace cfk;
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  std::string planner, out, transport, targets, security, ros_namespace;
  double rate = 0.0, tracker_stale = 0.0, tracker_silent = 0.0;
  cli::Options o(argc, argv, 2, kProgram, kUsage);
  o.text("--planner", planner).number("--rate", rate).text("--out", out).text("--transport", transport);
  o.text("--targets", targets).text("--security", security).text("--namespace", ros_namespace);
  o.number("--tracker-stale", tracker_stale).number("--tracker-silent", tracker_silent);
  if (const int rc = o.parse(); rc >= 0) return rc;
  config::ControllerConfig c;
  try {
    const sim::Scenario sc = sim::load_scenario(argv[1]);
    c.name = sc.name;
    for (const sim::RobotSpec& r : sc.robots) c.robots.push_back({r.name, r.type, r.base});
    c.planner_name = sc.planner_name;
    c.parameters = sc.parameters;
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-config: error: %s\n", e.what());
    return cli::kExitInputError;
  }
  if (!planner.empty()) {
    c.planner_name = planner;
    if (!config::apply_planner(planner, c.parameters))
      return cli::usage_error(kProgram, kUsage, "--planner must be cfk, paper or none");
  }
  if (!transport.empty() && transport != "can" && transport != "dds")
    return cli::usage_error(kProgram, kUsage, "--transport must be can or dds");
  c.cell.dds = transport.empty() ? c.robots.size() > static_cast<std::size_t>(kMaxRobotsPerBus) : transport == "dds";
  if (!targets.empty() && targets != "can" && targets != "dds")
    return cli::usage_error(kProgram, kUsage, "--targets must be can or dds");
  if (targets == "dds" && !c.cell.dds)
    return cli::usage_error(kProgram, kUsage, "--targets dds needs a cell over DDS (--transport dds)");
  c.cell.settings.targets_from_dds = targets == "dds";
  if (!ros_namespace.empty() && !c.cell.dds)
    return cli::usage_error(kProgram, kUsage, "--namespace needs a cell over DDS (--transport dds)");
  if (!ros_namespace.empty()) c.cell.settings.ros_namespace = ros_namespace;  // checked with the config below
  if (!security.empty() && !c.cell.dds)
    return cli::usage_error(kProgram, kUsage, "--security needs a cell over DDS (--transport dds)");
  if (!security.empty()) c.cell.settings.security = std::filesystem::absolute(security).lexically_normal().string();
  if (rate > 0.0) c.parameters.period_s = 1.0 / rate;
  if (tracker_stale > 0.0) c.node.tracker.stale_after_ns = static_cast<std::uint64_t>(tracker_stale * 1e9);
  if (tracker_silent > 0.0) c.node.tracker.silent_after_ns = static_cast<std::uint64_t>(tracker_silent * 1e9);
  const std::string text = config::config_json(c).dump(2) + "\n";
  try {
    (void)config::parse_controller_config(text, out.empty() ? "the config" : out);  // what the controller will say
  } catch (const config::FieldError& e) {
    std::fprintf(stderr, "cfk-config: error: %s\n", e.what());
    return cli::kExitInputError;
  }
  if (out.empty()) {
    std::cout << text;
    return cli::kExitOk;
  }
  std::ofstream file(out);
  if (!(file << text)) {
    std::fprintf(stderr, "cfk-config: error: cannot write %s\n", out.c_str());
    return cli::kExitInputError;
  }
  return cli::kExitOk;
}
