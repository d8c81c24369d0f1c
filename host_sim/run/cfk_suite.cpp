// cfk-suite: randomised avoidance episodes (fixed seed): one Baxter, both arms reaching from the
// neutral pose to a random configuration and back, 1-3 spheres on random crossing paths through
// the workspace. Each episode runs through the same kinematic runner as cfk-run, once per planner
// (cfk, paper, and the baseline without any collision term). Prints a table and writes JSON.
//
//   cfk-suite [--episodes N] [--seed S] [--planners cfk,paper,none] [--json FILE] [--quiet]
//   cfk-suite --replay K --csv FILE [--geometry FILE] [--planners cfk]   one episode, for tools/plot
//
// Exit status 0; the numbers are the result (the ctest of the same name asserts on them).

#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "generated/baxter_model.hpp"
#include "kinematics/kinematics.hpp"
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
      if (t.body == 0 && model.axis[0].cross(c).norm() < 1e-12) out.emplace_back(transform_point(data.body[0], c), t.radius_m);
    }
  }
  return out;
}

/// Whether the obstacle's path over [0, duration] keeps `margin` from every immovable sphere.
bool clear_of_robot(const sim::ObstacleSpec& o, double duration_s, const std::vector<std::pair<Eigen::Vector3d, double>>& fixed) {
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

struct Tally {
  std::string planner;
  int episodes = 0, sphere_collision_episodes = 0, contact_episodes = 0, goals = 0;
  double tracking_sum = 0.0, cycle_sum = 0.0, worst_clearance = 1e9;
};

}  // namespace

int main(int argc, char** argv) {
  int episodes = 1000;
  std::uint64_t seed = 2026;
  std::string planners = "cfk,paper,none", json_path;
  bool quiet = false;
  int replay = -1;
  std::string csv_path, geometry_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--episodes" && i + 1 < argc) {
      episodes = std::atoi(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--planners" && i + 1 < argc) {
      planners = argv[++i];
    } else if (a == "--json" && i + 1 < argc) {
      json_path = argv[++i];
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a == "--replay" && i + 1 < argc) {
      replay = std::atoi(argv[++i]);
    } else if (a == "--csv" && i + 1 < argc) {
      csv_path = argv[++i];
    } else if (a == "--geometry" && i + 1 < argc) {
      geometry_path = argv[++i];
    } else {
      std::fprintf(stderr, "usage: cfk-suite [--episodes N] [--seed S] [--planners cfk,paper,none] [--json FILE] [--quiet]\n"
                           "       cfk-suite --replay K [--csv FILE] [--geometry FILE] [--planners PLANNER]\n");
      return 2;
    }
  }
  std::vector<Tally> tallies;
  std::stringstream list(planners);
  for (std::string p; std::getline(list, p, ',');) tallies.push_back(Tally{p});

  std::mt19937_64 rng(seed);
  if (replay >= 0) {
    sim::Scenario s;
    for (int e = 0; e <= replay; ++e) s = episode(rng, e);
    s.planner_name = tallies.front().planner;
    if (!sim::apply_planner(s.planner_name, s.parameters)) return 2;
    std::FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
    std::FILE* geometry = geometry_path.empty() ? nullptr : std::fopen(geometry_path.c_str(), "w");
    std::printf("%s\n", sim::run_episode(s, sim::EpisodeFiles{csv, geometry}).json().c_str());
    if (csv) std::fclose(csv);
    if (geometry) std::fclose(geometry);
    return 0;
  }
  for (int e = 0; e < episodes; ++e) {
    const sim::Scenario base = episode(rng, e);
    for (Tally& t : tallies) {
      sim::Scenario s = base;
      s.planner_name = t.planner;
      if (!sim::apply_planner(t.planner, s.parameters)) {
        std::fprintf(stderr, "cfk-suite: unknown planner '%s'\n", t.planner.c_str());
        return 2;
      }
      const sim::EpisodeSummary r = sim::run_episode(s);
      ++t.episodes;
      t.sphere_collision_episodes += r.collisions > 0;
      t.contact_episodes += r.exact_contact_cycles > 0;
      t.goals += r.goal_reached;
      t.tracking_sum += r.max_tracking_error_m;
      t.cycle_sum += r.cycle_mean_us;
      t.worst_clearance = std::min(t.worst_clearance, r.min_clearance_m);
      if (!quiet && r.exact_contact_cycles > 0 && t.planner == "cfk") {
        std::fprintf(stderr, "episode %d (%s): %d contact cycles, min clearance %.4f m\n", e, t.planner.c_str(),
                     r.exact_contact_cycles, r.min_clearance_m);
      }
    }
  }
  std::printf("Randomised suite: %d episodes (seed %llu), one Baxter, both arms reaching, 1-3 crossing spheres\n\n", episodes,
              static_cast<unsigned long long>(seed));
  std::printf("| planner | episodes | with sphere-model collision | with exact contact | goals reached | worst clearance m | mean max tracking error m | mean cycle us |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const Tally& t : tallies) {
    std::printf("| %s | %d | %d (%.1f %%) | %d (%.1f %%) | %d (%.1f %%) | %.4f | %.5f | %.0f |\n", t.planner.c_str(), t.episodes,
                t.sphere_collision_episodes, 100.0 * t.sphere_collision_episodes / t.episodes, t.contact_episodes,
                100.0 * t.contact_episodes / t.episodes, t.goals, 100.0 * t.goals / t.episodes, t.worst_clearance,
                t.tracking_sum / t.episodes, t.cycle_sum / t.episodes);
  }
  if (!json_path.empty()) {
    std::ofstream j(json_path);
    j << "{\"episodes\": " << episodes << ", \"seed\": " << seed << ", \"planners\": [";
    for (std::size_t i = 0; i < tallies.size(); ++i) {
      const Tally& t = tallies[i];
      j << (i ? ", " : "") << "{\"planner\": \"" << t.planner << "\", \"sphere_collision_episodes\": " << t.sphere_collision_episodes
        << ", \"contact_episodes\": " << t.contact_episodes << ", \"goals_reached\": " << t.goals
        << ", \"worst_clearance_m\": " << t.worst_clearance << ", \"mean_max_tracking_error_m\": " << t.tracking_sum / t.episodes
        << ", \"mean_cycle_us\": " << t.cycle_sum / t.episodes << "}";
    }
    j << "]}\n";
  }
  return 0;
}
