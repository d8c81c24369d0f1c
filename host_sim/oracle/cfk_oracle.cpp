// cfk-oracle: could the contacts of a run have been avoided? Runs the scenario through the
// kinematic runner with a planner (cfk by default), and where an arm's spheres touched anything,
// asks the avoidability oracle (oracle/avoidability.hpp) whether any motion within the arms'
// limits avoids it with the obstacles' whole future known. Prints the verdict as JSON.
//
//   cfk-oracle SCENARIO [--planner cfk|paper|none] [--planner-settings JSON] [--csv FILE] [--quiet] [--verbose]
//
// --verbose: one line per IPOPT solve on stderr (window, start, pairs, iterations, clearance).
// --csv writes the oracle's trajectory (the run's outside the window): time, then every arm's joints.
// Exit status 0 for every verdict (the verdict is the result); 1 for a bad scenario.

#include <cstdio>
#include <string>

#include "linux/cli.hpp"
#include "oracle/avoidability.hpp"
#include "run/episode.hpp"

namespace {

using namespace cfk;

constexpr const char* kProgram = "cfk-oracle";
constexpr const char* kUsage =
    "usage: cfk-oracle SCENARIO [--planner cfk|paper|none] [--planner-settings JSON] [--csv FILE] [--quiet]\n"
    "                  [--verbose] [--help] [--version]\n";

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  std::string path = argv[1], planner = "cfk", settings, csv_path;
  bool quiet = false, verbose = false;
  cli::Options o(argc, argv, 2, kProgram, kUsage);
  o.text("--planner", planner).text("--planner-settings", settings).text("--csv", csv_path).flag("--quiet", quiet);
  o.flag("--verbose", verbose);
  if (const int rc = o.parse(); rc >= 0) return rc;
  sim::Scenario s;
  try {
    s = sim::load_scenario(path);
    s.planner_name = planner;
    if (!sim::apply_planner(planner, s.parameters))
      return cli::usage_error(kProgram, kUsage, "unknown planner '" + planner + "'");
    if (!settings.empty()) sim::apply_planner_settings(settings, s);
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-oracle: error: %s\n", e.what());
    return cli::kExitInputError;
  }
  std::vector<std::vector<JointVector>> run;
  sim::EpisodeFiles files;
  files.joints = &run;
  const sim::EpisodeSummary summary = sim::run_episode(s, files);
  if (!quiet) {
    std::fprintf(stderr, "cfk-oracle: %s with %s: %d exact-contact cycles, min exact clearance %.4f m; deciding...\n",
                 s.name.c_str(), planner.c_str(), summary.exact_contact_cycles, summary.min_clearance_m);
  }
  sim::OracleOptions options;
  options.verbose = verbose;
  const sim::OracleResult r = sim::decide_avoidability(s, run, options);
  nlohmann::json j = r.to_json();
  j["scenario"] = s.name;
  j["planner"] = planner;
  j["exact_contact_cycles"] = summary.exact_contact_cycles;
  j["min_exact_clearance_m"] = summary.min_clearance_m;
  std::printf("%s\n", j.dump().c_str());
  if (!csv_path.empty()) {
    std::FILE* f = std::fopen(csv_path.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "cfk-oracle: error: cannot write '%s'\n", csv_path.c_str());
      return cli::kExitInputError;
    }
    for (std::size_t k = 0; k < r.trajectory.size(); ++k) {
      std::fprintf(f, "%.4f", static_cast<double>(k) * s.parameters.period_s);
      for (const JointVector& q : r.trajectory[k]) {
        for (int i = 0; i < kNumJoints; ++i) std::fprintf(f, ",%.9f", q(i));
      }
      std::fprintf(f, "\n");
    }
    std::fclose(f);
  }
  return cli::kExitOk;
}
