// cfk-task: the scenario's arm tasks as a task planner on the bus would give them (firmware/DESIGN.md §4,
// target 0x300 + n): at every SYNC, each tasked arm's target for the next cycle's step (the
// scenario's interpolation, as cfk-run gives it: the pose at t + dt of the cycle that plans with
// it), as a stream (validity 0: the controller holds the arm when the stream stops). Arms without
// waypoints get nothing (they hold). It follows the cell's time (TIME and SYNC), so it may start
// late or be restarted. A person replaces it with cfk-send.
//
//   cfk-task SCENARIO [--iface vcan0] [--robot K] [--epoch-cycle N] [--summary FILE]
//
// --robot K: only robot K's arms (a cell where each robot has its own task source). --epoch-cycle N:
// the scenario's time 0 is the cell's cycle N (as cfk-controller --first-cycle N starts it). Runs
// until SIGINT or SIGTERM.

#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "linux/cli.hpp"
#include "linux/record/json_summary.hpp"
#include "linux/socketcan.hpp"
#include "node/target_link.hpp"
#include "scenario/scenario.hpp"
#include "sources/cycle_follower.hpp"

namespace {

using namespace cfk;

constexpr const char* kProgram = "cfk-task";
constexpr const char* kUsage =
    "usage: cfk-task SCENARIO [--iface vcan0] [--robot K] [--epoch-cycle N] [--summary FILE] [--help] [--version]\n";

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  std::string iface = "vcan0", summary;
  long robot = -1, epoch = 0;
  cli::Options o(argc, argv, 2, kProgram, kUsage);
  o.text("--iface", iface).integer("--robot", robot).text("--summary", summary).integer("--epoch-cycle", epoch);
  if (const int rc = o.parse(); rc >= 0) return rc;
  if (epoch < 0) return cli::usage_error(kProgram, kUsage, "--epoch-cycle must be 0 or more");
  sim::Scenario sc;
  std::vector<ArmModel> models;
  CellLayout layout;
  try {
    sc = sim::load_scenario(argv[1]);
    layout = sim::cell_layout(sc);
    for (int a = 0; a < layout.num_arms; ++a) models.push_back(sim::world_arm_model(sc, a));
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-task: error: %s\n", e.what());
    return cli::kExitInputError;
  }
  if (robot < -1 || robot >= static_cast<long>(sc.robots.size())) {
    std::fprintf(stderr, "cfk-task: error: --robot %ld: the scenario has robots 0..%zu\n", robot, sc.robots.size() - 1);
    return cli::kExitInputError;
  }
  std::vector<int> arms;  // the tasked arms this source speaks for
  for (int a = 0; a < static_cast<int>(models.size()); ++a) {
    if ((robot < 0 || layout.robot_of[static_cast<std::size_t>(a)] == robot) && !sim::arm_task(sc, a).waypoints.empty())
      arms.push_back(a);
  }
  std::string error;
  auto bus = hal::SocketCan::open(
      iface, {{proto::kSyncId, hal::kStandardIdMask}, {proto::kTimeId, hal::kStandardIdMask}}, error);
  if (!bus) {
    std::fprintf(stderr, "cfk-task: error: %s\n", error.c_str());
    return cli::kExitInputError;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  sim::CycleFollower clock(static_cast<std::uint64_t>(epoch));
  std::vector<std::uint8_t> sequence(models.size(), 0);
  std::uint64_t sent = 0, failures = 0;
  while (!g_stop) {
    bus->wait(100'000'000);
    hal::CanFrame f;
    while (bus->receive(f) == hal::BusStatus::kOk) {
      if (!clock.on_frame(f)) continue;
      // The cycle after this SYNC plans at (cycle + 1) dt for the step that ends at (cycle + 2) dt.
      const double dt = clock.period_s();
      const double t = static_cast<double>(clock.scenario_cycle() + 2) * dt;
      for (const int a : arms) {
        const proto::TargetFrame target =
            node::target_frame_of(sim::task_target_at(sc, models[static_cast<std::size_t>(a)], a, t),
                                  sequence[static_cast<std::size_t>(a)]++);
        hal::CanFrame out;
        if (proto::encode_target(proto::node_of_arm(a), target, out) != proto::EncodeStatus::kOk ||
            bus->send(out) != hal::BusStatus::kOk) {
          ++failures;
          continue;
        }
        ++sent;
      }
    }
  }
  record::write_summary({{"scenario", sc.name},
                         {"arms", arms},
                         {"targets_sent", sent},
                         {"failures", failures},
                         {"last_cycle", clock.cycle()}},
                        summary);
  return failures == 0 ? cli::kExitOk : cli::kExitInputError;
}
