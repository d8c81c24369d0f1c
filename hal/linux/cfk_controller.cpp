// cfk-controller: the Linux controller. Reads a scenario for the tasks, obstacles and planner
// parameters, runs cfk::control::Controller at the scenario's rate, commands the arms over
// SocketCAN (DESIGN §4) and reads their states; writes a JSON summary of the run (cycle times,
// period jitter, overruns, frames sent and rejected).
//
//   cfk-controller SCENARIO [--iface vcan0] [--mode lockstep|realtime] [--rate HZ] [--duration S]
//                  [--planner cfk|paper|none] [--summary FILE] [--csv FILE] [--geometry FILE]
//                  [--start-timeout S] [--die-at-cycle N] [--robot K]
//
// --csv and --geometry write what tools/plot reads (the same files as cfk-run's; the clearance
// column stays empty: the exact clearance is the simulator's to know).
//
// lockstep: after each SYNC, wait for every arm's next state (the simulator runs one period per
//   SYNC), so a run is deterministic and as fast as the machine allows.
// --robot K (a cell of several controllers on one bus, DESIGN §4): plan and command robot K of the
//   scenario only, broadcast its spheres every cycle (0x280+K) and take the other robots' from
//   their broadcasts (node::ControllerNode). The controller of robot 0 produces SYNC; in lockstep
//   it sends it only once every live peer's broadcast of the cycle is on the bus (a peer that has
//   not broadcast for kPeerWaitS = 3 s of wall time is no longer waited for, until it is heard
//   again; 3 s rides out a stalled guest under User-Mode Linux), so every
//   controller's commands precede the SYNC and a cell run is as deterministic as a single one.
// --die-at-cycle N (fault injection for the HIL tests): SIGKILL itself right after commanding
//   cycle N, mid-motion, with no NMT stop and no summary; the drives must hold on their own.
// realtime: wake at absolute deadlines (clock_nanosleep, CLOCK_MONOTONIC), use the states that
//   arrived, command, SYNC; overruns and period jitter are recorded.

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "control/controller.hpp"
#include "control/input_checks.hpp"
#include "kinematics/kinematics.hpp"
#include "linux/cli.hpp"
#include "linux/record/cycle_log.hpp"
#include "linux/record/json_summary.hpp"
#include "linux/record/motion.hpp"
#include "linux/socketcan.hpp"
#include "node/controller_node.hpp"
#include "scenario/scenario.hpp"

namespace {

using namespace cfk;
using nlohmann::json;

constexpr const char* kProgram = "cfk-controller";
constexpr const char* kUsage =
    "usage: cfk-controller SCENARIO [--iface vcan0] [--mode lockstep|realtime] [--rate HZ] [--duration S]\n"
    "                      [--planner cfk|paper|none] [--summary FILE] [--csv FILE] [--geometry FILE]\n"
    "                      [--start-timeout S] [--die-at-cycle N] [--robot K] [--help] [--version]\n";

std::uint64_t clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}
std::uint64_t now_ns() { return clock_ns(CLOCK_MONOTONIC); }

