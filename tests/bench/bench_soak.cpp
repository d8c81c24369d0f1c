// cfk-bench-soak SCENARIO [--cycles N] [--first-cycle N] [--window N] [--json FILE]: a controller
// left on (issue 22). The scenario's cell runs in one process on the in-memory bus
// (tests/faults/virtual_cell: the firmware's ControllerNode and DriveNode, the task source and the
// tracker on the frames) for N cycles, its clock started at --first-cycle (default 5 x 10^6
// cycles before TIME's low word wraps at 2^32, so the run crosses it). A scenario for this is
// periodic (host_sim/scenarios/soak_circling.json: a sphere circling through both grippers for
// ever); every window of cycles (default 10^6) prints one row: resident memory, the window's
// closest approach of any arm's spheres to the true obstacles (0 contacts: never below 0), its
// largest per-period step, motion (reversals, travel), whether every arm is at its goal at the
// window's end, the controller's cycle time; then the wraps the run crossed. The first window is
// the short run the others are compared with. Exits 1 when anonymous memory (heap, stacks, static
// data; not the code paged in as paths first run) grew by more than 1 % after the first window, an arm's spheres
// touched an obstacle, the sources' clock disagreed with the cell's, or an arm was not at its goal at a window's end.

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
#include "linux/record/memory.hpp"
#include "linux/record/motion.hpp"

