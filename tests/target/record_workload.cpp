// cfk-record-workload: runs a scenario through the kinematic episode (cfk-run's loop) and writes
// the controller setup and the inputs of cycles [FROM, FROM + N) in the golden-workload format
// (workload_format.hpp), for the Cortex-M7 image and its host twin.
//
//   cfk-record-workload SCENARIO OUT --from FROM --cycles N [--planner cfk|paper|none]
//   (N = 0: to the end of the scenario)

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "run/episode.hpp"
#include "scenario/scenario.hpp"
#include "workload_format.hpp"

namespace {

using namespace cfk;

struct Writer {
  std::vector<std::uint8_t> bytes;
  void u32(std::uint32_t v) { put(&v, sizeof v); }
  void f64(double v) { put(&v, sizeof v); }
  template <typename Vec>
  void vec(const Vec& v, int n) {
    for (int i = 0; i < n; ++i) f64(v(i));
  }
  void put(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes.insert(bytes.end(), b, b + n);
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: cfk-record-workload SCENARIO OUT --from FROM --cycles N\n");
    return 2;
  }
  int from = 0, cycles = 200;
  std::string planner;
  for (int i = 3; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--from") == 0)
      from = std::atoi(argv[i + 1]);
    else if (std::strcmp(argv[i], "--cycles") == 0)
      cycles = std::atoi(argv[i + 1]);
    else if (std::strcmp(argv[i], "--planner") == 0)
      planner = argv[i + 1];
  }
  sim::Scenario sc;
  try {
    sc = sim::load_scenario(argv[1]);
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-record-workload: error: %s\n", e.what());
    return 1;
  }
  if (!planner.empty() && !sim::apply_planner(planner, sc.parameters)) {
    std::fprintf(stderr, "cfk-record-workload: error: --planner must be cfk, paper or none\n");
    return 1;
  }
  const control::Parameters& p = sc.parameters;
  if (cycles <= 0) cycles = static_cast<int>(sc.duration_s / p.period_s + 0.5) - from;
  Writer w;
  w.u32(workload::kMagic);
  w.u32(workload::kVersion);
  w.u32(static_cast<std::uint32_t>(cycles));
  w.u32(static_cast<std::uint32_t>(sc.robots.size()));
  w.u32(static_cast<std::uint32_t>(sc.obstacles.size()));
  control::Parameters fields = p;
  auto planner_id = static_cast<std::uint32_t>(p.planner), spheres_id = static_cast<std::uint32_t>(p.spheres);
  workload::parameter_fields(
      fields, planner_id, spheres_id, [&w](double& v) { w.f64(v); }, [&w](std::uint32_t& v) { w.u32(v); });
  for (const auto& robot : sc.robots) {
    w.u32(static_cast<std::uint32_t>(robot.type));
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) w.f64(robot.base.R(i, j));
    }
    w.vec(robot.base.p, 3);
  }
  const int arms = sim::cell_layout(sc).num_arms;
  int recorded = 0;
  sim::EpisodeFiles files;
  files.on_inputs = [&](int k, const control::Inputs& in) {
    if (k < from || k >= from + cycles) return;
    for (int a = 0; a < arms; ++a) {
      const auto& arm = in.arms[static_cast<std::size_t>(a)];
      w.vec(arm.q_rad, kNumJoints);
      w.vec(arm.qd_radps, kNumJoints);
      w.u32(arm.has_target ? 1U : 0U);
      w.vec(arm.target.position_m, 3);
      w.f64(arm.target.orientation.x());
      w.f64(arm.target.orientation.y());
      w.f64(arm.target.orientation.z());
      w.f64(arm.target.orientation.w());
    }
    for (const control::Obstacle& ob : in.obstacles) {
      w.vec(ob.center_m, 3);
      w.f64(ob.radius_m);
      w.vec(ob.velocity_mps, 3);
    }
    ++recorded;
  };
  sim::run_episode(sc, files);
  if (recorded != cycles) {
    std::fprintf(stderr, "cfk-record-workload: error: the scenario has only %d cycles from %d\n", recorded, from);
    return 1;
  }
  std::FILE* f = std::fopen(argv[2], "wb");
  if (!f || std::fwrite(w.bytes.data(), 1, w.bytes.size(), f) != w.bytes.size()) {
    std::fprintf(stderr, "cfk-record-workload: error: cannot write %s\n", argv[2]);
    return 1;
  }
  std::fclose(f);
  std::printf("cfk-record-workload: %d cycles of %s from cycle %d, %zu bytes\n", cycles, sc.name.c_str(), from,
              w.bytes.size());
  return 0;
}
