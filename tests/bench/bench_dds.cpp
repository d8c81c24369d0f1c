// cfk-bench-dds: the sphere broadcast of a cell over DDS at full size and rate (issue 21). N
// processes, one per robot, each a dds::SphereExchange as cfk-controller opens it, publish a
// 60-sphere set (the broadcast's largest: 15 CAN fragments) every period on the host's loopback
// and read every peer's; each measures the latency of every set it receives (the sender's stamp to
// its receipt, one wall clock) and what dds_write costs it. Prints a table, writes JSON, exits 1
// when a set was lost or the p99 latency is not under one period.
//
//   cfk-bench-dds [--robots N] [--rate HZ] [--duration S] [--domain D] [--multicast] [--json FILE]
//
// --print-cyclone-config: the Cyclone configuration the processes use (for ddsperf beside them).
// --multicast: Cyclone sends each set once to a multicast group (the loopback needs MULTICAST:
// tools/bench dds runs it in a network namespace of its own whose lo has it).
//
// Defaults: 8 robots at 1 kHz for 10 s. The processes start together once every reader and writer
// has matched (discovery), at an absolute time the parent gives; each wakes at absolute deadlines.
// ddsperf's ping-pong beside it (tools/bench dds) measures Cyclone's own round trip on the same
// configuration.

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "hal/time.hpp"
#include "linux/cli.hpp"
#include "linux/clock.hpp"
#include "linux/dds/sphere_exchange.hpp"
#include "node/peer_link.hpp"

