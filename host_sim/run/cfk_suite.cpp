// cfk-suite: randomised avoidance episodes (fixed seed) of one or every scenario family
// (run/families.hpp): one robot (a Baxter, or --robot TYPE), every arm reaching from the neutral
// pose to a random configuration and back; `crossing` (the default) has 1-3 spheres on random crossing paths
// through the workspace, the others throw, run head-on, pass one arm to the other, come at an
// arm near the torso, or walk in. Each episode runs through the same kinematic runner as cfk-run,
// once per planner (cfk, paper, and the baseline without any collision term). Prints tables per
// family and writes JSON.
//
//   cfk-suite [--family F|all] [--episodes N] [--seed S] [--robot TYPE] [--planners cfk,paper,none]
//             [--planner-settings JSON] [--json FILE] [--quiet]
//   (a family a type cannot have, pass_on on a one-arm robot, is skipped under `all` and refused by name)
//   cfk-suite [--family F] --replay K [--csv FILE] [--geometry FILE] [--scenario FILE] [--planners cfk]
//             one episode, for tools/plot (--scenario writes it as a scenario file)
//
// Exit status 0; the numbers are the result (the ctest of the same name asserts on them).

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include "linux/cli.hpp"

#include "oracle/avoidability.hpp"
#include "run/episode.hpp"
#include "run/families.hpp"

namespace {

using namespace cfk;

struct Tally {
  std::string planner;
  int episodes = 0, sphere_collision_episodes = 0, contact_episodes = 0, goals = 0;
  int open_goals = 0, open_goals_reached = 0;  ///< episodes whose goal is not blocked at the end, and of those reached
  double tracking_sum = 0.0, cycle_sum = 0.0, worst_clearance = 1e9;
  double reversals_sum = 0.0, jerk_sum = 0.0, acceleration_sum = 0.0, travel_sum = 0.0;
  std::vector<double> time_to_goal_s;      ///< episodes that reached the goal
  std::vector<double> time_to_goal_ratio;  ///< against the reference planner, episodes where both reached it
  std::vector<double> travel_ratio, jerk_ratio;
  // The avoidability oracle on this planner's exact-contact episodes (when asked for).
  bool judged = false;
  int avoidable_contacts = 0, unavoidable_contacts = 0;
  double oracle_seconds = 0.0;
  struct Verdict {
    int episode;
    std::string what;
    sim::OracleResult result;
    double exact_clearance_m;
  };
  std::vector<Verdict> verdicts;  ///< one per exact-contact episode judged

