#pragma once

#include <cstdint>
#include <cstring>

#include "control/controller.hpp"

/// The golden workload: a controller setup and a recorded sequence of controller inputs, as a flat
/// little-endian byte stream of u32 and f64 (no padding, no allocation), so the host and the
/// Cortex-M7 image read the very same bytes. Written by cfk-record-workload, read by the golden
/// workload program on every target.
///
///   "CFKW" u32 version, u32 cycles, u32 robots, u32 obstacles
///   parameters (see write_parameters), robots x (R row-major 9 f64, p 3 f64)
///   cycles x (arms x (q 7, qd 7, has_target, target p 3, target q xyzw 4), obstacles x (c 3, r, v 3))

namespace cfk::workload {

inline constexpr std::uint32_t kMagic = 0x574B4643;  // "CFKW"
inline constexpr std::uint32_t kVersion = 1;

/// Sequential reader over the byte stream; every read is bounds-checked.
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}
  [[nodiscard]] bool ok() const noexcept { return ok_; }
  std::uint32_t u32() noexcept {
    std::uint32_t v = 0;
    take(&v, sizeof v);
    return v;
  }
  double f64() noexcept {
    double v = 0.0;
    take(&v, sizeof v);
    return v;
  }
  template <typename Vec>
  void vec(Vec& v, int n) noexcept {
    for (int i = 0; i < n; ++i) v(i) = f64();
  }

 private:
  void take(void* out, std::size_t n) noexcept {
    if (!ok_ || at_ + n > size_) {
      ok_ = false;
      return;
    }
    std::memcpy(out, data_ + at_, n);  // both targets are little-endian
    at_ += n;
  }
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
  bool ok_ = true;
};

struct Header {
  std::uint32_t cycles = 0, robots = 0, obstacles = 0;
};

/// Reads the header, the setup; leaves `r` at the first cycle. False on a malformed stream.
inline bool read_setup(Reader& r, Header& h, control::Setup& setup) noexcept {
  if (r.u32() != kMagic || r.u32() != kVersion) return false;
  h.cycles = r.u32();
  h.robots = r.u32();
  h.obstacles = r.u32();
  if (!r.ok() || h.robots < 1 || h.robots > kMaxRobots || h.obstacles > kMaxObstacles) return false;
  control::Parameters& p = setup.parameters;
  p.planner = static_cast<control::Planner>(r.u32());
  p.spheres = static_cast<control::SphereModel>(r.u32());
  p.period_s = r.f64();
  p.tau_s = r.f64();
  p.particles = static_cast<int>(r.u32());
  p.pso_iterations = static_cast<int>(r.u32());
  p.alpha = r.f64();
  p.beta = r.f64();
  r.vec(p.lambda, kNumJoints);
  p.epsilon_mps = r.f64();
  p.margin_m = r.f64();
  p.c1 = r.f64();
  p.c2 = r.f64();
  p.seed_spread_rad = r.f64();
  p.acceleration_limit_radps2 = r.f64();
  p.ik_iterations = static_cast<int>(r.u32());
  p.tracking_weight = r.f64();
  const std::uint32_t lo = r.u32(), hi = r.u32();
  p.random_seed = (static_cast<std::uint64_t>(hi) << 32U) | lo;
  setup.num_robots = static_cast<int>(h.robots);
  for (std::uint32_t k = 0; k < h.robots; ++k) {
    Pose& base = setup.robot_base[k];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) base.R(i, j) = r.f64();
    }
    r.vec(base.p, 3);
  }
  return r.ok();
}

/// Reads one cycle's inputs.
inline bool read_cycle(Reader& r, const Header& h, control::Inputs& in) noexcept {
  const int arms = static_cast<int>(h.robots) * kArmsPerRobot;
  for (int a = 0; a < arms; ++a) {
    control::ArmInput& arm = in.arms[static_cast<std::size_t>(a)];
    r.vec(arm.q_rad, kNumJoints);
    r.vec(arm.qd_radps, kNumJoints);
    arm.has_target = r.u32() != 0;
    r.vec(arm.target.position_m, 3);
    const double x = r.f64(), y = r.f64(), z = r.f64(), w = r.f64();
    arm.target.orientation = Eigen::Quaterniond(w, x, y, z);
  }
  in.num_obstacles = static_cast<int>(h.obstacles);
  for (std::uint32_t o = 0; o < h.obstacles; ++o) {
    control::Obstacle& ob = in.obstacles[o];
    r.vec(ob.center_m, 3);
    ob.radius_m = r.f64();
    r.vec(ob.velocity_mps, 3);
  }
  return r.ok();
}

}  // namespace cfk::workload
