// cfk-run: steps the controller against an ideal kinematic plant (q <- q_cmd each period) for a
// scenario, writes a CSV of every cycle and prints a JSON summary.
//
//   cfk-run SCENARIO [--planner cfk|paper|none] [--planner-settings JSON] [--csv FILE] [--geometry FILE] [--summary
//   FILE] [--quiet]
//
// --planner-settings takes a planner block as in a scenario file, applied over the scenario's
// (e.g. '{"cfk": {"tau": 0.8}}'), after --planner.
//
// --geometry writes, every 0.5 s of scenario time, every arm's collision cylinders (URDF) and
// spheres and the obstacles, for the 3-D snapshots of tools/plot.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "linux/cli.hpp"
#include "run/episode.hpp"
#include "scenario/scenario.hpp"

namespace {

using namespace cfk;

constexpr const char* kProgram = "cfk-run";
constexpr const char* kUsage =
    "usage: cfk-run SCENARIO [--planner cfk|paper|none] [--planner-settings JSON] [--csv FILE] [--geometry FILE]\n"
    "               [--summary FILE] [--quiet] [--help] [--version]\n";

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  std::string scenario_path = argv[1], planner, settings, csv_path, summary_path, geometry_path;
  bool quiet = false;
  cli::Options options(argc, argv, 2, kProgram, kUsage);
  options.text("--planner", planner).text("--planner-settings", settings).text("--csv", csv_path);
  options.text("--geometry", geometry_path).text("--summary", summary_path).flag("--quiet", quiet);
  if (const int rc = options.parse(); rc >= 0) return rc;

  sim::Scenario sc;
  try {
    sc = sim::load_scenario(scenario_path);
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-run: error: %s\n", e.what());
    return 1;
  }
  if (!planner.empty()) {
    sc.planner_name = planner;
    if (!sim::apply_planner(planner, sc.parameters)) {
      std::fprintf(stderr, "cfk-run: error: --planner must be cfk, paper or none\n");
      return 1;
    }
  }

  if (!settings.empty()) {
    try {
      sim::apply_planner_settings(settings, sc);
    } catch (const sim::ScenarioError& e) {
      std::fprintf(stderr, "cfk-run: error: %s\n", e.what());
      return 1;
    }
  }

  std::FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
  std::FILE* geometry = geometry_path.empty() ? nullptr : std::fopen(geometry_path.c_str(), "w");
  if ((!csv_path.empty() && !csv) || (!geometry_path.empty() && !geometry)) {
    std::fprintf(stderr, "cfk-run: error: cannot write %s\n", !csv ? csv_path.c_str() : geometry_path.c_str());
    return 1;
  }
  sim::EpisodeSummary result;
  try {
    result = sim::run_episode(sc, sim::EpisodeFiles{csv, geometry});
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-run: error: %s\n", e.what());
    return 1;
  }
  if (csv) std::fclose(csv);
  if (geometry) std::fclose(geometry);
  const std::string summary = result.json();
  if (!quiet) std::printf("%s\n", summary.c_str());
  if (!summary_path.empty()) std::ofstream(summary_path) << summary << "\n";
  // A target the controller refused is a task the run could not do: say so, exit 1.
  const std::vector<std::string> refused = sim::refusal_messages(result);
  for (const std::string& line : refused) std::fprintf(stderr, "cfk-run: %s\n", line.c_str());
  return refused.empty() ? 0 : 1;
}