  void add(const sim::EpisodeSummary& r, bool blocked) {
    ++episodes;
    if (!blocked) {
      ++open_goals;
      open_goals_reached += r.goal_reached;
    }
    sphere_collision_episodes += r.collisions > 0;
    contact_episodes += r.exact_contact_cycles > 0;
    goals += r.goal_reached;
    tracking_sum += r.max_tracking_error_m;
    cycle_sum += r.cycle_mean_us;
    worst_clearance = std::min(worst_clearance, r.min_clearance_m);
    reversals_sum += r.motion.reversals_per_joint_s;
    jerk_sum += r.motion.jerk_rms_radps3;
    acceleration_sum += r.motion.acceleration_rms_radps2;
    travel_sum += r.motion.travel_rad;
    if (r.motion.goal_reached) time_to_goal_s.push_back(r.motion.time_to_goal_s);
  }
  /// Per-episode ratios against the reference run of the same episode.
  void compare(const sim::EpisodeSummary& r, const sim::EpisodeSummary& reference) {
    if (r.motion.goal_reached && reference.motion.goal_reached && reference.motion.time_to_goal_s > 0.0) {
      time_to_goal_ratio.push_back(r.motion.time_to_goal_s / reference.motion.time_to_goal_s);
    }
    if (reference.motion.travel_rad > 0.0) travel_ratio.push_back(r.motion.travel_rad / reference.motion.travel_rad);
    if (reference.motion.jerk_rms_radps3 > 0.0)
      jerk_ratio.push_back(r.motion.jerk_rms_radps3 / reference.motion.jerk_rms_radps3);
  }
};

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// Progress on stderr: a line rewritten in place on a terminal, one line every 10 s otherwise.
class Progress {
 public:
  Progress(int total, bool enabled) : total_(total), enabled_(enabled), tty_(isatty(2) != 0) {}
  void update(int done) {
    if (!enabled_) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const bool last = done == total_;
    if (!last && elapsed - shown_ < (tty_ ? 0.5 : 10.0)) return;
    shown_ = elapsed;
    const double rate = elapsed > 0.0 ? done / elapsed : 0.0;
    const double left = rate > 0.0 ? (total_ - done) / rate : 0.0;
    std::fprintf(stderr, "%scfk-suite: %d / %d episodes, %.1f a second, %.0f s left%s", tty_ ? "\r" : "", done, total_,
                 rate, left, tty_ && !last ? "" : "\n");
    std::fflush(stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  int total_;
  bool enabled_, tty_;
  Clock::time_point start_ = Clock::now();
  double shown_ = -1e9;
};

}  // namespace

constexpr const char* kProgram = "cfk-suite";
constexpr const char* kUsage =
    "usage: cfk-suite [--family F|all] [--episodes N] [--seed S] [--planners cfk,paper,none] [--planner-settings "
    "JSON]\n"
    "                 [--robot TYPE] [--oracle PLANNERS] [--json FILE] [--quiet]\n"
    "       cfk-suite [--family F] [--robot TYPE] --replay K [--csv FILE] [--geometry FILE] [--scenario FILE] "
    "[--planners PLANNER]\n"
    "       cfk-suite --help | --version\n"
    "  F: crossing (the default), thrown, head_on, pass_on (two-arm robots), near_torso, person\n"
    "  TYPE: baxter (the default), panda, iiwa14\n"
    "  --oracle cfk,none: the avoidability oracle judges every exact-contact episode of these planners\n";

namespace {

/// One family's run: every planner's tally.
struct FamilyRun {
  sim::Family family;
  std::vector<Tally> tallies;
};

void print_tables(const FamilyRun& run, int episodes, std::uint64_t seed, RobotType robot) {
  const std::vector<Tally>& tallies = run.tallies;
  const int arms = robot_model(robot).robot->num_arms;
  std::printf("Family '%s': %d episodes (seed %llu), one %s, %s reaching\n\n", sim::to_string(run.family), episodes,
              static_cast<unsigned long long>(seed), to_string(robot), arms == 1 ? "its arm" : "both arms");
  std::printf(
      "| planner | episodes | with sphere-model collision | with exact contact | goals reached | of goals not blocked "
      "at the end | worst clearance m | mean max tracking error m | mean cycle us |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const Tally& t : tallies) {
    std::printf("| %s | %d | %d (%.1f %%) | %d (%.1f %%) | %d (%.1f %%) | %d / %d (%.1f %%) | %.4f | %.5f | %.0f |\n",
                t.planner.c_str(), t.episodes, t.sphere_collision_episodes,
                100.0 * t.sphere_collision_episodes / t.episodes, t.contact_episodes,
                100.0 * t.contact_episodes / t.episodes, t.goals, 100.0 * t.goals / t.episodes, t.open_goals_reached,
                t.open_goals, t.open_goals > 0 ? 100.0 * t.open_goals_reached / t.open_goals : 0.0, t.worst_clearance,
                t.tracking_sum / t.episodes, t.cycle_sum / t.episodes);
  }
  std::printf("\nMotion (means over the episodes; ratios per episode against 'none', the median of them)\n\n");
  std::printf(
      "| planner | reversals / joint / s | RMS acceleration rad/s^2 | RMS jerk rad/s^3 | travel rad | median time to "
      "goal s | "
      "median time to goal / none | median travel / none | median RMS jerk / none |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const Tally& t : tallies) {
    std::printf("| %s | %.3f | %.2f | %.1f | %.2f | %.2f | %.3f | %.3f | %.2f |\n", t.planner.c_str(),
                t.reversals_sum / t.episodes, t.acceleration_sum / t.episodes, t.jerk_sum / t.episodes,
                t.travel_sum / t.episodes, median(t.time_to_goal_s), median(t.time_to_goal_ratio),
                median(t.travel_ratio), median(t.jerk_ratio));
  }
  std::printf("\n");
  for (const Tally& t : tallies) {
    if (!t.judged) continue;
    std::printf("Avoidability oracle, %s: %d exact-contact episodes, %d avoidable, %d not found (%.0f s)\n\n",
                t.planner.c_str(), t.contact_episodes, t.avoidable_contacts, t.unavoidable_contacts, t.oracle_seconds);
    if (t.verdicts.empty()) continue;
    std::printf("| episode | what | exact clearance m | verdict | best clearance m | found from | window s |\n");
    std::printf("|---:|---|---:|---|---:|---|---|\n");
    for (const Tally::Verdict& v : t.verdicts) {
      std::printf("| %d | %s | %.4f | %s | %.4f | %s | %.2f-%.2f |\n", v.episode, v.what.c_str(), v.exact_clearance_m,
                  sim::to_string(v.result.verdict), v.result.best_clearance_m,
                  v.result.found_from.empty() ? "-" : v.result.found_from.c_str(), v.result.window_start_s,
                  v.result.window_end_s);
    }
    std::printf("\n");
  }
}

/// Every family side by side, one row per family and planner.
void print_overview(const std::vector<FamilyRun>& runs) {
  std::printf("Families side by side\n\n");
  std::printf(
      "| family | planner | episodes | with exact contact | of which the oracle avoids | goals reached | of goals not "
      "blocked | worst exact clearance m | reversals / joint / s | median travel / none |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const FamilyRun& run : runs) {
    for (const Tally& t : run.tallies) {
      const std::string avoidable = t.judged ? std::to_string(t.avoidable_contacts) : "-";
      std::printf("| %s | %s | %d | %d | %s | %d | %d / %d | %.4f | %.3f | %.3f |\n", sim::to_string(run.family),
                  t.planner.c_str(), t.episodes, t.contact_episodes, avoidable.c_str(), t.goals, t.open_goals_reached,
                  t.open_goals, t.worst_clearance, t.reversals_sum / t.episodes, median(t.travel_ratio));
    }
  }
  std::printf("\n");
}

nlohmann::json tally_json(const Tally& t) {
  nlohmann::json oracle = nullptr;
  if (t.judged) {
    oracle = {{"avoidable_contact_episodes", t.avoidable_contacts},
              {"not_found_contact_episodes", t.unavoidable_contacts},
              {"seconds", t.oracle_seconds},
              {"episodes", nlohmann::json::array()}};
    for (const Tally::Verdict& v : t.verdicts) {
      nlohmann::json e = v.result.to_json();
      e["episode"] = v.episode;
      e["what"] = v.what;
      e["exact_clearance_m"] = v.exact_clearance_m;
      oracle["episodes"].push_back(e);
    }
  }
  return {{"planner", t.planner},
          {"oracle", oracle},
          {"episodes", t.episodes},
          {"sphere_collision_episodes", t.sphere_collision_episodes},
          {"contact_episodes", t.contact_episodes},
          {"goals_reached", t.goals},
          {"goals_not_blocked", t.open_goals},
          {"goals_not_blocked_reached", t.open_goals_reached},
          {"worst_clearance_m", t.worst_clearance},
          {"mean_max_tracking_error_m", t.tracking_sum / t.episodes},
          {"mean_cycle_us", t.cycle_sum / t.episodes},
          {"motion",
           {{"mean_reversals_per_joint_s", t.reversals_sum / t.episodes},
            {"mean_acceleration_rms_radps2", t.acceleration_sum / t.episodes},
            {"mean_jerk_rms_radps3", t.jerk_sum / t.episodes},
            {"mean_travel_rad", t.travel_sum / t.episodes},
            {"median_time_to_goal_s", number_or_null(median(t.time_to_goal_s))},
            {"median_time_to_goal_ratio", number_or_null(median(t.time_to_goal_ratio))},
            {"median_travel_ratio", number_or_null(median(t.travel_ratio))},
            {"median_jerk_ratio", number_or_null(median(t.jerk_ratio))}}}};
}

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage); rc >= 0) return rc;
  long episodes_option = 1000, seed_option = 2026, replay_option = -1;
  std::string planners = "cfk,paper,none", json_path, settings, family_option = "crossing";
  bool quiet = false;
  std::string csv_path, geometry_path, scenario_path, oracle_option, robot_option = "baxter";
  cli::Options options(argc, argv, 1, kProgram, kUsage);
  options.integer("--episodes", episodes_option).integer("--seed", seed_option).text("--planners", planners);
  options.text("--planner-settings", settings).text("--json", json_path).flag("--quiet", quiet);
  options.integer("--replay", replay_option).text("--csv", csv_path).text("--geometry", geometry_path);
  options.text("--scenario", scenario_path).text("--family", family_option).text("--oracle", oracle_option);
  options.text("--robot", robot_option);
  if (const int rc = options.parse(); rc >= 0) return rc;
  RobotType robot = RobotType::kBaxter;
  if (!robot_type_named(robot_option.c_str(), robot))
    return cli::usage_error(kProgram, kUsage, "--robot '" + robot_option + "' is not a robot type this build has");
  if (episodes_option < 1 || seed_option < 0)
    return cli::usage_error(kProgram, kUsage, "--episodes must be >= 1, --seed >= 0");
  std::vector<sim::Family> families;
  if (family_option == "all") {
    for (int f = 0; f < sim::kNumFamilies; ++f) {
      if (sim::family_applies(static_cast<sim::Family>(f), robot)) families.push_back(static_cast<sim::Family>(f));
    }
  } else {
    sim::Family f{};
    if (!sim::parse_family(family_option, f))
      return cli::usage_error(kProgram, kUsage, "--family '" + family_option + "' is not a family");
    if (!sim::family_applies(f, robot)) {
      return cli::usage_error(kProgram, kUsage,
                              "--family " + family_option + " needs two arms; a " + robot_option + " has one");
    }
    families.push_back(f);
  }
  const int episodes = static_cast<int>(episodes_option);
  const auto seed = static_cast<std::uint64_t>(seed_option);
  const int replay = static_cast<int>(replay_option);
  auto split = [](const std::string& text) {
    std::vector<std::string> out;
    std::stringstream list(text);
    for (std::string p; std::getline(list, p, ',');) out.push_back(p);
    return out;
  };
  const std::vector<std::string> planner_names = split(planners), judged = split(oracle_option);
  for (const std::string& p : judged) {
    if (std::find(planner_names.begin(), planner_names.end(), p) == planner_names.end())
      return cli::usage_error(kProgram, kUsage, "--oracle: planner '" + p + "' is not among --planners");
  }

