// cfk-tracker: the scenario's obstacles as a perception system would report them (firmware/DESIGN.md §4,
// obstacle list 0x2C0): at its own rate, late, noisy, sometimes not at all, sometimes with
// something that is not there. It follows the cell's time on the bus (TIME and SYNC from the
// controller), so it may start late or be restarted; each list says when it was measured against
// a SYNC, so the controller knows its age.
//
//   cfk-tracker SCENARIO [--iface vcan0] [--rate HZ] [--latency S] [--noise S] [--velocity-noise S]
//               [--dropout PER_S] [--dropout-length S] [--false-track X,Y,Z,R] [--seed N]
//               [--untracked] [--epoch-cycle N] [--summary FILE]
//
// At every instant n / rate it measures each obstacle at (n / rate) - latency: its position plus
// Gaussian noise of σ = noise on each axis, its velocity as the trajectory's mean over the
// tracker's period (sim::measured_obstacle) plus noise of σ = velocity-noise. It publishes the list at the first SYNC
// at which the world has reached that instant. A dropout burst (started at each instant with probability dropout /
// rate) sends nothing for dropout-length. A false track is a static sphere that is reported as if it were there. Runs
// until SIGINT or SIGTERM; the summary says what it sent. Each obstacle keeps one track identity from
// list to list (the scenario's obstacle index; the false track the next one), which the controller
// filters by; --untracked sends none (every obstacle kNoTrack: the controller takes each list as it is).
// --epoch-cycle N: the scenario's time 0 is the cell's cycle N (as cfk-controller --first-cycle N
// starts it). The loop reuses its buffers: it allocates nothing once the first list is out.
// --iface vcan0,vcan1,...: a cell with a bus per robot: every list goes out on every bus, the
// cell's time is followed on the first (each controller there produces its bus's SYNC; in
// lockstep they run the same cycles).

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "linux/cli.hpp"
#include "linux/clock.hpp"
#include "linux/record/json_summary.hpp"
#include "linux/socketcan.hpp"
#include "node/tracker_link.hpp"
#include "scenario/scenario.hpp"
#include "sources/cycle_follower.hpp"

namespace {

using namespace cfk;

constexpr const char* kProgram = "cfk-tracker";
constexpr const char* kUsage =
    "usage: cfk-tracker SCENARIO [--iface vcan0] [--rate HZ] [--latency S] [--noise S] [--velocity-noise S]\n"
    "                   [--dropout PER_S] [--dropout-length S] [--false-track X,Y,Z,R] [--seed N]\n"
    "                   [--untracked] [--epoch-cycle N] [--summary FILE] [--help] [--version]\n";

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Args {
  std::string scenario, iface = "vcan0", false_track, summary;
  bool untracked = false;
  double rate = 30.0, latency = 0.0, noise = 0.0, velocity_noise = 0.0, dropout = 0.0, dropout_length = 0.2;
  long seed = 1, epoch = 0;
};

int parse_args(int argc, char** argv, Args& a) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  a.scenario = argv[1];
  cli::Options o(argc, argv, 2, kProgram, kUsage);
  o.text("--iface", a.iface).number("--rate", a.rate).number("--latency", a.latency).number("--noise", a.noise);
  o.number("--velocity-noise", a.velocity_noise).number("--dropout", a.dropout);
  o.number("--dropout-length", a.dropout_length).text("--false-track", a.false_track).integer("--seed", a.seed);
  o.text("--summary", a.summary).flag("--untracked", a.untracked).integer("--epoch-cycle", a.epoch);
  if (const int rc = o.parse(); rc >= 0) return rc;
  if (a.epoch < 0) return cli::usage_error(kProgram, kUsage, "--epoch-cycle must be 0 or more");
  if (!(a.rate > 0.0 && a.rate <= 1000.0)) return cli::usage_error(kProgram, kUsage, "--rate must be in (0, 1000] Hz");
  if (!(a.latency >= 0.0 && a.latency <= 2.0))
    return cli::usage_error(kProgram, kUsage, "--latency must be in [0, 2] s");
  if (!(a.noise >= 0.0 && a.velocity_noise >= 0.0 && a.dropout >= 0.0 && a.dropout_length >= 0.0))
    return cli::usage_error(kProgram, kUsage,
                            "--noise, --velocity-noise, --dropout and --dropout-length must not be negative");
  return -1;
}

