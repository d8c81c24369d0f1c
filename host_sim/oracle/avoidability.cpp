#include "oracle/avoidability.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <tuple>

#include "oracle/collocation.hpp"
#include "oracle/sphere_world.hpp"

namespace cfk::sim {
namespace {

using oracle::ArmState;
using oracle::Entry;
using oracle::PairKind;
using oracle::SphereWorld;

/// A pair nearer than this (m) in the guess is listed as a constraint from the start ...
constexpr double kNear_m = 0.05;
/// ... and after a solve, one the solution brought nearer than this (the margin included).
constexpr double kCameNear_m = 0.015;
/// A solve that ends with its listed pairs this far inside (m) will not be helped by more pairs.
constexpr double kHopeless_m = -0.03;
/// Held after the window, the arms are checked against the obstacles every this many cycles.
constexpr int kHoldEvery = 2;
/// Tolerance of the limit check (relative): IPOPT's constraint tolerance, and rounding.
constexpr double kLimitTolerance = 1e-6;

/// The joints of every arm at sample time t of a [w][arm] trajectory, interpolated.
std::vector<JointVector> interpolate(const JointTrajectory& q, int w, double s) {
  std::vector<JointVector> out = q[static_cast<std::size_t>(w)];
  if (s > 0.0) {
    for (std::size_t a = 0; a < out.size(); ++a) out[a] += s * (q[static_cast<std::size_t>(w) + 1][a] - out[a]);
  }
  return out;
}

double min_obstacle_gap(const SphereWorld& world, const std::vector<ArmState>& states, double t_s) {
  double best = 1e9;
  for (const oracle::Pair& p : world.pairs()) {
    if (p.kind == PairKind::kObstacle) best = std::min(best, world.gap(p, states, t_s));
  }
  return best;
}

/// The verified clearance of a whole-episode trajectory from cycle `from` on: every pair at
/// `substeps` points a period with the joints interpolated, and once the arms are at rest for
/// good, the obstacles alone at the same resolution.
double verified_clearance(const SphereWorld& world, const JointTrajectory& q, int from, int substeps) {
  const double dt = world.period_s();
  const int last = static_cast<int>(q.size()) - 1;
  // Where the arms stop moving for good: beyond it only the obstacles move.
  int rest = last;
  while (rest > from && q[static_cast<std::size_t>(rest)] == q[static_cast<std::size_t>(rest) - 1]) --rest;
  double best = 1e9;
  for (int k = from; k < rest; ++k) {
    for (int s = 0; s < substeps; ++s) {
      const double u = static_cast<double>(s) / substeps;
      best = std::min(best, world.min_gap(interpolate(q, k, u), (k + u) * dt));
    }
  }
  std::vector<ArmState> states(static_cast<std::size_t>(world.num_arms()));
  for (int a = 0; a < world.num_arms(); ++a)
    world.arm_state(a, q[static_cast<std::size_t>(rest)][static_cast<std::size_t>(a)],
                    states[static_cast<std::size_t>(a)]);
  best = std::min(best, world.min_gap(q[static_cast<std::size_t>(rest)], rest * dt));
  for (int k = rest; k < last; ++k) {
    for (int s = 0; s < substeps; ++s)
      best = std::min(best, min_obstacle_gap(world, states, (k + static_cast<double>(s) / substeps) * dt));
  }
  return std::min(best, min_obstacle_gap(world, states, last * dt));
}

double limit_ratio_of(const SphereWorld& world, const JointTrajectory& q, double a_max, int from) {
  const double h = world.period_s();
  double worst = 0.0;
  for (std::size_t k = static_cast<std::size_t>(std::max(from, 0)); k < q.size(); ++k) {
    for (int a = 0; a < world.num_arms(); ++a) {
      const ArmModel& m = world.arm_model(a);
      const auto ua = static_cast<std::size_t>(a);
      for (int j = 0; j < kNumJoints; ++j) {
        const double x = q[k][ua](j);
        if (x < m.lower_rad(j) - 1e-9 || x > m.upper_rad(j) + 1e-9) return std::numeric_limits<double>::infinity();
        if (k >= 1) worst = std::max(worst, std::abs(x - q[k - 1][ua](j)) / (m.velocity_limit_radps(j) * h));
        if (k >= 2) worst = std::max(worst, std::abs(x - 2.0 * q[k - 1][ua](j) + q[k - 2][ua](j)) / (a_max * h * h));
      }
    }
  }
  return worst;
}

/// A guess from the window's first two samples: each joint's velocity changes toward
/// target(w, arm, joint) (a velocity, rad per period) by at most a_max h^2 per sample, brakes before
/// its position limits, and comes to rest by the window's end.
template <typename Target>
JointTrajectory profile(const SphereWorld& world, const JointTrajectory& start, int samples, double a_max,
                        Target target) {
  const double step = a_max * world.period_s() * world.period_s();
  JointTrajectory q(static_cast<std::size_t>(samples), start[0]);
  q[1] = start[1];
  for (int w = 2; w < samples; ++w) {
    for (int a = 0; a < world.num_arms(); ++a) {
      const ArmModel& m = world.arm_model(a);
      const auto ua = static_cast<std::size_t>(a);
      const JointVector& now = q[static_cast<std::size_t>(w) - 1][ua];
      const JointVector v = now - q[static_cast<std::size_t>(w) - 2][ua];
      JointVector next = now;
      for (int j = 0; j < kNumJoints; ++j) {
        double want = target(w, a, j);
        const double left = samples - 1 - w;  // samples until the end, where it must be at rest
        if (std::abs(v(j)) >= step * left) want = 0.0;
        // Brake before a position limit: the distance braking takes at the acceleration limit.
        const double brake = v(j) * v(j) / (2.0 * step) + std::abs(v(j));
        if ((v(j) > 0.0 && m.upper_rad(j) - now(j) <= brake) || (v(j) < 0.0 && now(j) - m.lower_rad(j) <= brake))
          want = 0.0;
        const double nv = v(j) + std::clamp(want - v(j), -step, step);
        next(j) = std::clamp(now(j) + nv, m.lower_rad(j), m.upper_rad(j));
      }
      q[static_cast<std::size_t>(w)][ua] = next;
    }
  }
  q[static_cast<std::size_t>(samples) - 1] = q[static_cast<std::size_t>(samples) - 2];
  return q;
}

struct Guess {
  std::string name;
  JointTrajectory q;
};

/// The clearance constraints of a window for trajectory q: every pair nearer than kNear_m at a free
/// sample, and the obstacles near the arms where they hold after the window. `have` keeps what is
/// listed already.
void add_entries(const SphereWorld& world, const JointTrajectory& q, double t0_s, int end_cycle, int last_cycle,
                 double near_m, std::set<std::tuple<int, int, int>>& have, std::vector<Entry>& entries) {
  const double h = world.period_s();
  const int samples = static_cast<int>(q.size());
  std::vector<ArmState> states(static_cast<std::size_t>(world.num_arms()));
  auto consider = [&](int w, int cycle, double t_s, bool obstacles_only) {
    for (std::size_t i = 0; i < world.pairs().size(); ++i) {
      const oracle::Pair& p = world.pairs()[i];
      if (obstacles_only && p.kind != PairKind::kObstacle) continue;
      if (world.gap(p, states, t_s) >= near_m) continue;
      if (have.insert({w, cycle, static_cast<int>(i)}).second) entries.push_back({w, t_s, static_cast<int>(i)});
    }
  };
  for (int w = 2; w < samples; ++w) {
    for (int a = 0; a < world.num_arms(); ++a)
      world.arm_state(a, q[static_cast<std::size_t>(w)][static_cast<std::size_t>(a)],
                      states[static_cast<std::size_t>(a)]);
    consider(w, w, t0_s + w * h, false);
  }
  // After the window: the arms hold at the last sample while the obstacles go on.
  for (int cycle = end_cycle + kHoldEvery; cycle <= last_cycle; cycle += kHoldEvery) {
    consider(samples - 1, samples - 1 + (cycle - end_cycle), cycle * h, true);
  }
}

}  // namespace

const char* to_string(Avoidability a) {
  switch (a) {
    case Avoidability::kNoContact:
      return "no_contact";
    case Avoidability::kAvoidable:
      return "avoidable";
    case Avoidability::kNotFound:
      return "not_found";
  }
  return "?";
}

nlohmann::json OracleResult::to_json() const {
  return nlohmann::json{{"verdict", to_string(verdict)},
                        {"run_clearance_m", run_clearance_m},
                        {"first_contact_s", first_contact_s},
                        {"last_contact_s", last_contact_s},
                        {"best_clearance_m", best_clearance_m},
                        {"window_s", {window_start_s, window_end_s}},
                        {"found_from", found_from},
                        {"solves", solves},
                        {"iterations", iterations},
                        {"seconds", seconds}};
}

double limit_ratio(const Scenario& scenario, const JointTrajectory& q, double acceleration_limit_radps2,
                   int from_cycle) {
  const SphereWorld world(scenario);
  return limit_ratio_of(world, q, acceleration_limit_radps2, from_cycle);
}

double trajectory_clearance(const Scenario& scenario, const JointTrajectory& q, int from_cycle, int substeps) {
  const SphereWorld world(scenario);
  return verified_clearance(world, q, from_cycle, substeps);
}

OracleResult decide_avoidability(const Scenario& scenario, const JointTrajectory& run, const OracleOptions& options) {
  const auto started = std::chrono::steady_clock::now();
  const SphereWorld world(scenario);
  const double h = world.period_s();
  const double a_max = options.acceleration_limit_radps2 > 0.0 ? options.acceleration_limit_radps2
                                                               : scenario.parameters.acceleration_limit_radps2;
  const int last = static_cast<int>(run.size()) - 1;
  OracleResult result;
  result.trajectory = run;

  // Where the run was in contact, and which arms.
  int first = -1, end = -1;
  result.run_clearance_m = 1e9;
  std::vector<bool> struck(static_cast<std::size_t>(world.num_arms()), false);
  std::vector<ArmState> states(static_cast<std::size_t>(world.num_arms()));
  for (int k = 0; k <= last; ++k) {
    const double g = world.min_gap(run[static_cast<std::size_t>(k)], k * h);
    result.run_clearance_m = std::min(result.run_clearance_m, g);
    if (g < 0.0) {
      if (first < 0) first = k;
      end = k;
      // Every arm in contact (not only the worst pair's): each gets its escape starts.
      for (int a = 0; a < world.num_arms(); ++a)
        world.arm_state(a, run[static_cast<std::size_t>(k)][static_cast<std::size_t>(a)],
                        states[static_cast<std::size_t>(a)]);
      for (const oracle::Pair& p : world.pairs()) {
        if (world.gap(p, states, k * h) >= 0.0) continue;
        struck[static_cast<std::size_t>(p.arm)] = true;
        if (p.kind == PairKind::kArm) struck[static_cast<std::size_t>(p.other)] = true;
      }
    }
  }
  result.best_clearance_m = result.run_clearance_m;
  if (first < 0) {
    result.verdict = Avoidability::kNoContact;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return result;
  }
  result.verdict = Avoidability::kNotFound;
  result.first_contact_s = first * h;
  result.last_contact_s = end * h;
  result.best_clearance_m = -1e9;
  if (first == 0) {
    // In contact where the episode starts: no motion can help.
    result.best_clearance_m = world.min_gap(run[0], 0.0);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return result;
  }

  int tried_start = -1;
  for (const double lead : options.lead_s) {
    const int start = std::max(1, first - static_cast<int>(std::lround(lead / h)));
    if (tried_start >= 0 && tried_start - start < static_cast<int>(std::lround(0.5 / h))) continue;  // the same window
    tried_start = start;
    const int stop = std::min(last, end + static_cast<int>(std::lround(options.tail_s / h)));
    const int samples = stop - start + 2;  // w = 0 is cycle start - 1
    oracle::Window window;
    window.samples = samples;
    window.h_s = h;
    window.t0_s = (start - 1) * h;
    window.acceleration_radps2 = a_max;
    window.margin_m = options.margin_m;
    window.cap_m = options.cap_m;
    window.max_iterations = options.max_iterations;

    // The starts: the run, braking, escapes of each struck arm's shoulder and elbow.
    const JointTrajectory opening(run.begin() + (start - 1), run.begin() + (start + 1));
    std::vector<Guess> guesses;
    {
      JointTrajectory q(run.begin() + (start - 1), run.begin() + (stop + 1));
      q.back() = q[q.size() - 2];  // at rest when the window closes
      guesses.push_back({"run", q});
    }
    guesses.push_back({"brake", profile(world, opening, samples, a_max, [](int, int, int) { return 0.0; })});
    const int escape_joints[] = {0, 1, 3};
    const char* joint_names[] = {"joint 1", "joint 2", "joint 3", "joint 4"};
    for (int a = 0; a < world.num_arms(); ++a) {
      if (!struck[static_cast<std::size_t>(a)]) continue;
      for (const int j : escape_joints) {
        for (const double sign : {1.0, -1.0}) {
          const double v = sign * world.arm_model(a).velocity_limit_radps(j) * h;
          guesses.push_back({"arm " + std::to_string(a) + " " + joint_names[j] + (sign > 0 ? " +" : " -"),
                             profile(world, opening, samples, a_max,
                                     [=](int, int arm, int joint) { return arm == a && joint == j ? v : 0.0; })});
        }
      }
    }

    for (Guess& guess : guesses) {
      std::set<std::tuple<int, int, int>> have;
      std::vector<Entry> entries;
      add_entries(world, guess.q, window.t0_s, stop, last, kNear_m, have, entries);
      for (int round = 0; round < options.rounds; ++round) {
        const auto solve_started = std::chrono::steady_clock::now();
        const oracle::SolveReport report = oracle::solve_window(world, window, entries, guess.q);
        const double solve_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_started).count();
        ++result.solves;
        result.iterations += report.iterations;
        // The whole episode: the run before the window, the solution, held after it.
        JointTrajectory whole(run.begin(), run.begin() + (start - 1));
        whole.insert(whole.end(), guess.q.begin(), guess.q.end());
        while (static_cast<int>(whole.size()) <= last) whole.push_back(guess.q.back());
        const double limits = limit_ratio_of(world, whole, a_max, start - 1);
        const double clearance = limits <= 1.0 + kLimitTolerance
                                     ? verified_clearance(world, whole, start, options.substeps)
                                     : -std::numeric_limits<double>::infinity();
        if (options.verbose) {
          std::fprintf(
              stderr,
              "oracle: window %.2f-%.2f s (%d samples), start '%s', round %d: %zu pairs, %d iterations (status "
              "%d), d %.4f m, verified clearance %.4f m, limits %.6f, %.2f s\n",
              start * h, stop * h, samples, guess.name.c_str(), round, entries.size(), report.iterations, report.status,
              report.d_m, clearance, limits, solve_s);
        }
        if (clearance > result.best_clearance_m) {
          result.best_clearance_m = clearance;
          result.found_from = guess.name;
          result.trajectory = whole;
          result.window_start_s = start * h;
          result.window_end_s = stop * h;
        }
        if (clearance >= 0.0) {
          result.verdict = Avoidability::kAvoidable;
          result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
          return result;
        }
        if (report.d_m < kHopeless_m) break;
        const std::size_t before = entries.size();
        add_entries(world, guess.q, window.t0_s, stop, last, kCameNear_m + options.margin_m, have, entries);
        if (entries.size() == before) break;  // nothing new to hold: this start is done
      }
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace cfk::sim
