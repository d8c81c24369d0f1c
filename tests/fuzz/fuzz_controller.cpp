// libFuzzer targets controller_cfk and controller_paper (this file built twice, CFK_FUZZ_PAPER 0 or
// 1): arbitrary inputs into a configured Controller, cycle after cycle. The first byte picks the
// setup: for the cfk planner one or two Baxters; for the paper planner one Baxter and a swarm of
// 1-2 particles, 0-1 iterations and 2-9 IK iterations a particle (the same code paths as Table I's
// 3 x 3 x 40 at a twentieth of the cost: at full size a cycle takes ~90 ms under ASan + UBSan and no
// campaign reaches 10^6 inputs). Then each
// cycle reads every arm's joints and velocities, its target, the obstacles and the peer spheres,
// each value either in a plausible range or one of NaN, +-Inf, +-1e300, 1e-300, just beyond the
// range. Invariants, every cycle and arm the controller plans:
//   - every command finite and within the joint limits;
//   - a reading with finite joints: the command within one period's travel (velocity limit x
//     period) of those joints (clamped to the limits); a reading with NaN/Inf: the last command
//     repeated at rest;
//   - the status names any input fault (kInvalidInput exactly when input_fault is not kNone), and
//     a fault this target sees on its own (non-finite joints, a bad obstacle or peer sphere, a
//     non-finite or non-unit target) is reported;
//   - nothing allocates (ASan's malloc hook counts every allocation inside step()).
#include <sanitizer/allocator_interface.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "control/controller.hpp"
#include "control/input_checks.hpp"
#include "generated/baxter_model.hpp"
#include "require.hpp"

using namespace cfk;
using control::ArmStatus;
using control::InputFault;