  // Every run of a planner: its name, then the --planner-settings over it.
  auto set_planner = [&settings](sim::Scenario& s, const std::string& planner) {
    s.planner_name = planner;
    if (!sim::apply_planner(planner, s.parameters)) {
      std::fprintf(stderr, "cfk-suite: unknown planner '%s'\n", planner.c_str());
      return false;
    }
    if (!settings.empty()) sim::apply_planner_settings(settings, s);
    return true;
  };
  try {
    sim::Scenario check;
    if (!settings.empty()) sim::apply_planner_settings(settings, check);
    for (const std::string& p : planner_names) {
      if (!set_planner(check, p)) return cli::kExitUsageError;
    }
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-suite: error: %s\n", e.what());
    return cli::kExitUsageError;
  }
  if (replay >= 0) {
    if (families.size() != 1) return cli::usage_error(kProgram, kUsage, "--replay needs one --family");
    sim::FamilySource source(families.front(), seed, robot);
    sim::Scenario s;
    for (int e = 0; e <= replay; ++e) s = source.next();
    (void)set_planner(s, planner_names.front());
    if (!scenario_path.empty()) {
      std::ofstream out(scenario_path);
      out << sim::scenario_json(s);
      if (!out) {
        std::fprintf(stderr, "cfk-suite: error: cannot write '%s'\n", scenario_path.c_str());
        return cli::kExitInputError;
      }
    }
    std::FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
    std::FILE* geometry = geometry_path.empty() ? nullptr : std::fopen(geometry_path.c_str(), "w");
    if ((!csv_path.empty() && csv == nullptr) || (!geometry_path.empty() && geometry == nullptr)) {
      std::fprintf(stderr, "cfk-suite: error: cannot write the CSV or geometry file\n");
      return cli::kExitInputError;
    }
    std::fprintf(stderr, "cfk-suite: %s\n", s.description.c_str());
    const sim::EpisodeSummary r = sim::run_episode(s, sim::EpisodeFiles{csv, geometry, {}, nullptr});
    std::printf("%s\n", r.json().c_str());
    if (csv) std::fclose(csv);
    if (geometry) std::fclose(geometry);
    const std::vector<std::string> refused = sim::refusal_messages(r);
    for (const std::string& line : refused) std::fprintf(stderr, "cfk-suite: episode %d: %s\n", replay, line.c_str());
    return refused.empty() ? 0 : 1;
  }
  // The reference of the motion ratios: the baseline without avoidance when it runs.
  int reference = -1;
  for (std::size_t i = 0; i < planner_names.size(); ++i) {
    if (planner_names[i] == "none") reference = static_cast<int>(i);
  }
  Progress progress(episodes * static_cast<int>(families.size()), !quiet);
  std::vector<FamilyRun> runs;
  for (const sim::Family family : families) {
    FamilyRun run{family, {}};
    for (const std::string& p : planner_names) {
      run.tallies.push_back(Tally{p});
      run.tallies.back().judged = std::find(judged.begin(), judged.end(), p) != judged.end();
    }
    sim::FamilySource source(family, seed, robot);
    for (int e = 0; e < episodes; ++e) {
      std::string what;
      const sim::Scenario base = source.next(&what);
      const bool blocked = sim::goal_blocked(base);
      std::vector<sim::EpisodeSummary> results;
      for (Tally& t : run.tallies) {
        sim::Scenario s = base;
        (void)set_planner(s, t.planner);
        std::vector<std::vector<JointVector>> joints;
        sim::EpisodeFiles files;
        files.joints = t.judged ? &joints : nullptr;
        results.push_back(sim::run_episode(s, files));
        const sim::EpisodeSummary& r = results.back();
        t.add(r, blocked);
        if (t.judged && r.exact_contact_cycles > 0) {
          Tally::Verdict v{e, what, sim::decide_avoidability(s, joints), r.min_clearance_m};
          v.result.trajectory.clear();  // not kept: the table and the JSON say what it found
          t.oracle_seconds += v.result.seconds;
          // Exact contact implies sphere-model contact (the spheres enclose the cylinders), so the
          // oracle always has a window to decide; what it cannot avoid is counted as not found.
          if (v.result.verdict == sim::Avoidability::kAvoidable) {
            ++t.avoidable_contacts;
          } else {
            ++t.unavoidable_contacts;
          }
          t.verdicts.push_back(v);
        }
        if (!quiet && (r.exact_contact_cycles > 0 || !r.goal_reached) && t.planner == "cfk") {
          std::fprintf(
              stderr, "%s episode %d (%s; %s): %d contact cycles, min clearance %.4f m, goal %s\n",
              sim::to_string(family), e, t.planner.c_str(), what.c_str(), r.exact_contact_cycles, r.min_clearance_m,
              r.goal_reached ? "reached" : (blocked ? "not reached (an obstacle is on it at the end)" : "not reached"));
        }
      }
      if (reference >= 0) {
        for (std::size_t i = 0; i < run.tallies.size(); ++i)
          run.tallies[i].compare(results[i], results[static_cast<std::size_t>(reference)]);
      }
      progress.update(static_cast<int>(runs.size()) * episodes + e + 1);
    }
    runs.push_back(run);
  }
  for (const FamilyRun& run : runs) print_tables(run, episodes, seed, robot);
  if (runs.size() > 1) print_overview(runs);
  if (!json_path.empty()) {
    nlohmann::json j{
        {"robot", robot_option}, {"episodes", episodes}, {"seed", seed}, {"families", nlohmann::json::array()}};
    for (const FamilyRun& run : runs) {
      nlohmann::json f{{"family", sim::to_string(run.family)}, {"planners", nlohmann::json::array()}};
      for (const Tally& t : run.tallies) f["planners"].push_back(tally_json(t));
      j["families"].push_back(f);
    }
    std::ofstream(json_path) << j.dump(2) << "\n";
  }
  return 0;
}
