// The golden workload: a recorded stretch of the two-arm pick and place (controller inputs of
// 300 cycles, workload_format.hpp) run through Controller::step, printing every cycle's
// setpoints bit for bit and its cost. The same source runs on the host (cost 0, the workload read
// from a file) and on the Cortex-M7 image under QEMU (cost in SysTick ticks, the workload linked
// in); the parity test compares the setpoints, the timing test the costs. Built with CFK_CALLGRIND
// it brackets each step with callgrind's client requests (tools/bench cycles).
//
// Output lines:
//   calibrate INSTRUCTIONS TICKS        (M7) a loop of known length: instructions per tick
//   unit ik_iteration|fk|vo|neighbour_test|qp_iteration TICKS   (M7) measured unit costs (max over repeats)
//   budget TICKS                        (M7) worst_case_work() of the workload x unit costs
//   setpoints K <16 hex digits per double: q_cmd then qd_cmd, per arm>   (not with CFK_QUIET_SETPOINTS)
//   cost K TICKS
//   summary cycles N max TICKS min TICKS stack BYTES

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "collision/rvo.hpp"
#include "control/controller.hpp"
#include "workload_format.hpp"

#if defined(CFK_TARGET_M7)
#include "cortex_m7/board.hpp"
extern "C" const std::uint8_t cfk_workload_begin[];
extern "C" const std::uint8_t cfk_workload_end[];
#else
#include <fstream>
#include <iterator>
#include <vector>
#endif
#if defined(CFK_CALLGRIND)
#include <valgrind/callgrind.h>
#endif