/// Lockstep cell: how long a peer's broadcast is waited for before the cycle goes on without it.
constexpr double kPeerWaitS = 3.0;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  std::string scenario_path = argv[1], iface = "vcan0", mode = "lockstep", planner, summary_path, csv_path,
              geometry_path;
  double rate = 0.0, duration = -1.0, start_timeout = 10.0;
  long die_at_cycle = -1, robot_option = -1;
  cli::Options options(argc, argv, 2, kProgram, kUsage);
  options.text("--iface", iface).text("--mode", mode).number("--rate", rate).number("--duration", duration);
  options.text("--planner", planner).text("--summary", summary_path).text("--csv", csv_path);
  options.text("--geometry", geometry_path).number("--start-timeout", start_timeout);
  options.integer("--die-at-cycle", die_at_cycle).integer("--robot", robot_option);
  if (const int rc = options.parse(); rc >= 0) return rc;
  const int robot = static_cast<int>(robot_option);
  if (mode != "lockstep" && mode != "realtime")
    return cli::usage_error(kProgram, kUsage, "--mode must be lockstep or realtime");

  sim::Scenario sc;
  try {
    sc = sim::load_scenario(scenario_path);
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-controller: error: %s\n", e.what());
    return 1;
  }
  if (!planner.empty()) {
    sc.planner_name = planner;
    if (!sim::apply_planner(planner, sc.parameters)) {
      std::fprintf(stderr, "cfk-controller: error: --planner must be cfk, paper or none\n");
      return 1;
    }
  }
  if (rate > 0.0) sc.parameters.period_s = 1.0 / rate;
  if (duration <= 0.0) duration = sc.duration_s;
  const double dt = sc.parameters.period_s;
  const auto period_ns = static_cast<std::uint64_t>(std::llround(dt * 1e9));

  // Lockstep waits for every state, so a state is never stale there; realtime allows two periods.
  const bool lockstep = mode == "lockstep";
  node::NodeConfig config;
  config.robot = robot;
  config.lockstep = lockstep;
  config.state_fresh_ns =
      lockstep ? std::numeric_limits<std::uint64_t>::max() / 2 : std::max<std::uint64_t>(2 * period_ns, 50000000ULL);
  auto controller_node = std::make_unique<node::ControllerNode>();
  node::ControllerNode& cn = *controller_node;
  if (robot < -1 || robot >= static_cast<int>(sc.robots.size())) {
    std::fprintf(stderr, "cfk-controller: error: --robot %d: the scenario has robots 0..%zu\n", robot,
                 sc.robots.size() - 1);
    return 1;
  }
  if (cn.configure(sim::controller_setup(sc), config) != control::SetupStatus::kOk) {
    std::fprintf(stderr, "cfk-controller: error: %s: the controller refused the scenario's robots or parameters\n",
                 sc.name.c_str());
    return 1;
  }
  const control::Controller& controller = cn.controller();
  const int arms = controller.num_arms();
  const bool sync_producer = robot <= 0;

  std::vector<hal::IdFilter> filters;
  for (int a = 0; a < arms; ++a) {
    if (!cn.commands_arm(a)) continue;
    const auto n = static_cast<std::uint32_t>(proto::node_of_arm(a));
    filters.push_back({proto::kStateBase + n, 0x7FF});
    filters.push_back({proto::kEmcyBase + n, 0x7FF});
    filters.push_back({proto::kHeartbeatBase + n, 0x7FF});
  }
  if (!sync_producer) filters.push_back({proto::kSyncId, 0x7FF});  // lockstep: this cycle's SYNC, then the states
  for (int i = 0; i < cn.num_peers(); ++i) {
    filters.push_back({proto::kSphereBase + static_cast<std::uint32_t>(cn.peer(i).robot()), 0x7FF});
  }
  std::string error;
  auto bus = hal::SocketCan::open(iface, filters, error);
  if (!bus) {
    std::fprintf(stderr, "cfk-controller: error: %s\n", error.c_str());
    return 1;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  // Lockstep runs on the cycle's clock (scenario time), realtime on the kernel's receive stamps.
  int k = 0;
  std::uint64_t error_frames = 0;
  // At most kDrainBatch frames per call, so a flood on our identifiers cannot hold the loop
  // (the lockstep wait calls it again; realtime reads the rest next cycle).
  constexpr int kDrainBatch = 512;
  auto drain = [&]() {
    hal::CanFrame f;
    hal::BusStatus s;
    for (int n = 0; n < kDrainBatch && (s = bus->receive(f)) != hal::BusStatus::kEmpty; ++n) {
      if (s == hal::BusStatus::kErrorFrame) {
        ++error_frames;
        continue;
      }
      if (s != hal::BusStatus::kOk) break;
      (void)cn.on_frame(f, lockstep ? static_cast<std::uint64_t>(k) * period_ns : f.timestamp_ns);
    }
  };

  // Start-up: NMT start until every drive reports itself ready (the simulator may start later).
  const std::uint64_t start_deadline = now_ns() + static_cast<std::uint64_t>(start_timeout * 1e9);
  std::uint64_t next_nmt = 0;
  for (;;) {
    drain();
    if (cn.drives_ready()) break;
    if (now_ns() > start_deadline || g_stop) {
      std::fprintf(stderr,
                   "cfk-controller: error: the drives did not report ready within %.1f s (is cfk-sim running on %s?)\n",
                   start_timeout, iface.c_str());
      return 1;
    }
    if (now_ns() >= next_nmt) {
      (void)cn.send_nmt(proto::NmtCommand::kStart, *bus);
      next_nmt = now_ns() + 200000000ULL;
    }
    bus->wait(20000000);
  }

  std::FILE* csv_file = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
  std::FILE* geometry_file = geometry_path.empty() ? nullptr : std::fopen(geometry_path.c_str(), "w");
  if ((!csv_path.empty() && !csv_file) || (!geometry_path.empty() && !geometry_file)) {
    std::fprintf(stderr, "cfk-controller: error: cannot write %s\n",
                 !csv_file ? csv_path.c_str() : geometry_path.c_str());
    return 1;
  }
  sim::CycleCsv csv(csv_file, arms, static_cast<int>(sc.obstacles.size()));
  sim::GeometryCsv geometry(geometry_file);
  const int geometry_every = std::max(1, static_cast<int>(std::lround(0.5 / dt)));
  std::vector<JointVector> measured(static_cast<std::size_t>(arms)), measured_qd(static_cast<std::size_t>(arms));
  std::vector<control::Obstacle> obstacles_now(sc.obstacles.size());
  // Motion quality of the measured joints (the drives' states) of the arms this node commands.
  std::vector<sim::MotionMeter> motion(static_cast<std::size_t>(arms), sim::MotionMeter(dt));
  std::vector<int> refused_cycles(static_cast<std::size_t>(arms), 0);

  auto inputs = std::make_unique<control::Inputs>();
  auto outputs = std::make_unique<control::Outputs>();
  std::vector<double> cycle_us, cycle_cpu_us, period_error_us, wake_latency_us;
  std::uint64_t overruns = 0, lockstep_timeouts = 0, peer_waits_given_up = 0, skipped_periods = 0;
  std::vector<int> give_up_cycles;  // the first few cycles that went on without a peer's broadcast
  give_up_cycles.reserve(16);
  const int cycles = static_cast<int>(std::lround(duration / dt));
  std::uint64_t deadline = now_ns() + period_ns, last_wake = 0;
  cycle_us.reserve(static_cast<std::size_t>(cycles));
  cycle_cpu_us.reserve(static_cast<std::size_t>(cycles));
  period_error_us.reserve(static_cast<std::size_t>(cycles));
  wake_latency_us.reserve(static_cast<std::size_t>(cycles));
  for (; k < cycles && !g_stop; ++k) {
    const double t = k * dt;
    if (!lockstep) {
      timespec ts{static_cast<time_t>(deadline / 1000000000ULL), static_cast<long>(deadline % 1000000000ULL)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {
      }
      const std::uint64_t wake = now_ns();
      wake_latency_us.push_back(1e-3 * static_cast<double>(wake - deadline));
      if (last_wake != 0)
        period_error_us.push_back(1e-3 * (static_cast<double>(wake - last_wake) - static_cast<double>(period_ns)));
      last_wake = wake;
      drain();
    }
    sim::set_task_inputs(sc, controller, t, dt, *inputs);
    const std::uint64_t c0 = now_ns(), cpu0 = clock_ns(CLOCK_THREAD_CPUTIME_ID);
    cn.cycle(static_cast<std::uint64_t>(k), lockstep ? static_cast<std::uint64_t>(k) * period_ns : c0, *inputs,
             *outputs, *bus);
    cycle_us.push_back(1e-3 * static_cast<double>(now_ns() - c0));
    // A refused target is said at once (which arm, when, why); the run goes on, the arm holds.
    for (int a = 0; a < arms; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      const control::InputFault fault = outputs->arms[ua].diagnostics.input_fault;
      if (cn.commands_arm(a) && control::is_target_fault(fault) && refused_cycles[ua]++ == 0) {
        std::fprintf(
            stderr,
            "cfk-controller: arm %d (node %d): target refused at t = %.2f s: %s; the arm holds and still yields\n", a,
            proto::node_of_arm(a), t, control::to_string(fault));
      }
    }
    cycle_cpu_us.push_back(1e-3 * static_cast<double>(clock_ns(CLOCK_THREAD_CPUTIME_ID) - cpu0));

    if (lockstep) {
      // The SYNC producer waits for every live peer's broadcast of this cycle (they follow the
      // peers' commands on the bus); everyone waits for its arms' states of the period the SYNC
      // started and for the peers' broadcasts it plans the next cycle with.
      bool sync_sent = !sync_producer;
      const std::uint64_t peers_give_up =
          now_ns() + static_cast<std::uint64_t>((k == 0 ? start_timeout : kPeerWaitS) * 1e9);
      std::uint64_t states_give_up = now_ns() + 5000000000ULL;  // a failure detector, not a deadline
      for (;;) {
        drain();
        const bool peers_pending = cn.awaiting_peers(static_cast<std::uint64_t>(k));
        if (!sync_sent && !peers_pending) {
          (void)cn.send_sync(static_cast<std::uint64_t>(k), *bus);
          if (k == die_at_cycle) std::raise(SIGKILL);
          sync_sent = true;
          states_give_up = now_ns() + 5000000000ULL;
        }
        if (sync_sent && !peers_pending && cn.states_arrived(static_cast<std::uint64_t>(k))) break;
        const std::uint64_t n = now_ns();
        if (peers_pending && n >= peers_give_up) {
          ++peer_waits_given_up;
          if (give_up_cycles.size() < 16) give_up_cycles.push_back(k);
          cn.give_up_on_peers(static_cast<std::uint64_t>(k));
          continue;
        }
        if (sync_sent && n >= states_give_up) {
          ++lockstep_timeouts;
          break;
        }
        if (g_stop) break;
        const std::uint64_t until =
            std::min(peers_pending ? peers_give_up : states_give_up, sync_sent ? states_give_up : peers_give_up);
        bus->wait(static_cast<std::int64_t>(until > n ? until - n : 0));
      }
    } else if (sync_producer) {
      (void)cn.send_sync(static_cast<std::uint64_t>(k), *bus);
    }
    if (k == die_at_cycle) std::raise(SIGKILL);

    for (int a = 0; a < arms; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      measured[ua] = inputs->arms[ua].q_rad;
      measured_qd[ua] = inputs->arms[ua].qd_radps;
      const sim::ArmTask& task = sim::arm_task(sc, a);
      if (cn.commands_arm(a) && measured[ua].allFinite() && measured_qd[ua].allFinite()) {
        motion[ua].add(
            t, measured[ua], measured_qd[ua],
            !task.waypoints.empty() && sim::goal_error(task, controller.arm_model(a), measured[ua]).reached());
      }
    }
    for (std::size_t o = 0; o < sc.obstacles.size(); ++o) obstacles_now[o] = inputs->obstacles[o];
    csv.row(t, controller, *inputs, *outputs, measured, measured_qd, obstacles_now, std::nan(""), cycle_us.back());
    if (geometry_file && k % geometry_every == 0) geometry.snapshot(t, controller, measured, obstacles_now);

    if (!lockstep) {
      const std::uint64_t done = now_ns();
      deadline += period_ns;
      if (done > deadline) {
        ++overruns;
        // Skip the lost periods and keep the phase; the cycle number (scenario time, SYNC counter,
        // sequence) counts them, so controller and drives agree on the time.
        while (deadline < done) {
          deadline += period_ns;
          ++k;
          ++skipped_periods;
        }
      }
    }
  }
  (void)cn.send_nmt(proto::NmtCommand::kStop, *bus);
  if (csv_file) std::fclose(csv_file);
  if (geometry_file) std::fclose(geometry_file);

  const node::NodeCounters& nc = cn.counters();
  json out;
  out["scenario"] = sc.name;
  out["planner"] = sc.planner_name;
  out["mode"] = mode;
  out["robot"] = robot;
  out["sync_producer"] = sync_producer;
  out["rate_hz"] = 1.0 / dt;
  out["cycles"] = k;
  out["interrupted"] = g_stop != 0;
  out["cycle_us"] = sim::sample_stats(cycle_us);          // wall time of a cycle (includes being preempted)
  out["cycle_cpu_us"] = sim::sample_stats(cycle_cpu_us);  // the thread's CPU time in a cycle
  if (!lockstep) {
    out["period_error_us"] = sim::sample_stats(period_error_us);
    out["wake_latency_us"] = sim::sample_stats(wake_latency_us);
    out["overruns"] = overruns;
    out["skipped_periods"] = skipped_periods;
  }
  out["commands_sent"] = nc.commands_sent;
  out["no_buffer"] = nc.no_buffer;
  out["encode_failures"] = nc.encode_failures;
  out["stale_state_cycles"] = nc.stale_cycles;
  out["fault_cycles"] = nc.fault_cycles;
  out["lockstep_timeouts"] = lockstep_timeouts;
  out["frames_in"] = nc.frames_in;
  out["error_frames"] = error_frames;
  out["other_frames"] = nc.other_frames;
  out["rx_overflow"] = bus->counters().rx_overflow;
  out["arm_cycles"] = {{"tracking", nc.arm_status[0]},
                       {"avoiding", nc.arm_status[1]},
                       {"unsafe", nc.arm_status[2]},
                       {"holding", nc.arm_status[3]},
                       {"invalid_input", nc.arm_status[4]}};
  json arms_json = json::array();
  std::uint64_t rejected = 0;
  for (int a = 0; a < arms; ++a) {
    if (!cn.commands_arm(a)) continue;
    const node::ArmLink& l = cn.link(a);
    rejected += l.counters().total_rejected();
    arms_json.push_back({{"node", l.node()},
                         {"states", l.counters().states},
                         {"emcy", l.counters().emcy},
                         {"heartbeats", l.counters().heartbeats},
                         {"rejected", sim::status_counts(l.counters().rejected)}});
  }
  out["arms"] = arms_json;
  std::vector<sim::MotionSummary> tasked_motion, all_motion;
  for (int a = 0; a < arms; ++a) {
    if (!cn.commands_arm(a)) continue;
    all_motion.push_back(motion[static_cast<std::size_t>(a)].summary());
    if (!sim::arm_task(sc, a).waypoints.empty()) tasked_motion.push_back(all_motion.back());
  }
  out["motion"] = sim::MotionMeter::combine(tasked_motion.empty() ? all_motion : tasked_motion).json();
  json peers_json = json::array();
  for (int i = 0; i < cn.num_peers(); ++i) {
    const node::PeerLink& p = cn.peer(i);
    rejected += p.counters().total_rejected();
    peers_json.push_back({{"robot", p.robot()},
                          {"sets", p.counters().sets},
                          {"fragments", p.counters().fragments},
                          {"incomplete_sets", p.counters().incomplete_sets},
                          {"status_at_end", node::to_string(cn.peer_status(i))},
                          {"rejected", sim::status_counts(p.counters().rejected)}});
  }
  if (robot >= 0) {
    out["peers"] = peers_json;
    out["broadcast_frames"] = nc.broadcast_frames;
    out["broadcast_failures"] = nc.broadcast_failures;
    out["peer_stop_cycles"] = nc.peer_stop_cycles;
    out["stale_peer_cycles"] = nc.stale_peer_cycles;
    out["peer_waits_given_up"] = peer_waits_given_up;
    out["peer_waits_given_up_at_cycles"] = give_up_cycles;
  }
  if (!sync_producer) {
    out["syncs_seen"] = nc.syncs_seen;
    out["sync_rejected"] = nc.sync_rejected;
    rejected += nc.sync_rejected;
  }
  out["frames_rejected"] = rejected;
  out["refused_target_cycles"] = refused_cycles;
  sim::write_summary(out, summary_path);
  // A refused target is a task the run could not do: exit 1 (after the summary).
  return std::any_of(refused_cycles.begin(), refused_cycles.end(), [](int n) { return n > 0; }) ? 1 : 0;
}