namespace {

using namespace cfk;
using nlohmann::json;

constexpr const char* kProgram = "cfk-bench-dds";
constexpr const char* kUsage =
    "usage: cfk-bench-dds [--robots N] [--rate HZ] [--duration S] [--domain D] [--multicast] [--json FILE]\n"
    "                     [--print-cyclone-config] [--help] [--version]\n";

struct Args {
  long robots = 8, domain = 42;
  bool multicast = false, print_config = false;
  double rate = 1000.0, duration = 10.0;
  std::string json_path;
};

std::uint64_t now_ns() { return hal::linux_clock::read(CLOCK_MONOTONIC); }

/// One robot's process: discovery, the periods, its figures as one JSON line on `out_fd`.
int robot_process(const Args& a, int robot, std::uint64_t start_ns, int out_fd) {
  dds::DdsSettings settings;
  settings.domain = static_cast<int>(a.domain);
  settings.ros_namespace = "cfk_bench";
  settings.multicast = a.multicast;
  node::PeerTiming timing;
  const std::uint64_t period_ns = hal::ns_of(1.0 / a.rate);
  timing.stale_after_ns = 3 * period_ns;
  timing.silent_after_ns = 20 * period_ns;
  std::string error;
  auto x = dds::SphereExchange::open(settings, robot, static_cast<int>(a.robots), &timing, error);
  json out{{"robot", robot}};
  if (!x) {
    out["error"] = error;
  } else {
    while (!x->peers_matched() && now_ns() < start_ns) {
      const timespec pause{0, 5'000'000};
      nanosleep(&pause, nullptr);
    }
    out["matched_before_start"] = x->peers_matched();
    std::array<control::WorldSphere, kMaxBroadcastSpheres> spheres{};
    for (int i = 0; i < kMaxBroadcastSpheres; ++i) {
      spheres[static_cast<unsigned>(i)].center_m = Eigen::Vector3d(0.3 * robot + 0.01 * i, -0.2, 0.5 + 0.001 * i);
      spheres[static_cast<unsigned>(i)].velocity_mps = Eigen::Vector3d(0.1, 0.0, -0.05);
      spheres[static_cast<unsigned>(i)].radius_m = 0.06;
    }
    const auto periods = static_cast<std::uint64_t>(std::llround(a.duration * a.rate));
    std::array<hal::CanFrame, proto::kMaxSphereFragments> frames{};
    std::uint64_t late = 0, frames_in = 0;
    const volatile std::sig_atomic_t never = 0;
    for (std::uint64_t k = 0; k < periods; ++k) {
      const std::uint64_t deadline = start_ns + k * period_ns;
      hal::sleep_until(deadline, never);
      if (now_ns() > deadline + period_ns) ++late;
      const int n = node::encode_broadcast(robot, spheres.data(), kMaxBroadcastSpheres, k, frames);
      for (int i = 0; i < n; ++i) (void)x->send(frames[static_cast<unsigned>(i)]);
      hal::CanFrame f;
      while (x->receive(f) == hal::BusStatus::kOk) ++frames_in;
    }
    hal::sleep_until(now_ns() + 200'000'000, never);  // the last sets in flight
    hal::CanFrame f;
    while (x->receive(f) == hal::BusStatus::kOk) ++frames_in;
    const dds::ExchangeCounters c = x->counters();
    out["periods"] = periods;
    out["late_periods"] = late;
    out["sets_published"] = c.sets_published;
    out["publish_failures"] = c.publish_failures;
    out["sets_received"] = c.sets_received;
    out["sets_expected"] = periods * static_cast<std::uint64_t>(a.robots - 1);
    out["frames_in"] = frames_in;
    out["queue_full"] = c.queue_full;
    out["latency_us"] = x->latency_us().json();
    out["publish_us"] = x->publish_us().json();
  }
  const std::string line = out.dump() + "\n";
  return write(out_fd, line.data(), line.size()) == static_cast<ssize_t>(line.size()) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 0); rc >= 0) return rc;
  Args a;
  cli::Options o(argc, argv, 1, kProgram, kUsage);
  o.integer("--robots", a.robots).number("--rate", a.rate).number("--duration", a.duration);
  o.integer("--domain", a.domain).text("--json", a.json_path).flag("--multicast", a.multicast);
  o.flag("--print-cyclone-config", a.print_config);
  if (const int rc = o.parse(); rc >= 0) return rc;
  if (a.print_config) {  // what tools/bench gives ddsperf (CYCLONEDDS_URI), so both run on one configuration
    dds::DdsSettings settings;
    settings.multicast = a.multicast;
    std::printf("%s\n", dds::cyclone_xml(settings).c_str());
    return 0;
  }
  if (a.robots < 2 || a.robots > kMaxRobots)
    return cli::usage_error(kProgram, kUsage, "--robots must be 2 to " + std::to_string(kMaxRobots));
  if (!(a.rate >= 1.0 && a.rate <= 10000.0) || !(a.duration > 0.0 && a.duration <= 3600.0) || a.domain < 0 ||
      a.domain > 232)
    return cli::usage_error(kProgram, kUsage, "--rate 1..10000 Hz, --duration (0, 3600] s, --domain 0..232");

  int fds[2];
  if (pipe(fds) != 0) {
    std::fprintf(stderr, "cfk-bench-dds: error: pipe: %s\n", std::strerror(errno));
    return 1;
  }
  const std::uint64_t start_ns = now_ns() + 5'000'000'000ULL;  // discovery first
  std::vector<pid_t> children;
  for (int k = 0; k < a.robots; ++k) {
    const pid_t pid = fork();
    if (pid == 0) {
      close(fds[0]);
      _exit(robot_process(a, k, start_ns, fds[1]));
    }
    children.push_back(pid);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(n));
  bool ok = true;
  for (const pid_t pid : children) {
    int status = 0;
    waitpid(pid, &status, 0);
    ok = ok && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  }
  std::vector<json> robots;
  for (std::size_t from = 0, nl; (nl = text.find('\n', from)) != std::string::npos; from = nl + 1)
    robots.push_back(json::parse(text.substr(from, nl - from)));
  std::sort(robots.begin(), robots.end(), [](const json& x, const json& y) { return x["robot"] < y["robot"]; });

  const double period_us = 1e6 / a.rate;
  std::printf("cfk-bench-dds: %ld robots, a 60-sphere set each every %.0f us on loopback, %.0f s\n\n", a.robots,
              period_us, a.duration);
  std::printf(
      "| robot | sets received / expected | latency p50 us | p99 us | max us | dds_write mean us | p99 us | late "
      "periods |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  double worst_p99 = 0.0;
  std::uint64_t lost = 0;
  for (const json& r : robots) {
    if (r.contains("error")) {
      std::printf("| %d | error: %s |\n", r["robot"].get<int>(), r["error"].get<std::string>().c_str());
      ok = false;
      continue;
    }
    const json& l = r["latency_us"];
    const json& p = r["publish_us"];
    const auto expected = r["sets_expected"].get<std::uint64_t>(), received = r["sets_received"].get<std::uint64_t>();
    lost += expected > received ? expected - received : 0;
    worst_p99 = std::max(worst_p99, l.value("p99", 1e9));
    std::printf("| %d | %llu / %llu | %.0f | %.0f | %.0f | %.1f | %.0f | %llu |\n", r["robot"].get<int>(),
                static_cast<unsigned long long>(received), static_cast<unsigned long long>(expected),
                l.value("p50", 0.0), l.value("p99", 0.0), l.value("max", 0.0), p.value("mean", 0.0),
                p.value("p99", 0.0), static_cast<unsigned long long>(r["late_periods"].get<std::uint64_t>()));
  }
  const bool fits = ok && lost == 0 && worst_p99 < period_us;
  std::printf("\nworst p99 latency %.0f us (period %.0f us), %llu sets lost: %s\n", worst_p99, period_us,
              static_cast<unsigned long long>(lost), fits ? "fits" : "does NOT fit");
  if (!a.json_path.empty()) {
    std::ofstream(a.json_path) << json{{"robots", a.robots},  {"rate_hz", a.rate},         {"duration_s", a.duration},
                                       {"per_robot", robots}, {"worst_p99_us", worst_p99}, {"sets_lost", lost},
                                       {"fits", fits}}
                                      .dump(2)
                               << "\n";
  }
  return fits ? 0 : 1;
}
