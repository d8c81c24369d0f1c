// cfk-busload: bus load of a recorded cfk bus (candump -L log) by the codec's own frame-time
// arithmetic (cfk::proto::frame_time_ns), per control cycle and at given rates.
//
//   cfk-busload LOG [--nominal BPS] [--data BPS] [--rates HZ,HZ,...]
//
// Cycle traffic (SYNC, commands, states, sphere broadcasts) is counted per SYNC; heartbeats, EMCY
// and NMT are counted per second of the drives' clock (heartbeats every 100 ms per node). Prints
// JSON: frame counts, bits, the per-cycle bus time and the load at each rate, with no stuffing
// and with worst-case stuffing; and the classic frames' bit totals, which Debian 12's canbusload
// (classic frames only) can check.

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "linux/cli.hpp"
#include "proto/frames.hpp"

namespace {

using namespace cfk;

bool parse_line(const std::string& line, hal::CanFrame& f) {
  std::istringstream in(line);
  std::string stamp, iface, body;
  if (!(in >> stamp >> iface >> body)) return false;
  const auto hash = body.find('#');
  if (hash == std::string::npos) return false;
  const std::string id = body.substr(0, hash);
  std::string rest = body.substr(hash + 1);
  f = hal::CanFrame{};
  f.id = static_cast<std::uint32_t>(std::stoul(id, nullptr, 16));
  if (id.size() == 8) f.flags = static_cast<std::uint8_t>(f.flags | hal::kFrameExtended);
  if (!rest.empty() && rest[0] == '#') {
    const int flags = std::stoi(rest.substr(1, 1), nullptr, 16);
    f.flags = static_cast<std::uint8_t>(f.flags | hal::kFrameFd | ((flags & 1) != 0 ? hal::kFrameBrs : 0));
    rest = rest.substr(2);
  } else if (!rest.empty() && rest[0] == 'R') {
    f.flags = static_cast<std::uint8_t>(f.flags | hal::kFrameRtr);
    f.len = rest.size() > 1 ? static_cast<std::uint8_t>(std::stoi(rest.substr(1))) : 0;
    return true;
  }
  if (rest.size() % 2 != 0 || rest.size() > 128) return false;
  f.len = static_cast<std::uint8_t>(rest.size() / 2);
  for (std::size_t i = 0; i < f.len; ++i)
    f.data[i] = static_cast<std::uint8_t>(std::stoul(rest.substr(2 * i, 2), nullptr, 16));
  return true;
}

/// The kind of a frame by its identifier (firmware/DESIGN.md §4).
std::string kind_of(std::uint32_t id) {
  const auto in = [id](std::uint32_t base, int n) { return id > base && id <= base + static_cast<std::uint32_t>(n); };
  if (id == proto::kNmtId) return "nmt";
  if (id == proto::kSyncId) return "sync";
  if (id == proto::kTimeId) return "time";
  if (id == proto::kObstacleId) return "obstacles";
  if (in(proto::kEmcyBase, proto::kMaxNodes)) return "emcy";
  if (in(proto::kStateBase, proto::kMaxNodes)) return "state";
  if (in(proto::kCommandBase, proto::kMaxNodes)) return "command";
  if (id >= proto::kSphereBase && id < proto::kSphereBase + kMaxRobots) return "spheres";
  if (in(proto::kTargetBase, proto::kMaxNodes)) return "target";
  if (in(proto::kArmStatusBase, proto::kMaxNodes)) return "status";
  if (in(proto::kHeartbeatBase, proto::kMaxNodes)) return "heartbeat";
  return "other";
}

}  // namespace