namespace {

using namespace cfk;

std::uint64_t now() noexcept {
#if defined(CFK_TARGET_M7)
  return hal::m7::ticks();
#else
  return 0;
#endif
}

void print_hex(double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  std::printf(" %016llx", static_cast<unsigned long long>(bits));
}

control::Controller g_controller;  // static storage: the cycle's state stays off the stack
control::Inputs g_inputs;
control::Outputs g_outputs;

#if defined(CFK_TARGET_M7)
/// Unit costs for the budget: the most expensive of a few repeats of each unit operation.
struct UnitCosts {
  std::uint64_t ik_iteration = 0, fk = 0, vo = 0, neighbour_test = 0, qp_iteration = 0, evasion_search = 0;
};

control::CycleSpheres g_cycle;  // static storage, as the controller's
control::Neighbours g_neighbours;

void keep_max(std::uint64_t& unit, std::uint64_t cost) {
  if (cost > unit) unit = cost;
}

UnitCosts measure_units(const control::CellModel& model) {
  UnitCosts u;
  const ArmModel& m = model.arm(0);
  ArmData d;
  JointVector q = joint_midpoint(m);
  for (int r = 0; r < 8; ++r) {
    q(r % kNumJoints) += 0.1;
    std::uint64_t t0 = now();
    forward_kinematics(m, d, q);
    std::uint64_t t1 = now();
    keep_max(u.fk, t1 - t0);
    // An unreachable target spends the whole IK budget; the cost per iteration is the average.
    ik::Options opt;
    opt.max_iterations = 40;
    const ik::Target far{Eigen::Vector3d(3.0 + r, 0.0, 0.0), Eigen::Quaterniond::Identity()};
    t0 = now();
    const ik::Result res = ik::solve(m, far, q, opt);
    t1 = now();
    if (res.iterations > 0) keep_max(u.ik_iteration, (t1 - t0) / static_cast<std::uint64_t>(res.iterations));
    t0 = now();
    const VelocityObstacle vo = velocity_obstacle(Eigen::Vector3d(0.1 * r, 0, 0), 0.08, Eigen::Vector3d(0.5, 0.1, 0),
                                                  0.1, Eigen::Vector3d(-0.2, 0.05 * r, 0), 5.0, 0.01);
    t1 = now();
    (void)vo;
    keep_max(u.vo, t1 - t0);
    // The neighbour pass with every pair inside R_m (each one kept or compared with the kept ones).
    control::set_arm_spheres(model, 0, true, q, JointVector::Constant(0.3), g_cycle);
    g_cycle.others.clear();
    // Fast obstacles, so every test takes the anticipated path (its escape time and window).
    for (int k = 0; k < 24; ++k) {
      control::OtherSphere& o = *g_cycle.others.append();  // 24 of kMaxOtherSpheres
      o.sphere = control::Sphere{d.body[static_cast<unsigned>(k % kNumJoints)].p + Eigen::Vector3d(0.2, 0.01 * k, 0.1),
                                 0.1, Eigen::Vector3d(-2.0, 0, 0)};
      o.speed_mps = 2.0;
      o.source = control::SphereSource::kObstacle;
      o.index = static_cast<std::int16_t>(k);
    }
    t0 = now();
    control::gather_neighbours(model, g_cycle, 0, control::lookahead(model.parameters()), g_neighbours);
    t1 = now();
    if (g_neighbours.tested > 0)
      keep_max(u.neighbour_test, (t1 - t0) / static_cast<std::uint64_t>(g_neighbours.tested));
    // An evasion search over those neighbours, every manoeuvre run (one under way).
    control::Threat threat;
    threat.valid = true;
    threat.sphere = g_neighbours.items.size() > 0 ? g_neighbours.items[0].sphere : 0;
    threat.time_to_contact_s = 0.4;
    const JointVector qd = JointVector::Constant(0.2 + 0.01 * r);
    control::Commitment under_way;
    under_way.active = true;
    under_way.manoeuvre = control::Manoeuvre::kAcross;
    under_way.target_radps = -qd;
    t0 = now();
    const control::Evasion ev = control::evade(model, g_cycle, 0, g_neighbours, threat, q, qd, qd * 0.01,
                                               JointVector::Constant(-0.03), JointVector::Constant(0.03), under_way);
    t1 = now();
    (void)ev;
    keep_max(u.evasion_search, t1 - t0);
    // A QP of the planner's shape with every row: the cost of a solve over its working-set changes.
    qp::Problem p;
    for (int i = 0; i < kNumJoints; ++i) {
      for (int j = 0; j < kNumJoints; ++j) p.H(i, j) = (i == j ? 1.2 : 0.2) + 0.05 * std::cos(i + j + r);
      p.g(i) = -0.01 * std::sin(i + r);
      p.lower(i) = -0.02;
      p.upper(i) = 0.02;
    }
    p.H(kNumJoints, kNumJoints) = 1e6;
    p.g(kNumJoints) = 1.0;
    p.lower(kNumJoints) = 0.0;
    p.rows = qp::kMaxRows;
    for (int k = 0; k < p.rows; ++k) {
      for (int j = 0; j < kNumJoints; ++j) p.a[static_cast<unsigned>(k)](j) = 50.0 * std::cos(1.3 * k + 0.7 * j + r);
      p.a[static_cast<unsigned>(k)](kNumJoints) = 1.0;
      p.b[static_cast<unsigned>(k)] = 0.2 + 0.01 * k;
    }
    t0 = now();
    const qp::Solution sol = qp::solve(p);
    t1 = now();
    keep_max(u.qp_iteration, (t1 - t0) / static_cast<std::uint64_t>(sol.iterations + 1));
  }
  return u;
}

/// Instructions per SysTick tick under -icount: time a loop of a known instruction count.
void calibrate() {
  constexpr std::uint32_t kLoops = 1000000;
  const std::uint64_t t0 = now();
  std::uint32_t n = kLoops;
  __asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n) : : "cc");  // 2 instructions a loop
  const std::uint64_t t1 = now();
  std::printf("calibrate %lu %llu\n", static_cast<unsigned long>(2 * kLoops), static_cast<unsigned long long>(t1 - t0));
}
#endif