namespace {

// Per thread: the hooks see every thread's allocations, and libFuzzer's own threads (its RSS
// watcher starting up as the first inputs run) allocate while step() runs on this one (a fresh
// clone's ctest run aborted on its second input that way).
thread_local bool g_counting = false;
std::uint64_t g_allocations = 0;
void on_malloc(const volatile void*, std::size_t) {
  if (g_counting) ++g_allocations;
}
void on_free(const volatile void*) {}

/// The input bytes as values; past the end every read is 0 (a plausible value).
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  [[nodiscard]] bool done() const { return at_ >= size_; }
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  /// In [lo, hi] (65536 steps), or, for 16 of 256 class bytes, a value no sensor should give.
  double value(double lo, double hi) {
    const std::uint8_t kind = byte();
    const double u = static_cast<double>(byte() | (byte() << 8U)) / 65535.0;
    switch (kind) {
      case 0xF0:
        return std::numeric_limits<double>::quiet_NaN();
      case 0xF1:
        return std::numeric_limits<double>::infinity();
      case 0xF2:
        return -std::numeric_limits<double>::infinity();
      case 0xF3:
        return 1e300;
      case 0xF4:
        return -1e300;
      case 0xF5:
        return 1e-300;
      case 0xF6:
        return hi + (hi - lo) * u;  // beyond the range
      case 0xF7:
        return lo - (hi - lo) * u;
      case 0xF8:
        return std::numeric_limits<double>::max();
      case 0xF9:
        return std::numeric_limits<double>::denorm_min();
      default:
        return lo + (hi - lo) * u;
    }
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

bool sphere_ok(const control::Sphere& s) {
  return s.center_m.allFinite() && s.velocity_mps.allFinite() && std::isfinite(s.radius_m) && s.radius_m > 0.0 &&
         s.radius_m <= control::kMaxObstacleRadius_m && s.velocity_mps.norm() <= control::kMaxObstacleSpeed_mps;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static control::Controller controller;  // large: not on the stack
  static control::Inputs in;
  static control::Outputs out;
  Bytes b(data, size);
  control::Setup setup;
  const std::uint8_t pick = b.byte();
#if CFK_FUZZ_PAPER
  setup.parameters.planner = control::Planner::kPaper;
  setup.parameters.particles = 1 + (pick & 1U);
  setup.parameters.pso_iterations = (pick >> 1U) & 1U;
  setup.parameters.ik_iterations = 2 + static_cast<int>((pick >> 2U) & 7U);
  const std::uint8_t cycle_bits = static_cast<std::uint8_t>(pick >> 5U);
#else
  setup.parameters.planner = control::Planner::kCfk;
  setup.num_robots = (pick & 1U) != 0U ? 2 : 1;
  setup.robot_base[1].p = Eigen::Vector3d(1.6, 0.0, 0.0);
  setup.robot_base[1].R = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::uint8_t cycle_bits = static_cast<std::uint8_t>(pick >> 4U);
#endif
  require(controller.configure(setup) == control::SetupStatus::kOk);
  const double dt = setup.parameters.period_s;
  const int arms = controller.num_arms();
  std::array<JointVector, kMaxArms> last_cmd{};
  std::array<bool, kMaxArms> have_last{};

  // 1 to 4 cycles per input: a short history (a repeated command needs one before it), and more
  // inputs, each from a fresh configure.
  const int cycles = 1 + cycle_bits % 4;
  for (int cycle = 0; cycle < cycles && !b.done(); ++cycle) {
    in = control::Inputs{};
    bool world_bad = false;
    for (int a = 0; a < arms; ++a) {
      control::ArmInput& arm = in.arms[static_cast<unsigned>(a)];
      const ArmModel& m = controller.arm_model(a);
      for (int j = 0; j < kNumJoints; ++j) {
        arm.q_rad(j) = b.value(m.lower_rad(j) - 0.3, m.upper_rad(j) + 0.3);
        arm.qd_radps(j) = b.value(-m.velocity_limit_radps(j), m.velocity_limit_radps(j));
      }
      arm.has_target = (b.byte() & 1U) != 0U;
      const Eigen::Vector3d shoulder = (m.mount * m.origin[0]).p;
      for (int k = 0; k < 3; ++k) arm.target.position_m(k) = shoulder(k) + b.value(-1.4, 1.4);
      Eigen::Vector4d q;
      for (int k = 0; k < 4; ++k) q(k) = b.value(-1.0, 1.0);
      if ((b.byte() & 3U) != 0U && q.allFinite() && q.norm() > 1e-6) q.normalize();  // mostly unit
      arm.target.orientation = Eigen::Quaterniond(q(3), q(0), q(1), q(2));
    }
    const int obstacles = b.byte() % (kMaxObstacles + 1);
    for (int o = 0; o < obstacles; ++o) {
      control::Obstacle ob;
      for (int k = 0; k < 3; ++k) ob.center_m(k) = b.value(-1.5, 2.5);
      ob.radius_m = b.value(0.0, 0.4);
      for (int k = 0; k < 3; ++k) ob.velocity_mps(k) = b.value(-3.0, 3.0);
      world_bad = world_bad || !sphere_ok(ob);
      require(in.obstacles.push_back(ob));
    }
    const int peers = b.byte() % 5;
    for (int k = 0; k < peers; ++k) {
      control::PeerSphere ps;
      for (int i = 0; i < 3; ++i) ps.center_m(i) = b.value(-1.5, 2.5);
      ps.radius_m = b.value(0.0, 0.3);
      for (int i = 0; i < 3; ++i) ps.velocity_mps(i) = b.value(-2.0, 2.0);
      ps.reciprocal = (b.byte() & 1U) != 0U;
      world_bad = world_bad || !sphere_ok(ps);
      require(in.peer_spheres.push_back(ps));
    }

    g_allocations = 0;
    g_counting = true;
    controller.step(in, out);
    g_counting = false;
    require(g_allocations == 0);

    for (int a = 0; a < arms; ++a) {
      const auto ua = static_cast<unsigned>(a);
      const control::ArmInput& arm = in.arms[ua];
      const control::ArmOutput& o = out.arms[ua];
      const ArmModel& m = controller.arm_model(a);
      require(o.q_cmd_rad.allFinite() && o.qd_cmd_radps.allFinite());
      require((o.q_cmd_rad - m.lower_rad).minCoeff() >= 0.0 && (m.upper_rad - o.q_cmd_rad).minCoeff() >= 0.0);
      require((o.status == ArmStatus::kInvalidInput) == (o.diagnostics.input_fault != InputFault::kNone));
      const bool joints_ok = arm.q_rad.allFinite() && arm.qd_radps.allFinite();
      if (joints_ok) {
        const JointVector q = arm.q_rad.cwiseMax(m.lower_rad).cwiseMin(m.upper_rad);
        const JointVector travel = (o.q_cmd_rad - q).cwiseAbs();
        for (int j = 0; j < kNumJoints; ++j)
          require(travel(j) <= m.velocity_limit_radps(j) * dt * (1.0 + 1e-9) + 1e-12);
        last_cmd[ua] = o.q_cmd_rad;
        have_last[ua] = true;
      } else {
        require(o.status == ArmStatus::kInvalidInput && o.diagnostics.input_fault == InputFault::kNonFiniteJoints);
        require(o.qd_cmd_radps.isZero());
        if (have_last[ua]) require(o.q_cmd_rad == last_cmd[ua]);
        continue;
      }
      if (world_bad) require(o.status == ArmStatus::kInvalidInput);
      if (arm.has_target && !ik::valid_target(arm.target)) require(o.status == ArmStatus::kInvalidInput);
    }
  }
  return 0;
}
