// cfk-bench-ik: TRAC-IK's IK benchmark protocol, for cfk's racing solver (each mode) and, in the
// same program and run, for KDL's ChainIkSolverPos_NR_JL looped until a 5 ms timeout exactly as
// TRAC-IK's ik_tests.cpp does. Prints a table and writes JSON.
//
//   cfk-bench-ik [--samples N] [--paths N] [--robot TYPE] [--json FILE]
//
// Every arm of every robot type (--robot: one type's). Random protocol: per arm, N configurations
// drawn uniformly within the joint limits from a fixed seed; FK gives the target; IK is seeded at
// the joint-limit midpoint; tolerance 1e-5.
// Tracking: smooth random joint-space paths (sums of sinusoids within the limits) sampled at
// 100 Hz; FK gives the end-effector path; each IK is seeded with the previous solution.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

#include "ik/ik.hpp"
#include "ik/pose_error.hpp"
#include "linux/cli.hpp"
#include "math/random.hpp"
#include "support/fixtures.hpp"
#include "support/kdl_oracle.hpp"

namespace {

using namespace cfk;
using Clock = std::chrono::steady_clock;

constexpr double kTolerance = 1e-5;
constexpr double kKdlTimeout_s = 0.005;
constexpr double kTrackingRate_hz = 100.0;
constexpr double kTrackingDuration_s = 10.0;

struct Sample {
  JointVector q_true;
  Pose target;
};

struct Outcome {
  bool solved;
  double time_ms;
  int iterations;
};

struct Stats {
  std::string arm, solver, protocol;
  int samples = 0, solved = 0;
  double mean_ms = 0, median_ms = 0, p99_ms = 0, max_ms = 0, mean_iterations = 0;
  int max_iterations = 0;
};

Stats summarise(const std::string& arm, const std::string& solver, const std::string& protocol,
                std::vector<Outcome>& out) {
  Stats s{arm, solver, protocol};
  s.samples = static_cast<int>(out.size());
  std::vector<double> times;
  double iterations = 0;
  for (const auto& o : out) {
    s.solved += o.solved;
    times.push_back(o.time_ms);
    s.mean_ms += o.time_ms;
    iterations += o.iterations;
    s.max_iterations = std::max(s.max_iterations, o.iterations);
  }
  std::sort(times.begin(), times.end());
  s.mean_ms /= s.samples;
  s.mean_iterations = iterations / s.samples;
  s.median_ms = times[times.size() / 2];
  s.p99_ms = times[static_cast<std::size_t>(0.99 * static_cast<double>(times.size() - 1))];
  s.max_ms = times.back();
  return s;
}

ik::Target to_target(const Pose& pose) { return ik::Target{pose.p, Eigen::Quaterniond(pose.R).normalized()}; }

/// Checks a claimed solution independently: within limits and within tolerance.
bool verify(const ArmModel& model, const Pose& target, const JointVector& q) {
  ArmData data;
  forward_kinematics(model, data, q);
  return within_limits(model, q) && pose_error_max_component(target, pose_error(target, data.tool)) < kTolerance;
}

int g_budget = kMaxIkIterations;

Outcome run_cfk(const ArmModel& model, const Pose& target, const JointVector& seed, ik::Mode mode,
                std::uint64_t random_seed, JointVector* solution) {
  ik::Options options;
  options.max_iterations = g_budget;
  options.mode = mode;
  options.tolerance = kTolerance;
  options.random_seed = random_seed;
  const auto t0 = Clock::now();
  const ik::Result r = ik::solve(model, to_target(target), seed, options);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  const bool solved = r.status == ik::Status::kSolved;
  if (solved && !verify(model, target, r.q)) {
    std::fprintf(stderr, "cfk returned kSolved for a solution that fails verification\n");
    std::exit(2);
  }
  if (solution) *solution = r.q;
  return {solved, ms, r.iterations};
}

/// TRAC-IK's ik_tests.cpp: NR_JL with one iteration per call, called again from its own result
/// until it succeeds or 5 ms have passed.
Outcome run_kdl(KDL::ChainIkSolverPos_NR_JL& solver, const Pose& target, const JointVector& seed,
                JointVector* solution) {
  KDL::Rotation R;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R(i, j) = target.R(i, j);
  }
  const KDL::Frame goal(R, KDL::Vector(target.p.x(), target.p.y(), target.p.z()));
  KDL::JntArray q(kNumJoints), result(kNumJoints);
  for (int i = 0; i < kNumJoints; ++i) result(static_cast<unsigned>(i)) = seed(i);
  int rc = -1;
  int calls = 0;
  const auto t0 = Clock::now();
  double elapsed = 0.0;
  do {
    q = result;
    rc = solver.CartToJnt(q, goal, result);
    ++calls;
    elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  } while (rc < 0 && elapsed < kKdlTimeout_s);
  if (solution) {
    for (int i = 0; i < kNumJoints; ++i) (*solution)(i) = result(static_cast<unsigned>(i));
  }
  return {rc >= 0, elapsed * 1e3, calls};
}