constexpr const char* kProgram = "cfk-busload";
constexpr const char* kUsage =
    "usage: cfk-busload LOG [--nominal BPS] [--data BPS] [--rates HZ,HZ,...] [--help] [--version]\n";

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  double nominal = 1e6, data = 5e6;
  std::string rates_text = "100,1000";
  cli::Options options(argc, argv, 2, kProgram, kUsage);
  options.number("--nominal", nominal).number("--data", data).text("--rates", rates_text);
  if (const int rc = options.parse(); rc >= 0) return rc;
  std::vector<double> rates;
  std::stringstream ss(rates_text);
  for (std::string r; std::getline(ss, r, ',');) {
    char* end = nullptr;
    const double hz = std::strtod(r.c_str(), &end);
    if (r.empty() || *end != '\0' || !(hz > 0.0 && hz < 1e9)) {
      return cli::usage_error(kProgram, kUsage, "option '--rates': '" + r + "' is not a rate in Hz");
    }
    rates.push_back(hz);
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::fprintf(stderr, "cfk-busload: error: cannot open %s\n", argv[1]);
    return 1;
  }
  long frames = 0, syncs = 0, heartbeats = 0, classic = 0, unparsed = 0;
  double cycle_ns[2] = {0, 0}, periodic_ns[2] = {0, 0};
  double classic_bits[2] = {0, 0};  // nominal-rate bits of the classic frames: no stuffing, worst case
  std::vector<int> nodes_seen(proto::kMaxNodes + 1, 0);
  std::map<std::string, double> kind_ns;  // bus time by kind of frame, no stuffing
  std::string line;
  while (std::getline(in, line)) {
    hal::CanFrame f;
    if (!parse_line(line, f)) {
      unparsed += !line.empty();
      continue;
    }
    ++frames;
    const std::uint32_t id = hal::standard_id(f);
    // Periodic: at a rate of its own, not the control rate (the tracker's lists, heartbeats, EMCY, NMT).
    const bool periodic = id == proto::kNmtId || id == proto::kObstacleId ||
                          (id > proto::kEmcyBase && id <= proto::kEmcyBase + proto::kMaxNodes) ||
                          (id > proto::kHeartbeatBase && id <= proto::kHeartbeatBase + proto::kMaxNodes);
    kind_ns[kind_of(id)] += proto::frame_time_ns(f, nominal, data, false);
    if (id == proto::kSyncId) ++syncs;
    if (id > proto::kHeartbeatBase && id <= proto::kHeartbeatBase + proto::kMaxNodes) {
      ++heartbeats;
      nodes_seen[id - proto::kHeartbeatBase] = 1;
    }
    for (int w = 0; w < 2; ++w) {
      const double t = proto::frame_time_ns(f, nominal, data, w == 1);
      (periodic ? periodic_ns : cycle_ns)[w] += t;
      if ((f.flags & hal::kFrameFd) == 0U) classic_bits[w] += t * nominal / 1e9;
    }
    classic += (f.flags & hal::kFrameFd) == 0U;
  }
  if (syncs == 0) {
    std::fprintf(stderr, "cfk-busload: error: no SYNC in %s: not a cfk bus log\n", argv[1]);
    return 1;
  }
  int nodes = 0;
  for (int n : nodes_seen) nodes += n;
  // The drives' clock ran one period per SYNC; heartbeats come every 100 ms per node.
  const double drive_seconds = nodes > 0 ? 0.1 * static_cast<double>(heartbeats) / nodes : 0.0;
  nlohmann::json out;
  out["log"] = argv[1];
  out["nominal_bps"] = nominal;
  out["data_bps"] = data;
  out["frames"] = frames;
  out["unparsed_lines"] = unparsed;
  out["cycles"] = syncs;
  out["classic_frames"] = classic;
  out["classic_bits"] = {{"no_stuffing", classic_bits[0]}, {"worst_case", classic_bits[1]}};
  nlohmann::json kinds = nlohmann::json::object();
  for (const auto& [kind, ns] : kind_ns) kinds[kind] = ns / static_cast<double>(syncs) / 1e3;
  out["us_per_cycle_by_kind"] = kinds;  // no stuffing, averaged over the log's cycles
  const char* names[2] = {"no_stuffing", "worst_case"};
  for (int w = 0; w < 2; ++w) {
    const double per_cycle = cycle_ns[w] / static_cast<double>(syncs);
    const double per_second = drive_seconds > 0.0 ? periodic_ns[w] / drive_seconds : 0.0;
    nlohmann::json load = nlohmann::json::object();
    for (double r : rates) load[std::to_string(static_cast<int>(r)) + "_hz"] = (per_cycle * r + per_second) / 1e9;
    out[names[w]] = {{"cycle_us", per_cycle / 1e3}, {"periodic_us_per_s", per_second / 1e3}, {"load", load}};
  }
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