/// "X,Y,Z,R" as a static sphere; false when it is not four finite numbers with R > 0.
bool parse_false_track(const std::string& text, control::Obstacle& out) {
  std::array<double, 4> v{};
  std::istringstream in(text);
  char comma = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!(in >> v[i]) || !std::isfinite(v[i]) || (i + 1 < v.size() && !(in >> comma && comma == ','))) return false;
  }
  if (!in.eof() && in.peek() != EOF) return false;
  out = control::Obstacle{Eigen::Vector3d(v[0], v[1], v[2]), v[3], Eigen::Vector3d::Zero()};
  return v[3] > 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (const int rc = parse_args(argc, argv, a); rc >= 0) return rc;
  sim::Scenario sc;
  try {
    sc = sim::load_scenario(a.scenario);
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-tracker: error: %s\n", e.what());
    return cli::kExitInputError;
  }
  control::Obstacle phantom;
  const bool has_phantom = !a.false_track.empty();
  if (has_phantom && !parse_false_track(a.false_track, phantom))
    return cli::usage_error(kProgram, kUsage, "--false-track must be X,Y,Z,R (metres, R > 0)");
  const std::size_t reported = sc.obstacles.size() + (has_phantom ? 1U : 0U);
  if (reported > static_cast<std::size_t>(kMaxObstacles)) {
    std::fprintf(stderr,
                 "cfk-tracker: warning: %zu obstacles to report, more than a controller takes (%d): it will refuse "
                 "every list and stop its arms\n",
                 reported, kMaxObstacles);
  }
  std::string error;
  hal::Buses buses;
  const std::vector<std::string> ifaces = hal::interface_list(a.iface);
  if (ifaces.empty()) return cli::usage_error(kProgram, kUsage, "--iface must name a bus, or several (vcan0,vcan1)");
  if (!hal::open_buses(ifaces, {{proto::kSyncId, hal::kStandardIdMask}, {proto::kTimeId, hal::kStandardIdMask}}, buses,
                       error)) {
    std::fprintf(stderr, "cfk-tracker: error: %s\n", error.c_str());
    return cli::kExitInputError;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  std::mt19937_64 rng(static_cast<std::uint64_t>(a.seed));
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  sim::CycleFollower clock(static_cast<std::uint64_t>(a.epoch));
  const double tracker_period = 1.0 / a.rate;
  long next_instant = -1;  // the next measurement instant n (time n / rate), once the time is known
  double dropout_until = -1.0;
  std::uint8_t sequence = 0;
  std::uint64_t lists = 0, frames = 0, dropped_instants = 0, send_failures = 0;
  // How long this process took from a SYNC's arrival (the kernel's receive stamp) to the lists it
  // sent for it: the host's scheduling, not the cell's. A list sent late ages in the controller by
  // the cycles the cell ran meanwhile: the SYNCs that had arrived (by their stamps) before it went
  // out, counted as they are read. The HIL tests read these to tell the host's delays from the
  // controller's.
  constexpr std::size_t kLateSendsKept = 256;
  constexpr std::uint64_t kLateSendNs = 10'000'000;
  struct LateSend {
    std::uint64_t sent_ns, cycle;  // when it went out, the cycle of the SYNC it answered
    std::uint64_t lag_cycles;      // SYNCs after that one stamped before sent_ns (so far)
    bool settled;                  // a SYNC stamped after sent_ns has been read
  };
  std::vector<LateSend> late;
  late.reserve(kLateSendsKept);
  std::vector<double> late_sends_s;
  late_sends_s.reserve(kLateSendsKept);
  std::vector<control::Obstacle> seen;  // the list being measured, its track identities: reused
  std::vector<std::uint8_t> tracks;
  seen.reserve(reported);
  tracks.reserve(reported);
  std::uint64_t late_sends = 0, worst_send_delay_ns = 0;
  while (!g_stop) {
    hal::SocketCan* const bus = buses.front().get();
    for (std::size_t b = 1; b < buses.size(); ++b) {  // the other buses' SYNCs: not followed
      hal::CanFrame skipped;
      while (buses[b]->receive(skipped) == hal::BusStatus::kOk) {
      }
    }
    bus->wait(100'000'000);
    hal::CanFrame f;
    while (bus->receive(f) == hal::BusStatus::kOk) {
      if (!clock.on_frame(f)) continue;
      for (LateSend& l : late) {
        if (l.settled) continue;
        if (f.timestamp_ns <= l.sent_ns) {
          l.lag_cycles = clock.cycle() - l.cycle;
        } else {
          l.settled = true;
        }
      }
      // The world reaches the end of this SYNC's period: (cycle + 1) x period.
      const double dt = clock.period_s();
      const double world_s = static_cast<double>(clock.scenario_cycle() + 1) * dt;
      // The first instant is the latest one the world has reached: the first list goes out now. A
      // cell whose time went back (its SYNC producer restarted) starts the instants again.
      if (next_instant >= 0 && world_s + tracker_period < next_instant * tracker_period) next_instant = -1;
      if (next_instant < 0) next_instant = static_cast<long>(std::floor(world_s * a.rate + 1e-9));
      for (; next_instant * tracker_period <= world_s + 1e-9; ++next_instant) {
        const double instant = next_instant * tracker_period;
        if (a.dropout > 0.0 && instant >= dropout_until && uniform(rng) < a.dropout * tracker_period)
          dropout_until = instant + a.dropout_length;
        if (instant < dropout_until) {
          ++dropped_instants;
          continue;
        }
        const double measured_s = instant - a.latency;
        if (measured_s < 0.0) continue;  // the world before its first SYNC was never seen
        seen.clear();
        for (const sim::ObstacleSpec& o : sc.obstacles) {
          control::Obstacle m = sim::measured_obstacle(o, measured_s > 0.0 ? measured_s : 0.0, tracker_period);
          const Eigen::Vector3d noise(gauss(rng), gauss(rng), gauss(rng));
          const Eigen::Vector3d vnoise(gauss(rng), gauss(rng), gauss(rng));
          m.center_m += a.noise * noise;
          m.velocity_mps += a.velocity_noise * vnoise;
          seen.push_back(m);
        }
        if (has_phantom) seen.push_back(phantom);
        tracks.resize(seen.size());
        for (std::size_t i = 0; i < tracks.size(); ++i) tracks[i] = static_cast<std::uint8_t>(i);  // one identity each
        std::array<hal::CanFrame, proto::kMaxObstacleFragments> out;
        const int n = node::encode_obstacle_list(
            seen.data(), static_cast<int>(seen.size()), sequence++, clock.sync_counter(),
            measured_s - static_cast<double>(clock.scenario_cycle()) * dt, out, a.untracked ? nullptr : tracks.data());
        if (n == 0) {
          ++send_failures;  // a value beyond the frame's range (an obstacle kilometres away)
          continue;
        }
        for (int i = 0; i < n; ++i) {
          for (const auto& b : buses) {
            if (b->send(out[static_cast<std::size_t>(i)]) == hal::BusStatus::kOk) {
              ++frames;
            } else {
              ++send_failures;
            }
          }
        }
        ++lists;
        const std::uint64_t now_ns = hal::linux_clock::read(CLOCK_MONOTONIC);
        const std::uint64_t delay_ns = f.timestamp_ns != 0 && now_ns > f.timestamp_ns ? now_ns - f.timestamp_ns : 0;
        worst_send_delay_ns = std::max(worst_send_delay_ns, delay_ns);
        if (delay_ns > kLateSendNs) {
          ++late_sends;
          if (late_sends_s.size() < kLateSendsKept) {
            late_sends_s.push_back(1e-9 * static_cast<double>(delay_ns));
            late.push_back(LateSend{now_ns, clock.cycle(), 0, false});
          }
        }
      }
    }
  }
  std::vector<std::uint64_t> late_cycles;
  for (const LateSend& l : late) late_cycles.push_back(l.lag_cycles);
  nlohmann::json s{{"scenario", sc.name},
                   {"rate_hz", a.rate},
                   {"latency_s", a.latency},
                   {"noise_m", a.noise},
                   {"velocity_noise_mps", a.velocity_noise},
                   {"dropout_per_s", a.dropout},
                   {"dropout_length_s", a.dropout_length},
                   {"false_track", has_phantom},
                   {"tracked", !a.untracked},
                   {"obstacles", sc.obstacles.size()},
                   {"lists", lists},
                   {"frames", frames},
                   {"dropped_instants", dropped_instants},
                   {"send_failures", send_failures},
                   {"late_sends", late_sends},
                   {"late_send_delays_s", late_sends_s},
                   {"late_send_cycles", late_cycles},
                   {"cycle_s", clock.period_s()},
                   {"worst_send_delay_s", 1e-9 * static_cast<double>(worst_send_delay_ns)},
                   {"last_cycle", clock.cycle()}};
  record::write_summary(s, a.summary);
  return send_failures == 0 ? cli::kExitOk : cli::kExitInputError;
}