std::vector<Sample> random_samples(const ArmModel& model, int n, std::uint64_t seed) {
  Random rng(seed);
  std::vector<Sample> out;
  for (int i = 0; i < n; ++i) {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j) q(j) = rng.uniform(model.lower_rad(j), model.upper_rad(j));
    ArmData data;
    forward_kinematics(model, data, q);
    out.push_back({q, data.tool});
  }
  return out;
}

/// One smooth path: each joint mid + sum of two sinusoids (0.05-0.3 Hz), within its limits.
std::vector<Sample> tracking_path(const ArmModel& model, Random& rng) {
  JointVector mid = joint_midpoint(model), amp1, amp2, f1, f2, ph1, ph2;
  for (int j = 0; j < kNumJoints; ++j) {
    const double half = 0.5 * (model.upper_rad(j) - model.lower_rad(j));
    amp1(j) = rng.uniform(0.1, 0.5) * half;
    amp2(j) = rng.uniform(0.0, 0.3) * half;
    f1(j) = rng.uniform(0.05, 0.3);
    f2(j) = rng.uniform(0.05, 0.3);
    ph1(j) = rng.uniform(0.0, 6.283185307179586);
    ph2(j) = rng.uniform(0.0, 6.283185307179586);
  }
  std::vector<Sample> out;
  const int steps = static_cast<int>(kTrackingDuration_s * kTrackingRate_hz);
  for (int k = 0; k <= steps; ++k) {
    const double t = k / kTrackingRate_hz;
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j) {
      q(j) = mid(j) + amp1(j) * std::sin(6.283185307179586 * f1(j) * t + ph1(j)) +
             amp2(j) * std::sin(6.283185307179586 * f2(j) * t + ph2(j));
    }
    ArmData data;
    forward_kinematics(model, data, q);
    out.push_back({q, data.tool});
  }
  return out;
}

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

}  // namespace

constexpr const char* kBenchIkUsage =
    "usage: cfk-bench-ik [--samples N] [--paths N] [--budget ITERATIONS] [--speed-only] [--robot TYPE] [--json FILE] "
    "[--help] [--version]\n";