int run(const std::uint8_t* data, std::size_t size) {
  workload::Reader r(data, size);
  workload::Header h;
  control::Setup setup;
  if (!workload::read_setup(r, h, setup)) {
    std::printf("error: malformed workload (%u bytes)\n", static_cast<unsigned>(size));
    return 1;
  }
  if (g_controller.configure(setup) != control::SetupStatus::kOk) {
    std::printf("error: the controller refused the workload's setup\n");
    return 1;
  }
  const int arms = g_controller.num_arms();
#if defined(CFK_TARGET_M7)
  calibrate();
  const UnitCosts u = measure_units(g_controller.model());
  std::printf(
      "unit ik_iteration %llu\nunit fk %llu\nunit vo %llu\nunit neighbour_test %llu\nunit qp_iteration %llu\n"
      "unit evasion_search %llu\n",
      static_cast<unsigned long long>(u.ik_iteration), static_cast<unsigned long long>(u.fk),
      static_cast<unsigned long long>(u.vo), static_cast<unsigned long long>(u.neighbour_test),
      static_cast<unsigned long long>(u.qp_iteration), static_cast<unsigned long long>(u.evasion_search));
  const control::Parameters& p = setup.parameters;
  // The formula's spheres per arm: the cell's largest arm set; its base-fixed spheres: every robot's.
  int spheres = 0, statics = 0;
  for (int a = 0; a < arms; ++a) spheres = std::max(spheres, g_controller.model().num_arm_spheres(a));
  for (int k = 0; k < setup.num_robots; ++k) {
    const RobotModelTables& t = robot_model(setup.robot_type[static_cast<std::size_t>(k)]);
    statics += (p.spheres == control::SphereModel::kTight ? *t.tight_spheres : *t.paper_spheres).num_static_spheres;
  }
  const control::CycleWork w =
      control::worst_case_work(arms, p.particles, p.pso_iterations, p.ik_iterations, spheres,
                               static_cast<int>(h.obstacles), statics, p.planner == control::Planner::kCfk);
  const std::uint64_t budget = static_cast<std::uint64_t>(w.ik_iterations) * u.ik_iteration +
                               static_cast<std::uint64_t>(w.fk) * u.fk +
                               static_cast<std::uint64_t>(w.velocity_obstacles) * u.vo +
                               static_cast<std::uint64_t>(w.neighbour_tests) * u.neighbour_test +
                               static_cast<std::uint64_t>(w.qp_iterations) * u.qp_iteration +
                               static_cast<std::uint64_t>(w.evasion_searches) * u.evasion_search;
  std::printf(
      "work ik_iterations %ld fk %ld vo %ld neighbour_tests %ld qp_iterations %ld evasion_searches %ld\nbudget %llu\n",
      w.ik_iterations, w.fk, w.velocity_obstacles, w.neighbour_tests, w.qp_iterations, w.evasion_searches,
      static_cast<unsigned long long>(budget));
#endif
  std::uint64_t max_cost = 0, min_cost = ~std::uint64_t{0};
  for (std::uint32_t k = 0; k < h.cycles; ++k) {
    if (!workload::read_cycle(r, h, g_inputs)) {
      std::printf("error: workload ends at cycle %lu of %lu\n", static_cast<unsigned long>(k),
                  static_cast<unsigned long>(h.cycles));
      return 1;
    }
    const std::uint64_t t0 = now();
#if defined(CFK_CALLGRIND)
    CALLGRIND_TOGGLE_COLLECT;  // count exactly the step: one dump per cycle
    g_controller.step(g_inputs, g_outputs);
    CALLGRIND_TOGGLE_COLLECT;
    CALLGRIND_DUMP_STATS;
#else
    g_controller.step(g_inputs, g_outputs);
#endif
    const std::uint64_t cost = now() - t0;
    if (cost > max_cost) max_cost = cost;
    if (cost < min_cost) min_cost = cost;
#if !defined(CFK_QUIET_SETPOINTS)
    std::printf("setpoints %lu", static_cast<unsigned long>(k));
    for (int a = 0; a < arms; ++a) {
      const auto& out = g_outputs.arms[static_cast<std::size_t>(a)];
      for (int j = 0; j < kNumJoints; ++j) print_hex(out.q_cmd_rad(j));
      for (int j = 0; j < kNumJoints; ++j) print_hex(out.qd_cmd_radps(j));
    }
    std::printf("\n");
#endif
    std::printf("cost %lu %llu\n", static_cast<unsigned long>(k), static_cast<unsigned long long>(cost));
  }
#if defined(CFK_TARGET_M7)
  const std::size_t stack = hal::m7::stack_used_bytes();
#else
  const std::size_t stack = 0;
#endif
  std::printf("summary cycles %lu max %llu min %llu stack %lu\n", static_cast<unsigned long>(h.cycles),
              static_cast<unsigned long long>(max_cost), static_cast<unsigned long long>(min_cost),
              static_cast<unsigned long>(stack));
  return 0;
}

}  // namespace

#if defined(CFK_TARGET_M7)
int main() {
  // newlib would malloc stdout's buffer on first use; this image has no heap (_sbrk traps).
  static char stdout_buffer[512];
  std::setvbuf(stdout, stdout_buffer, _IOLBF, sizeof stdout_buffer);
  hal::m7::start_ticks();
  return run(cfk_workload_begin, static_cast<std::size_t>(cfk_workload_end - cfk_workload_begin));
}
#else
int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: cfk-golden-host WORKLOAD.bin\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  const std::vector<std::uint8_t> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (data.empty()) {
    std::fprintf(stderr, "cfk-golden-host: error: cannot read %s\n", argv[1]);
    return 1;
  }
  return run(data.data(), data.size());
}
#endif
