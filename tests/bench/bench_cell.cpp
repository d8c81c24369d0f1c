// cfk-bench-cell SCENARIO [--json FILE]: the cell's control cycles timed on this machine. The
// scenario's robots run in one process on the in-memory bus (tests/faults/virtual_cell), each
// controller's cycle (node::ControllerNode::cycle: inputs from the bus, the planner, commands and
// broadcast) timed alone on the steady clock — what one controller per robot on its own core
// would spend. Peers measured in the same run: the paper's planner, and one controller for the
// whole cell (the paper's central set-up) with either planner.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "faults/virtual_cell.hpp"
#include "linux/cli.hpp"
#include "linux/record/json_summary.hpp"

namespace {

using nlohmann::json;

constexpr const char* kProgram = "cfk-bench-cell";
constexpr const char* kUsage = "usage: cfk-bench-cell SCENARIO [--json FILE] [--help] [--version]\n";

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cfk::cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  std::string json_path;
  if (const int rc = cfk::cli::Options(argc, argv, 2, kProgram, kUsage).text("--json", json_path).parse(); rc >= 0)
    return rc;
  cfk::sim::Scenario base;
  try {
    base = cfk::sim::load_scenario(argv[1]);
  } catch (const cfk::sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-bench-cell: error: %s\n", e.what());
    return 1;
  }
  const double period_us = 1e6 * base.parameters.period_s;
  std::printf("%-10s %-22s %-12s %10s %10s %10s %8s %6s %9s\n", "planner", "set-up", "controller", "mean us", "p99 us",
              "max us", "p99<T", "goals", "gap mm");
  json out = json::array();
  for (const char* planner : {"cfk", "paper"}) {
    for (bool per_robot : {true, false}) {
      cfk::sim::Scenario sc = base;
      sc.planner_name = planner;
      if (!cfk::sim::apply_planner(planner, sc.parameters)) return 1;
      cfk::test::VirtualCell cell(sc, per_robot);
      if (!cell.start()) {
        std::fprintf(stderr, "cfk-bench-cell: the drives never became ready\n");
        return 1;
      }
      cell.run(static_cast<int>(std::lround(sc.duration_s / sc.parameters.period_s)));
      int goals = 0;
      for (int a = 0; a < cell.num_arms(); ++a) goals += cell.goal_reached(a) ? 1 : 0;
      for (int i = 0; i < cell.num_controllers(); ++i) {
        const cfk::record::Histogram& us = cell.cycle_us(i);
        const double mean = us.mean(), p99 = us.quantile(0.99), max = us.max();
        const std::string who = per_robot ? "robot " + std::to_string(i) : "all robots";
        std::printf("%-10s %-22s %-12s %10.0f %10.0f %10.0f %8s %3d/%-2d %9.1f\n", planner,
                    per_robot ? "one per robot (cell)" : "one for the cell", who.c_str(), mean, p99, max,
                    p99 < period_us ? "yes" : "NO", goals, cell.num_arms(), 1000 * cell.min_robot_gap());
        out.push_back({{"planner", planner},
                       {"per_robot", per_robot},
                       {"controller", who},
                       {"mean_us", mean},
                       {"p99_us", p99},
                       {"max_us", max},
                       {"period_us", period_us},
                       {"goals", goals},
                       {"arms", cell.num_arms()},
                       {"min_gap_m", cell.min_robot_gap()}});
      }
    }
  }
  if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  return 0;
}