int main(int argc, char** argv) {
  if (const int rc = cfk::cli::standard_options(argc, argv, "cfk-bench-ik", kBenchIkUsage); rc >= 0) return rc;
  long samples = 10000, paths = 20, budget = g_budget;
  std::string json_path, robot_filter;
  bool speed_only = false;
  cfk::cli::Options options(argc, argv, 1, "cfk-bench-ik", kBenchIkUsage);
  options.integer("--samples", samples).integer("--paths", paths).integer("--budget", budget);
  options.flag("--speed-only", speed_only).text("--json", json_path).text("--robot", robot_filter);
  if (const int rc = options.parse(); rc >= 0) return rc;
  if (samples < 1 || samples > 10'000'000 || paths < 1 || paths > 100'000 || budget < 2 || budget > kMaxIkIterations) {
    return cfk::cli::usage_error("cfk-bench-ik", kBenchIkUsage,
                                 "--samples 1..1e7, --paths 1..1e5, --budget 2.." + std::to_string(kMaxIkIterations));
  }
  g_budget = static_cast<int>(budget);
  const struct {
    const char* name;
    ik::Mode mode;
  } modes[] = {{"cfk Speed", ik::Mode::kSpeed},
               {"cfk Distance", ik::Mode::kDistance},
               {"cfk Manip1", ik::Mode::kManipulability}};

  // Every arm of every robot type; the seeds of Baxter's arms are as they were before the other types.
  struct TypeArm {
    RobotType type;
    int arm;
  };
  std::vector<TypeArm> arms;
  for (int t = 0; t < kNumRobotTypes; ++t) {
    if (!robot_filter.empty() && robot_filter != to_string(robot_type_at(t))) continue;
    for (int a = 0; a < robot_model(robot_type_at(t)).robot->num_arms; ++a) arms.push_back({robot_type_at(t), a});
  }
  if (arms.empty())
    return cfk::cli::usage_error("cfk-bench-ik", kBenchIkUsage, "--robot: no type '" + robot_filter + "'");
  std::vector<Stats> table;
  for (const TypeArm& ta : arms) {
    const ArmTable& arm_table = robot_model(ta.type).robot->arms[static_cast<unsigned>(ta.arm)];
    const ArmModel model = test::arm_model(ta.type, ta.arm);
    const std::string arm_name = std::string(to_string(ta.type)) + " " + arm_table.name;
    const unsigned seed_offset = static_cast<unsigned>(ta.arm) + 100U * static_cast<unsigned>(ta.type);
    KDL::Chain chain;
    if (!test::kdl_chain_from_urdf(test::urdf_path(ta.type), arm_table.base_link, arm_table.tip_link, chain)) return 1;
    KDL::JntArray lo(kNumJoints), hi(kNumJoints);
    for (int j = 0; j < kNumJoints; ++j) {
      lo(static_cast<unsigned>(j)) = model.lower_rad(j);
      hi(static_cast<unsigned>(j)) = model.upper_rad(j);
    }
    KDL::ChainFkSolverPos_recursive kdl_fk(chain);
    KDL::ChainIkSolverVel_pinv kdl_vel(chain);
    KDL::ChainIkSolverPos_NR_JL kdl(chain, lo, hi, kdl_fk, kdl_vel, 1, kTolerance);

    const std::vector<Sample> set = random_samples(model, samples, 0xC0FFEE + seed_offset);
    const JointVector mid = joint_midpoint(model);
    for (const auto& m : modes) {
      if (speed_only && m.mode != ik::Mode::kSpeed) continue;
      std::vector<Outcome> out;
      for (std::size_t i = 0; i < set.size(); ++i)
        out.push_back(run_cfk(model, set[i].target, mid, m.mode, i + 1, nullptr));
      table.push_back(summarise(arm_name, m.name, "random", out));
    }
    if (!speed_only) {
      std::vector<Outcome> out;
      for (const auto& s : set) out.push_back(run_kdl(kdl, s.target, mid, nullptr));
      table.push_back(summarise(arm_name, "KDL NR_JL", "random", out));
    }

    Random path_rng(0xBEEF + seed_offset);
    std::vector<Outcome> cfk_track, kdl_track;
    for (int p = 0; p < paths; ++p) {
      const std::vector<Sample> path = tracking_path(model, path_rng);
      JointVector q_cfk = path.front().q_true, q_kdl = path.front().q_true;
      for (std::size_t k = 1; k < path.size(); ++k) {
        JointVector next;
        cfk_track.push_back(run_cfk(model, path[k].target, q_cfk, ik::Mode::kSpeed, k, &next));
        if (cfk_track.back().solved) q_cfk = next;
        if (speed_only) continue;
        kdl_track.push_back(run_kdl(kdl, path[k].target, q_kdl, &next));
        if (kdl_track.back().solved) q_kdl = next;
      }
    }
    table.push_back(summarise(arm_name, "cfk Speed", "tracking", cfk_track));
    if (!speed_only) table.push_back(summarise(arm_name, "KDL NR_JL", "tracking", kdl_track));
  }

  std::printf(
      "IK benchmark (TRAC-IK protocol: seed = joint-limit midpoint, tolerance 1e-5; "
      "tracking: previous solution at 100 Hz)\nCPU: %s, one core\n\n",
      cpu_model().c_str());
  std::printf(
      "| arm | protocol | solver | samples | solved | mean ms | median ms | p99 ms | max ms | mean iters | max iters "
      "|\n");
  std::printf("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& s : table) {
    std::printf("| %s | %s | %s | %d | %.2f %% | %.4f | %.4f | %.4f | %.3f | %.1f | %d |\n", s.arm.c_str(),
                s.protocol.c_str(), s.solver.c_str(), s.samples, 100.0 * s.solved / s.samples, s.mean_ms, s.median_ms,
                s.p99_ms, s.max_ms, s.mean_iterations, s.max_iterations);
  }
  std::printf(
      "\nTimes are wall-clock per solve (failures included in the mean); KDL's iterations are "
      "NR_JL calls of one iteration each.\n");
  if (!json_path.empty()) {
    std::ofstream j(json_path);
    j << "{\n  \"cpu\": \"" << cpu_model() << "\",\n  \"tolerance\": " << kTolerance
      << ",\n  \"kdl_timeout_s\": " << kKdlTimeout_s << ",\n  \"rows\": [\n";
    for (std::size_t i = 0; i < table.size(); ++i) {
      const auto& s = table[i];
      j << "    {\"arm\": \"" << s.arm << "\", \"protocol\": \"" << s.protocol << "\", \"solver\": \"" << s.solver
        << "\", \"samples\": " << s.samples << ", \"solved\": " << s.solved
        << ", \"solve_rate\": " << static_cast<double>(s.solved) / s.samples << ", \"mean_ms\": " << s.mean_ms
        << ", \"median_ms\": " << s.median_ms << ", \"p99_ms\": " << s.p99_ms << ", \"max_ms\": " << s.max_ms
        << ", \"mean_iterations\": " << s.mean_iterations << ", \"max_iterations\": " << s.max_iterations << "}"
        << (i + 1 < table.size() ? "," : "") << "\n";
    }
    j << "  ]\n}\n";
    std::printf("JSON written to %s\n", json_path.c_str());
  }
  return 0;
}
