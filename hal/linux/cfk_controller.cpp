// cfk-controller: the Linux controller. Reads a scenario for the tasks, obstacles and planner
// parameters, runs cfk::control::Controller at the scenario's rate, commands the arms over
// SocketCAN (DESIGN §4) and reads their states; writes a JSON summary of the run (cycle times,
// period jitter, overruns, frames sent and rejected).
//
//   cfk-controller SCENARIO [--iface vcan0] [--mode lockstep|realtime] [--rate HZ] [--duration S]
//                  [--planner cfk|paper|none] [--summary FILE] [--csv FILE] [--geometry FILE]
//                  [--start-timeout S] [--die-at-cycle N]
//
// --csv and --geometry write what tools/plot reads (the same files as cfk-run's; the clearance
// column stays empty: the exact clearance is the simulator's to know).
//
// lockstep: after each SYNC, wait for every arm's next state (the simulator runs one period per
//   SYNC), so a run is deterministic and as fast as the machine allows.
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
#include "kinematics/kinematics.hpp"
#include "linux/socketcan.hpp"
#include "proto/link.hpp"
#include "run/cycle_log.hpp"
#include "run/json_summary.hpp"
#include "scenario/scenario.hpp"

namespace {

using namespace cfk;
using nlohmann::json;

int usage() {
  std::fprintf(stderr,
               "usage: cfk-controller SCENARIO [--iface vcan0] [--mode lockstep|realtime] [--rate HZ] [--duration S]\n"
               "                      [--planner cfk|paper|none] [--summary FILE] [--csv FILE] [--geometry FILE]\n"
               "                      [--start-timeout S]\n"
               "                      [--die-at-cycle N]\n");
  return 2;
}

std::uint64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

/// min / mean / p99 / max of a sample (us).
json stats(std::vector<double> v) {
  if (v.empty()) return json{{"n", 0}};
  std::sort(v.begin(), v.end());
  double mean = 0.0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  return json{{"n", v.size()}, {"min", v.front()}, {"mean", mean},
              {"p99", v[static_cast<std::size_t>(0.99 * static_cast<double>(v.size() - 1))]}, {"max", v.back()}};
}


}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  std::string scenario_path = argv[1], iface = "vcan0", mode = "lockstep", planner, summary_path, csv_path, geometry_path;
  double rate = 0.0, duration = -1.0, start_timeout = 10.0;
  long die_at_cycle = -1;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--iface") iface = value();
    else if (a == "--mode") mode = value();
    else if (a == "--rate") rate = std::atof(value().c_str());
    else if (a == "--duration") duration = std::atof(value().c_str());
    else if (a == "--planner") planner = value();
    else if (a == "--summary") summary_path = value();
    else if (a == "--csv") csv_path = value();
    else if (a == "--geometry") geometry_path = value();
    else if (a == "--start-timeout") start_timeout = std::atof(value().c_str());
    else if (a == "--die-at-cycle") die_at_cycle = std::atol(value().c_str());
    else return usage();
  }
  if (mode != "lockstep" && mode != "realtime") return usage();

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

  std::unique_ptr<control::Controller> controller;
  try {
    controller = sim::make_controller(sc);
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-controller: error: %s\n", e.what());
    return 1;
  }
  const int arms = controller->num_arms();

  std::vector<hal::IdFilter> filters;
  std::vector<proto::ArmLink> links(static_cast<std::size_t>(arms));
  for (int a = 0; a < arms; ++a) {
    const auto n = static_cast<std::uint32_t>(proto::node_of_arm(a));
    links[static_cast<std::size_t>(a)].configure(static_cast<int>(n), controller->arm_model(a), 3);
    filters.push_back({proto::kStateBase + n, 0x7FF});
    filters.push_back({proto::kEmcyBase + n, 0x7FF});
    filters.push_back({proto::kHeartbeatBase + n, 0x7FF});
  }
  std::string error;
  auto bus = hal::SocketCan::open(iface, filters, error);
  if (!bus) {
    std::fprintf(stderr, "cfk-controller: error: %s\n", error.c_str());
    return 1;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  std::uint64_t frames_in = 0, error_frames = 0, other_frames = 0;
  auto drain = [&]() {
    hal::CanFrame f;
    hal::BusStatus s;
    while ((s = bus->receive(f)) != hal::BusStatus::kEmpty) {
      if (s == hal::BusStatus::kErrorFrame) { ++error_frames; continue; }
      if (s != hal::BusStatus::kOk) break;
      ++frames_in;
      bool ours = false;
      for (auto& l : links) ours = l.on_frame(f, f.timestamp_ns) != proto::DecodeStatus::kWrongId || ours;
      other_frames += !ours;
    }
  };
  auto send_nmt = [&](proto::NmtCommand c) {
    hal::CanFrame f;
    proto::encode_nmt(proto::Nmt{c, 0}, f);
    return bus->send(f);
  };

  // Start-up: NMT start until every drive reports itself ready (the simulator may start later).
  const std::uint64_t start_deadline = now_ns() + static_cast<std::uint64_t>(start_timeout * 1e9);
  std::uint64_t next_nmt = 0;
  for (;;) {
    drain();
    const bool ready = std::all_of(links.begin(), links.end(), [](const proto::ArmLink& l) {
      return l.has_state() && l.state().drive == proto::DriveState::kReady;
    });
    if (ready) break;
    if (now_ns() > start_deadline || g_stop) {
      std::fprintf(stderr, "cfk-controller: error: the drives did not report ready within %.1f s (is cfk-sim running on %s?)\n",
                   start_timeout, iface.c_str());
      return 1;
    }
    if (now_ns() >= next_nmt) {
      (void)send_nmt(proto::NmtCommand::kStart);
      next_nmt = now_ns() + 200000000ULL;
    }
    bus->wait(20000000);
  }

  std::FILE* csv_file = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
  std::FILE* geometry_file = geometry_path.empty() ? nullptr : std::fopen(geometry_path.c_str(), "w");
  if ((!csv_path.empty() && !csv_file) || (!geometry_path.empty() && !geometry_file)) {
    std::fprintf(stderr, "cfk-controller: error: cannot write %s\n", !csv_file ? csv_path.c_str() : geometry_path.c_str());
    return 1;
  }
  sim::CycleCsv csv(csv_file, arms, static_cast<int>(sc.obstacles.size()));
  sim::GeometryCsv geometry(geometry_file);
  const int geometry_every = std::max(1, static_cast<int>(std::lround(0.5 / dt)));
  std::vector<JointVector> measured(static_cast<std::size_t>(arms));
  std::vector<control::Obstacle> obstacles_now(sc.obstacles.size());

  auto inputs = std::make_unique<control::Inputs>();
  auto outputs = std::make_unique<control::Outputs>();
  std::vector<double> cycle_us, period_error_us, wake_latency_us;
  std::vector<int> status_count(5, 0);
  std::uint64_t overruns = 0, stale_cycles = 0, lockstep_timeouts = 0, no_buffer = 0, encode_failures = 0, commands_sent = 0;
  std::uint64_t fault_cycles = 0, skipped_periods = 0;
  const int cycles = static_cast<int>(std::lround(duration / dt));
  const std::uint64_t state_timeout_ns = std::max<std::uint64_t>(2 * period_ns, 50000000ULL);
  std::uint64_t deadline = now_ns() + period_ns, last_wake = 0;
  // Lockstep waits for every state, so a state is never stale there; realtime allows two periods.
  const std::uint64_t fresh_within_ns = mode == "lockstep" ? std::numeric_limits<std::uint64_t>::max() / 2 : state_timeout_ns;
  enum class LinkUse { kUsable, kStale, kNotEnabled };
  std::vector<LinkUse> link_use(static_cast<std::size_t>(arms), LinkUse::kStale);
  std::vector<std::uint8_t> counter_before(static_cast<std::size_t>(arms));
  cycle_us.reserve(static_cast<std::size_t>(cycles));
  period_error_us.reserve(static_cast<std::size_t>(cycles));
  wake_latency_us.reserve(static_cast<std::size_t>(cycles));
  auto fk_of = [&](int a) {
    return [&, a](const JointVector& q) {
      ArmData d;
      forward_kinematics(controller->arm_model(a), d, q);
      return d.tool;
    };
  };
  int k = 0;
  for (; k < cycles && !g_stop; ++k) {
    const double t = k * dt;
    if (mode == "realtime") {
      timespec ts{static_cast<time_t>(deadline / 1000000000ULL), static_cast<long>(deadline % 1000000000ULL)};
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {
      }
      const std::uint64_t wake = now_ns();
      wake_latency_us.push_back(1e-3 * static_cast<double>(wake - deadline));
      if (last_wake != 0) period_error_us.push_back(1e-3 * (static_cast<double>(wake - last_wake) - static_cast<double>(period_ns)));
      last_wake = wake;
      drain();
    }
    const std::uint64_t now = now_ns();
    for (int a = 0; a < arms; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      auto& in = inputs->arms[ua];
      const proto::ArmLink& l = links[ua];
      // The drive's measured joints; an arm whose state is stale or faulted gets no target and no command.
      const proto::DriveState drive = l.state().drive;
      link_use[ua] = !l.fresh(now, fresh_within_ns)                                                  ? LinkUse::kStale
                     : drive == proto::DriveState::kFault || drive == proto::DriveState::kDisabled ? LinkUse::kNotEnabled
                                                                                                     : LinkUse::kUsable;
      const bool usable = link_use[ua] == LinkUse::kUsable;
      in.q_rad = l.state().position_rad;
      in.qd_radps = l.state().velocity_radps;
      const sim::ArmTask& task = sim::arm_task(sc, a);
      in.has_target = usable && !task.waypoints.empty();
      const Pose target = sim::task_target(task, t + dt, fk_of(a));
      in.target = ik::Target{target.p, Eigen::Quaterniond(target.R).normalized()};
    }
    inputs->num_obstacles = static_cast<int>(sc.obstacles.size());
    for (std::size_t o = 0; o < sc.obstacles.size(); ++o) inputs->obstacles[o] = sim::measured_obstacle(sc.obstacles[o], t, dt);
    const std::uint64_t c0 = now_ns();
    controller->step(*inputs, *outputs);
    cycle_us.push_back(1e-3 * static_cast<double>(now_ns() - c0));

    for (int a = 0; a < arms; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      const proto::ArmLink& l = links[ua];
      const auto& out = outputs->arms[ua];
      counter_before[ua] = l.state().counter;
      ++status_count[static_cast<std::size_t>(out.status)];
      if (link_use[ua] == LinkUse::kStale) { ++stale_cycles; continue; }
      if (link_use[ua] == LinkUse::kNotEnabled) { ++fault_cycles; continue; }
      hal::CanFrame f;
      if (l.command(out.q_cmd_rad, out.qd_cmd_radps, proto::kControlEnable, static_cast<std::uint64_t>(k), f) != proto::EncodeStatus::kOk) {
        ++encode_failures;  // never sent: a non-finite or unrepresentable setpoint
        continue;
      }
      const hal::BusStatus s = bus->send(f);
      no_buffer += s == hal::BusStatus::kNoBuffer;
      commands_sent += s == hal::BusStatus::kOk;
    }
    hal::CanFrame sync;
    proto::encode_sync(proto::sync_counter_of(static_cast<std::uint64_t>(k)), sync);
    no_buffer += bus->send(sync) == hal::BusStatus::kNoBuffer;
    if (k == die_at_cycle) std::raise(SIGKILL);

    for (int a = 0; a < arms; ++a) measured[static_cast<std::size_t>(a)] = inputs->arms[static_cast<std::size_t>(a)].q_rad;
    for (std::size_t o = 0; o < sc.obstacles.size(); ++o) obstacles_now[o] = inputs->obstacles[o];
    csv.row(t, *controller, *inputs, *outputs, measured, obstacles_now, std::nan(""), cycle_us.back());
    if (geometry_file && k % geometry_every == 0) geometry.snapshot(t, *controller, measured, obstacles_now);

    if (mode == "lockstep") {
      // Wait for every arm's state of the period the SYNC started.
      const std::uint64_t give_up = now_ns() + 5000000000ULL;  // a failure detector, not a deadline
      for (;;) {
        drain();
        bool all = true;
        for (int a = 0; a < arms; ++a) all = all && links[static_cast<std::size_t>(a)].state().counter != counter_before[static_cast<std::size_t>(a)];
        if (all) break;
        const std::uint64_t n = now_ns();
        if (n >= give_up || g_stop) { ++lockstep_timeouts; break; }
        bus->wait(static_cast<std::int64_t>(give_up - n));
      }
    } else {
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
  (void)send_nmt(proto::NmtCommand::kStop);
  if (csv_file) std::fclose(csv_file);
  if (geometry_file) std::fclose(geometry_file);

  json out;
  out["scenario"] = sc.name;
  out["planner"] = sc.planner_name;
  out["mode"] = mode;
  out["rate_hz"] = 1.0 / dt;
  out["cycles"] = k;
  out["interrupted"] = g_stop != 0;
  out["cycle_us"] = stats(cycle_us);
  if (mode == "realtime") {
    out["period_error_us"] = stats(period_error_us);
    out["wake_latency_us"] = stats(wake_latency_us);
    out["overruns"] = overruns;
    out["skipped_periods"] = skipped_periods;
  }
  out["commands_sent"] = commands_sent;
  out["no_buffer"] = no_buffer;
  out["encode_failures"] = encode_failures;
  out["stale_state_cycles"] = stale_cycles;
  out["fault_cycles"] = fault_cycles;
  out["lockstep_timeouts"] = lockstep_timeouts;
  out["frames_in"] = frames_in;
  out["error_frames"] = error_frames;
  out["other_frames"] = other_frames;
  out["rx_overflow"] = bus->counters().rx_overflow;
  out["arm_cycles"] = {{"tracking", status_count[0]}, {"avoiding", status_count[1]}, {"unsafe", status_count[2]},
                       {"holding", status_count[3]}, {"invalid_input", status_count[4]}};
  json arms_json = json::array();
  std::uint64_t rejected = 0;
  for (const auto& l : links) {
    rejected += l.counters().total_rejected();
    arms_json.push_back({{"node", l.node()}, {"states", l.counters().states}, {"emcy", l.counters().emcy},
                         {"heartbeats", l.counters().heartbeats}, {"rejected", sim::status_counts(l.counters().rejected)}});
  }
  out["arms"] = arms_json;
  out["frames_rejected"] = rejected;
  sim::write_summary(out, summary_path);
  return 0;
}