namespace {

using nlohmann::json;
using namespace cfk;

constexpr const char* kProgram = "cfk-bench-soak";
constexpr const char* kUsage =
    "usage: cfk-bench-soak SCENARIO [--cycles N] [--first-cycle N] [--window N] [--json FILE] [--help] [--version]\n";

struct Window {
  std::uint64_t end_cycle = 0;    ///< the cell's cycle at the window's end
  record::ResidentMemory memory;  ///< at the window's end
  double min_obstacle_gap_m = 0.0, step_ratio_max = 0.0;
  record::MotionSummary motion;
  bool at_goal = false;
  double posture_drift_rad = 0.0;  ///< largest joint difference from the posture the run began in
  double cycle_p99_us = 0.0, cycle_max_us = 0.0;
};

json window_json(const Window& w) {
  return {{"end_cycle", w.end_cycle},
          {"rss_kib", w.memory.total_kib},
          {"anonymous_kib", w.memory.anonymous_kib},
          {"min_obstacle_gap_m", w.min_obstacle_gap_m},
          {"step_ratio_max", w.step_ratio_max},
          {"reversals_per_joint_s", w.motion.reversals_per_joint_s},
          {"travel_rad", w.motion.travel_rad},
          {"at_goal", w.at_goal},
          {"posture_drift_rad", w.posture_drift_rad},
          {"cycle_p99_us", w.cycle_p99_us},
          {"cycle_max_us", w.cycle_max_us}};
}

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  std::string json_path;
  long cycles = 10'000'000, window = 1'000'000;
  long first = static_cast<long>((1ULL << 32U) - 5'000'000ULL);
  cli::Options o(argc, argv, 2, kProgram, kUsage);
  o.integer("--cycles", cycles).integer("--first-cycle", first).integer("--window", window).text("--json", json_path);
  if (const int rc = o.parse(); rc >= 0) return rc;
  if (cycles < 1 || window < 1 || first < 0)
    return cli::usage_error(kProgram, kUsage, "--cycles and --window must be 1 or more, --first-cycle 0 or more");
  sim::Scenario sc;
  try {
    sc = sim::load_scenario(argv[1]);
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "%s: error: %s\n", kProgram, e.what());
    return cli::kExitInputError;
  }
  test::VirtualCell cell(sc, true, static_cast<std::uint64_t>(first));
  cell.keep_history = false;
  if (!cell.start()) {
    std::fprintf(stderr, "%s: the drives never became ready\n", kProgram);
    return 1;
  }
  const double dt = sc.parameters.period_s;
  std::printf("%s: %s, %ld cycles (%.1f days at %.0f Hz) from cycle %ld, a row every %ld\n", kProgram, sc.name.c_str(),
              cycles, static_cast<double>(cycles) * dt / 86400.0, 1.0 / dt, first, window);
  std::printf("%14s %10s %10s %14s %10s %10s %10s %8s %10s %9s %9s\n", "cell cycle", "RSS KiB", "anon KiB",
              "min gap mm", "step max", "rev/j/s", "travel", "at goal", "drift rad", "p99 us", "max us");
  std::vector<Window> windows;
  std::vector<JointVector> q_start;
  for (int a = 0; a < cell.num_arms(); ++a) q_start.push_back(cell.q(a));
  long done = 0;
  while (done < cycles) {
    const long n = std::min(window, cycles - done);
    std::vector<record::MotionMeter> meters(static_cast<std::size_t>(cell.num_arms()), record::MotionMeter(dt));
    std::vector<JointVector> q_last(static_cast<std::size_t>(cell.num_arms()));
    for (int a = 0; a < cell.num_arms(); ++a) q_last[static_cast<std::size_t>(a)] = cell.q(a);
    cell.reset_extremes();
    for (long i = 0; i < n; ++i) {
      cell.run_cycle();
      const double t = static_cast<double>(done + i + 1) * dt;
      for (int a = 0; a < cell.num_arms(); ++a) {
        const auto ua = static_cast<std::size_t>(a);
        const JointVector& q = cell.q(a);
        meters[ua].add(t, q, (q - q_last[ua]) / dt, false);  // the ideal plant's period velocity
        q_last[ua] = q;
      }
    }
    done += n;
    Window w;
    w.end_cycle = cell.cell_cycle();
    w.memory = record::resident_memory();
    w.min_obstacle_gap_m = cell.min_obstacle_gap();
    w.step_ratio_max = cell.step_ratio_max();
    std::vector<record::MotionSummary> arms;
    for (const auto& m : meters) arms.push_back(m.summary());
    w.motion = record::MotionMeter::combine(arms);
    w.at_goal = true;
    for (int a = 0; a < cell.num_arms(); ++a) {
      w.at_goal = w.at_goal && cell.goal_reached(a);
      w.posture_drift_rad =
          std::max(w.posture_drift_rad, (cell.q(a) - q_start[static_cast<std::size_t>(a)]).cwiseAbs().maxCoeff());
    }
    const record::Histogram& h = cell.cycle_us(0);
    w.cycle_p99_us = h.quantile(0.99);
    w.cycle_max_us = h.max();
    std::printf("%14llu %10ld %10ld %14.1f %10.3f %10.3f %10.1f %8s %10.3f %9.0f %9.0f\n",
                static_cast<unsigned long long>(w.end_cycle), w.memory.total_kib, w.memory.anonymous_kib,
                1000 * w.min_obstacle_gap_m, w.step_ratio_max, w.motion.reversals_per_joint_s, w.motion.travel_rad,
                w.at_goal ? "yes" : "NO", w.posture_drift_rad, w.cycle_p99_us, w.cycle_max_us);
    std::fflush(stdout);
    windows.push_back(w);
  }
  // What the run crossed: every counter of the protocol that wraps.
  const std::uint64_t from = static_cast<std::uint64_t>(first), to = cell.cell_cycle();
  const json wraps{{"sync_counter", (to - 1) / proto::kSyncCounterMax - from / proto::kSyncCounterMax},
                   {"sequences_mod_256", (to - 1) / 256 - from / 256},
                   {"time_low_word", (to - 1) >> 32U != from >> 32U}};
  // Judged on the anonymous pages (record::ResidentMemory: the code paged in when a path first runs
  // is file-backed, and grows the total once whatever leaks); both are printed.
  const record::ResidentMemory ref = windows.front().memory, end = windows.back().memory;
  const double growth =
      static_cast<double>(end.anonymous_kib - ref.anonymous_kib) / static_cast<double>(ref.anonymous_kib);
  const double rss_growth = static_cast<double>(end.total_kib - ref.total_kib) / static_cast<double>(ref.total_kib);
  double min_gap = 1e9;
  bool goals = true;
  for (const Window& w : windows) {
    min_gap = std::min(min_gap, w.min_obstacle_gap_m);
    goals = goals && w.at_goal;
  }
  std::printf(
      "wraps: SYNC counter %s times, sequences %s times, TIME's low word %s; the sources' clock disagreed %llu "
      "times\n",
      wraps["sync_counter"].dump().c_str(), wraps["sequences_mod_256"].dump().c_str(),
      wraps["time_low_word"].get<bool>() ? "crossed 2^32" : "not crossed",
      static_cast<unsigned long long>(cell.clock_disagreements()));
  std::printf(
      "anonymous memory: %ld KiB after the first window, %ld KiB at the end (%+.2f %%; resident in all %ld -> %ld KiB, "
      "%+.2f %%); closest approach %.1f mm\n",
      ref.anonymous_kib, end.anonymous_kib, 100 * growth, ref.total_kib, end.total_kib, 100 * rss_growth,
      1000 * min_gap);
  const bool ok = ref.anonymous_kib > 0 && growth <= 0.01 && min_gap >= 0.0 && goals && cell.clock_disagreements() == 0;
  json out{{"scenario", sc.name},
           {"cycles", cycles},
           {"first_cycle", first},
           {"last_cycle", to - 1},
           {"window", window},
           {"windows", json::array()},
           {"wraps", wraps},
           {"clock_disagreements", cell.clock_disagreements()},
           {"anonymous_growth", growth},
           {"rss_growth", rss_growth},
           {"min_obstacle_gap_m", min_gap},
           {"goals_at_every_window", goals},
           {"ok", ok}};
  for (const Window& w : windows) out["windows"].push_back(window_json(w));
  if (!json_path.empty()) std::ofstream(json_path) << out.dump(2) << "\n";
  if (!ok) std::fprintf(stderr, "%s: FAILED (memory, contact, clock or goals above)\n", kProgram);
  return ok ? 0 : 1;
}
