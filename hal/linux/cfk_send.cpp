// cfk-send: one target or hold for one arm, typed by a person (firmware/DESIGN.md §4, target 0x300 + n), in
// place of a task source. It prints what it sent and what the controller made of it.
//
//   cfk-send target ARM X Y Z ROLL PITCH YAW [--robot K] [--config FILE] [--for S] [--iface vcan0]
//   cfk-send hold ARM [--robot K] [--config FILE] [--for S] [--iface vcan0]
//
// ARM is the arm's name in its robot's model: a Baxter's "left" or "right", a Panda's or an
// iiwa's "arm". Its node follows from the cell (firmware/DESIGN.md §4: the arms robot by robot):
// --config names the controller's config to read the cell's robots from; without it the cell
// is taken to be Baxters (robot K: left 2K+1, right 2K+2).
// X Y Z in m, roll-pitch-yaw in rad, world frame (the tool pose as in a scenario's waypoints).
// The target stands for --for seconds (default 30, at most 655) unless a newer one comes: the
// controller holds the arm after it. Before sending, cfk-send listens for the arm's status
// (0x380 + n, 10 Hz) to continue its target sequence; it refuses to send when no controller reports
// the arm within 1 s, and exits 1 when the controller refuses the target (out of reach, inside a
// body: the status says which). A bad pose (not a number, not finite, beyond 10 m) is refused
// before anything is sent.

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <Eigen/Geometry>

#include "control/input_checks.hpp"
#include "linux/cli.hpp"
#include "linux/clock.hpp"
#include "linux/config/controller_config.hpp"
#include "linux/socketcan.hpp"
#include "proto/frames.hpp"

