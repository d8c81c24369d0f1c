// cfk-suite: randomised avoidance episodes (fixed seed): one Baxter, both arms reaching from the
// neutral pose to a random configuration and back, 1-3 spheres on random crossing paths through
// the workspace. Each episode runs through the same kinematic runner as cfk-run, once per planner
// (cfk, paper, and the baseline without any collision term). Prints a table and writes JSON.
//
//   cfk-suite [--episodes N] [--seed S] [--planners cfk,paper,none] [--planner-settings JSON] [--json FILE] [--quiet]
//   cfk-suite --replay K --csv FILE [--geometry FILE] [--planners cfk]   one episode, for tools/plot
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
#include "generated/baxter_model.hpp"
#include "kinematics/kinematics.hpp"
#include "linux/cli.hpp"

#include "run/episode.hpp"

namespace {

using namespace cfk;

JointVector neutral() {
  JointVector q;
  q << 0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0;
  return q;
}

/// Spheres of the robot that no joint moves: the base-fixed ones and each shoulder's spheres on
/// the first joint's axis. An obstacle driven into them cannot be avoided by any planner, so the
/// suite's crossing paths keep clear of them (world frame, robot at the origin).
std::vector<std::pair<Eigen::Vector3d, double>> immovable_spheres() {
  std::vector<std::pair<Eigen::Vector3d, double>> out;
  const SphereSetTable& set = generated::kBaxterSpheresTight;
  for (int i = 0; i < set.num_static_spheres; ++i) {
    const SphereTable& t = set.static_spheres[static_cast<std::size_t>(i)];
    out.emplace_back(Eigen::Vector3d(t.center_m[0], t.center_m[1], t.center_m[2]), t.radius_m);
  }
  for (int a = 0; a < kArmsPerRobot; ++a) {
    ArmModel model;
    if (make_arm_model(generated::kBaxter.arms[static_cast<std::size_t>(a)], model) != ModelStatus::kOk) continue;
    ArmData data;
    forward_kinematics(model, data, JointVector::Zero());
    for (int i = 0; i < set.num_arm_spheres[static_cast<std::size_t>(a)]; ++i) {
      const SphereTable& t = set.arm_spheres[static_cast<std::size_t>(a)][static_cast<std::size_t>(i)];
      const Eigen::Vector3d c(t.center_m[0], t.center_m[1], t.center_m[2]);
      if (t.body == 0 && model.axis[0].cross(c).norm() < 1e-12)
        out.emplace_back(transform_point(data.body[0], c), t.radius_m);
    }
  }
  return out;
}

/// Whether the obstacle's path over [0, duration] keeps `margin` from every immovable sphere.
bool clear_of_robot(const sim::ObstacleSpec& o, double duration_s,
                    const std::vector<std::pair<Eigen::Vector3d, double>>& fixed) {
  constexpr double kMargin_m = 0.05;
  for (double t = 0.0; t <= duration_s; t += 0.05) {
    const Eigen::Vector3d x = o.trajectory.position(t);
    for (const auto& [c, r] : fixed) {
      if ((x - c).norm() < r + o.radius_m + kMargin_m) return false;
    }
  }
  return true;
}

sim::Scenario episode(std::mt19937_64& rng, int index) {
  static const std::vector<std::pair<Eigen::Vector3d, double>> fixed = immovable_spheres();
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  sim::Scenario s;
  s.name = "suite_" + std::to_string(index);
  s.duration_s = 10.0;  // back at neutral by 7 s, then 3 s to finish what avoidance delayed
  sim::RobotSpec robot;
  robot.name = "baxter";
  const JointVector spread = (JointVector() << 0.6, 0.4, 0.6, 0.5, 0.6, 0.5, 0.6).finished();
  for (int a = 0; a < kArmsPerRobot; ++a) {
    sim::ArmTask& task = robot.arms[static_cast<std::size_t>(a)];
    task.initial_rad = neutral();
    JointVector reach = neutral();
    for (int j = 0; j < kNumJoints; ++j) reach(j) += spread(j) * u(rng);
    sim::Waypoint go, back;
    go.t_s = 3.0 + 0.5 * u(rng);
    go.is_joints = true;
    go.q_rad = reach;
    back.t_s = 7.0;
    back.is_joints = true;
    back.q_rad = neutral();
    task.waypoints = {go, back};
  }
  s.robots.push_back(robot);
  const int obstacles = 1 + static_cast<int>(unit(rng) * 3.0);
  for (int o = 0; o < obstacles; ++o) {
    sim::ObstacleSpec spec;
    do {  // a crossing path through the arms' workspace that does not run into the robot's body
      spec.radius_m = 0.05 + 0.05 * unit(rng);
      const double side = unit(rng) < 0.5 ? -1.0 : 1.0;
      spec.trajectory.kind = sim::Trajectory::Kind::kLinear;
      spec.trajectory.start_m = Eigen::Vector3d(0.45 + 0.5 * unit(rng), 1.5 * side, -0.2 + 0.55 * unit(rng));
      spec.trajectory.velocity_mps = Eigen::Vector3d(0.05 * u(rng), -side * (0.15 + 0.2 * unit(rng)), 0.03 * u(rng));
      spec.trajectory.t0_s = 2.0 * unit(rng);
    } while (!clear_of_robot(spec, s.duration_s, fixed));
    s.obstacles.push_back(spec);
  }
  return s;
}

/// Whether some obstacle still overlaps an arm at its final target at the end of the episode (the
/// sphere model, no margin): then no planner can reach that goal without contact, and the episode
/// says nothing about the planner's liveness.
bool goal_blocked(const sim::Scenario& s) {
  const auto controller = sim::make_controller(s);
  for (int a = 0; a < controller->num_arms(); ++a) {
    const sim::ArmTask& task = sim::arm_task(s, a);
    if (task.waypoints.empty() || !task.waypoints.back().is_joints) continue;
    control::ArmSpheres spheres;
    const int n = controller->arm_spheres(a, task.waypoints.back().q_rad, spheres);
    for (const sim::ObstacleSpec& o : s.obstacles) {
      const Eigen::Vector3d c = o.trajectory.position(s.duration_s);
      for (int m = 0; m < n; ++m) {
        if ((spheres[m].center_m - c).norm() < spheres[m].radius_m + o.radius_m) return true;
      }
    }
  }
  return false;
}

struct Tally {
  std::string planner;
  int episodes = 0, sphere_collision_episodes = 0, contact_episodes = 0, goals = 0;
  int open_goals = 0, open_goals_reached = 0;  ///< episodes whose goal is not blocked at the end, and of those reached
  double tracking_sum = 0.0, cycle_sum = 0.0, worst_clearance = 1e9;
  double reversals_sum = 0.0, jerk_sum = 0.0, acceleration_sum = 0.0, travel_sum = 0.0;
  std::vector<double> time_to_goal_s;      ///< episodes that reached the goal
  std::vector<double> time_to_goal_ratio;  ///< against the reference planner, episodes where both reached it
  std::vector<double> travel_ratio, jerk_ratio;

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
    "usage: cfk-suite [--episodes N] [--seed S] [--planners cfk,paper,none] [--planner-settings JSON] [--json FILE] "
    "[--quiet]\n"
    "       cfk-suite --replay K [--csv FILE] [--geometry FILE] [--planners PLANNER]\n"
    "       cfk-suite --help | --version\n";

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage); rc >= 0) return rc;
  long episodes_option = 1000, seed_option = 2026, replay_option = -1;
  std::string planners = "cfk,paper,none", json_path, settings;
  bool quiet = false;
  std::string csv_path, geometry_path;
  cli::Options options(argc, argv, 1, kProgram, kUsage);
  options.integer("--episodes", episodes_option).integer("--seed", seed_option).text("--planners", planners);
  options.text("--planner-settings", settings).text("--json", json_path).flag("--quiet", quiet);
  options.integer("--replay", replay_option).text("--csv", csv_path).text("--geometry", geometry_path);
  if (const int rc = options.parse(); rc >= 0) return rc;
  if (episodes_option < 1 || seed_option < 0)
    return cli::usage_error(kProgram, kUsage, "--episodes must be >= 1, --seed >= 0");
  const int episodes = static_cast<int>(episodes_option);
  const auto seed = static_cast<std::uint64_t>(seed_option);
  const int replay = static_cast<int>(replay_option);
  std::vector<Tally> tallies;
  std::stringstream list(planners);
  for (std::string p; std::getline(list, p, ',');) tallies.push_back(Tally{p});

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
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-suite: error: %s\n", e.what());
    return 2;
  }
  std::mt19937_64 rng(seed);
  if (replay >= 0) {
    sim::Scenario s;
    for (int e = 0; e <= replay; ++e) s = episode(rng, e);
    if (!set_planner(s, tallies.front().planner)) return 2;
    std::FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
    std::FILE* geometry = geometry_path.empty() ? nullptr : std::fopen(geometry_path.c_str(), "w");
    const sim::EpisodeSummary r = sim::run_episode(s, sim::EpisodeFiles{csv, geometry});
    std::printf("%s\n", r.json().c_str());
    if (csv) std::fclose(csv);
    if (geometry) std::fclose(geometry);
    const std::vector<std::string> refused = sim::refusal_messages(r);
    for (const std::string& line : refused) std::fprintf(stderr, "cfk-suite: episode %d: %s\n", replay, line.c_str());
    return refused.empty() ? 0 : 1;
  }
  // The reference of the motion ratios: the baseline without avoidance when it runs.
  int reference = -1;
  for (std::size_t i = 0; i < tallies.size(); ++i) {
    if (tallies[i].planner == "none") reference = static_cast<int>(i);
  }
  Progress progress(episodes, !quiet);
  for (int e = 0; e < episodes; ++e) {
    const sim::Scenario base = episode(rng, e);
    const bool blocked = goal_blocked(base);
    std::vector<sim::EpisodeSummary> results;
    for (Tally& t : tallies) {
      sim::Scenario s = base;
      if (!set_planner(s, t.planner)) return 2;
      results.push_back(sim::run_episode(s));
      const sim::EpisodeSummary& r = results.back();
      t.add(r, blocked);
      if (!quiet && (r.exact_contact_cycles > 0 || !r.goal_reached) && t.planner == "cfk") {
        std::fprintf(
            stderr, "episode %d (%s): %d contact cycles, min clearance %.4f m, goal %s\n", e, t.planner.c_str(),
            r.exact_contact_cycles, r.min_clearance_m,
            r.goal_reached ? "reached" : (blocked ? "not reached (an obstacle is on it at the end)" : "not reached"));
      }
    }
    if (reference >= 0) {
      for (std::size_t i = 0; i < tallies.size(); ++i)
        tallies[i].compare(results[i], results[static_cast<std::size_t>(reference)]);
    }
    progress.update(e + 1);
  }
  std::printf("Randomised suite: %d episodes (seed %llu), one Baxter, both arms reaching, 1-3 crossing spheres\n\n",
              episodes, static_cast<unsigned long long>(seed));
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
  if (!json_path.empty()) {
    nlohmann::json j{{"episodes", episodes}, {"seed", seed}, {"planners", nlohmann::json::array()}};
    for (const Tally& t : tallies) {
      j["planners"].push_back({{"planner", t.planner},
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
                                 {"median_jerk_ratio", number_or_null(median(t.jerk_ratio))}}}});
    }
    std::ofstream(json_path) << j.dump(2) << "\n";
  }
  return 0;
}