namespace {

using namespace cfk;

constexpr const char* kProgram = "cfk-send";
constexpr const char* kUsage =
    "usage: cfk-send target ARM X Y Z ROLL PITCH YAW [--robot K] [--config FILE] [--for S] [--iface vcan0]\n"
    "       cfk-send hold ARM [--robot K] [--config FILE] [--for S] [--iface vcan0]\n"
    "       (metres and radians, world frame; the target stands for --for S seconds, default 30)\n";
constexpr std::uint64_t kListenNs = 1'000'000'000ULL;

/// The next status of `node` within `wait_ns`; false if none came.
bool next_status(hal::SocketCan& bus, int node, std::uint64_t wait_ns, proto::StatusFrame& out) {
  const hal::MonotonicClock clock;
  const std::uint64_t until = clock.now_ns() + wait_ns;
  for (std::uint64_t now = clock.now_ns(); now < until; now = clock.now_ns()) {
    bus.wait(static_cast<std::int64_t>(until - now));
    hal::CanFrame f;
    while (bus.receive(f) == hal::BusStatus::kOk) {
      if (proto::decode_arm_status(f, node, out) == proto::DecodeStatus::kOk) return true;
    }
  }
  return false;
}

const char* flags_text(std::uint8_t flags) {
  if ((flags & proto::kStatusStopping) != 0U) return "stopping (the tracker or a peer is silent)";
  if ((flags & proto::kStatusTargetLive) != 0U) return "following its target";
  if ((flags & proto::kStatusTargetHold) != 0U) return "holding (asked to)";
  return "holding (no target)";
}

/// The node of arm `side` of robot `robot`: from the config's cell when there is one, else in a
/// cell of Baxters; -1 (and `why`) when there is no such arm.
int node_of(const std::string& config_path, int robot, const std::string& side, std::string& why) {
  std::array<RobotType, kMaxRobots> types{};
  int robots = kMaxRobots;
  if (!config_path.empty()) {
    try {
      const config::ControllerConfig c = config::load_controller_config(config_path);
      robots = static_cast<int>(c.robots.size());
      for (int r = 0; r < robots; ++r) types[static_cast<std::size_t>(r)] = c.robots[static_cast<std::size_t>(r)].type;
    } catch (const config::FieldError& e) {
      why = e.what();
      return -1;
    }
  }
  CellLayout layout;
  if (!make_cell_layout(types, robots, layout) || robot >= robots) {
    why = "--robot " + std::to_string(robot) + ": the cell has robots 0.." + std::to_string(robots - 1);
    return -1;
  }
  const RobotTable& table = *robot_model(types[static_cast<std::size_t>(robot)]).robot;
  std::string names;
  for (int a = 0; a < table.num_arms; ++a) {
    if (side == table.arms[static_cast<std::size_t>(a)].name) return proto::node_of_arm(layout.arm(robot, a));
    names += std::string(a ? "' or '" : "") + table.arms[static_cast<std::size_t>(a)].name;
  }
  why = "robot " + std::to_string(robot) + " (a " + table.name + ") has no arm '" + side + "': its arms are '" + names +
        "'" + (config_path.empty() ? " (without --config the cell is taken to be Baxters)" : "");
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 2); rc >= 0) return rc;
  const std::string command = argv[1], side = argv[2];
  if (command != "target" && command != "hold")
    return cli::usage_error(kProgram, kUsage, "the command is 'target' or 'hold', not '" + command + "'");
  const bool hold = command == "hold";
  const int positional = hold ? 2 : 8;  // (not standard_options' check: a negative coordinate starts with '-')
  if (argc <= positional) return cli::usage_error(kProgram, kUsage, "missing argument");
  double pose[6] = {};
  static const char* const kNames[6] = {"X", "Y", "Z", "ROLL", "PITCH", "YAW"};
  for (int i = 0; i < (hold ? 0 : 6); ++i) {
    char* end = nullptr;
    pose[i] = std::strtod(argv[3 + i], &end);
    if (end == argv[3 + i] || *end != '\0' || !std::isfinite(pose[i]))
      return cli::usage_error(kProgram, kUsage,
                              std::string(kNames[i]) + " '" + argv[3 + i] + "' is not a finite number");
    if (i < 3 && std::fabs(pose[i]) > proto::kMaxTargetDistance_m) {
      std::fprintf(stderr, "cfk-send: error: %s = %g m is beyond the target frame's %.0f m\n", kNames[i], pose[i],
                   proto::kMaxTargetDistance_m);
      return cli::kExitInputError;
    }
  }
  std::string iface = "vcan0";
  long robot = 0;
  double valid_for = 30.0;
  cli::Options o(argc, argv, positional + 1, kProgram, kUsage);
  std::string config_path;
  o.text("--iface", iface).integer("--robot", robot).number("--for", valid_for).text("--config", config_path);
  if (const int rc = o.parse(); rc >= 0) return rc;
  if (robot < 0 || robot >= kMaxRobots)
    return cli::usage_error(kProgram, kUsage, "--robot must be 0.." + std::to_string(kMaxRobots - 1));
  if (!(valid_for >= 0.01 && valid_for <= 655.0))
    return cli::usage_error(kProgram, kUsage, "--for must be in [0.01, 655] s");
  std::string why;
  const int node = node_of(config_path, static_cast<int>(robot), side, why);
  if (node < 0) {
    std::fprintf(stderr, "cfk-send: error: %s\n", why.c_str());
    return cli::kExitInputError;
  }

  std::string error;
  auto bus = hal::SocketCan::open(
      iface, {{proto::kArmStatusBase + static_cast<std::uint32_t>(node), hal::kStandardIdMask}}, error);
  if (!bus) {
    std::fprintf(stderr, "cfk-send: error: %s\n", error.c_str());
    return cli::kExitInputError;
  }
  proto::StatusFrame before;
  if (!next_status(*bus, node, kListenNs, before)) {
    std::fprintf(stderr,
                 "cfk-send: error: no controller reports node %d (robot %ld %s) on %s within 1 s; nothing sent\n", node,
                 robot, side.c_str(), iface.c_str());
    return cli::kExitInputError;
  }
  proto::TargetFrame t;
  t.hold = hold;
  t.valid_for_s = valid_for;
  // A live stream or standing order: continue its sequence; nothing live: any sequence is taken.
  t.sequence = static_cast<std::uint8_t>(before.target_sequence + 1U);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(pose[5], Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pose[4], Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(pose[3], Eigen::Vector3d::UnitX()));
  if (!hold) {
    t.position_m = {pose[0], pose[1], pose[2]};
    t.quaternion = {q.w(), q.x(), q.y(), q.z()};
  }
  hal::CanFrame f;
  if (proto::encode_target(node, t, f) != proto::EncodeStatus::kOk || bus->send(f) != hal::BusStatus::kOk) {
    std::fprintf(stderr, "cfk-send: error: the target frame could not be %s\n",
                 proto::encode_target(node, t, f) != proto::EncodeStatus::kOk ? "encoded" : "sent");
    return cli::kExitInputError;
  }
  if (hold) {
    std::printf("cfk-send: node %d (robot %ld %s): hold for %.2f s, sequence %u\n", node, robot, side.c_str(),
                valid_for, t.sequence);
  } else {
    std::printf(
        "cfk-send: node %d (robot %ld %s): target xyz (%.4f, %.4f, %.4f) m rpy (%.4f, %.4f, %.4f) rad "
        "for %.2f s, sequence %u\n",
        node, robot, side.c_str(), pose[0], pose[1], pose[2], pose[3], pose[4], pose[5], valid_for, t.sequence);
  }
  // What the controller made of it: the first status that has seen this sequence.
  proto::StatusFrame after;
  const hal::MonotonicClock clock;
  const std::uint64_t until = clock.now_ns() + kListenNs;
  while (clock.now_ns() < until && next_status(*bus, node, until - clock.now_ns(), after)) {
    if (after.target_sequence != t.sequence) continue;
    const auto fault = static_cast<control::InputFault>(after.fault);
    if (control::is_target_fault(fault)) {
      std::printf("cfk-send: the controller refused it: %s; the arm holds\n", control::to_string(fault));
      return cli::kExitInputError;
    }
    if (after.has_goal) {
      std::printf("cfk-send: the controller: %s, %.3f m and %.3f rad to go\n", flags_text(after.flags),
                  after.goal_distance_m, after.goal_angle_rad);
    } else {
      std::printf("cfk-send: the controller: %s\n", flags_text(after.flags));
    }
    return cli::kExitOk;
  }
  std::fprintf(stderr,
               "cfk-send: error: the controller's status did not show sequence %u within 1 s (was the frame "
               "rejected? see its summary)\n",
               t.sequence);
  return cli::kExitInputError;
}
