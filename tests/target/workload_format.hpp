#pragma once

#include <cstdint>
#include <cstring>
#include <initializer_list>

#include "control/controller.hpp"

/// The golden workload: a controller setup and a recorded sequence of controller inputs, as a flat
/// little-endian byte stream of u32 and f64 (no padding, no allocation), so the host and the
/// Cortex-M7 image read the very same bytes. Written by cfk-record-workload, read by the golden
/// workload program on every target.
///
///   "CFKW" u32 version, u32 cycles, u32 robots, u32 obstacles
///   parameters (see parameter_fields), robots x (type u32, R row-major 9 f64, p 3 f64)
///   cycles x (arms x (q 7, qd 7, has_target, target p 3, target q xyzw 4), obstacles x (c 3, r, v 3))

namespace cfk::workload {

inline constexpr std::uint32_t kMagic = 0x574B4643;  // "CFKW"
inline constexpr std::uint32_t kVersion = 5;         // 5: each robot's type (4: the cfk planner's station keeping)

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

/// Every field of the parameters in the stream's order, for the reader and the writer alike:
/// `f64(double&)` and `u32(std::uint32_t&)` read into or write from each (the enums travel as u32).
template <typename F64, typename U32>
void parameter_fields(control::Parameters& p, std::uint32_t& planner, std::uint32_t& spheres, F64 f64, U32 u32) {
  auto integer = [&u32](int& v) {
    auto x = static_cast<std::uint32_t>(v);
    u32(x);
    v = static_cast<int>(x);
  };
  u32(planner);
  u32(spheres);
  f64(p.period_s);
  f64(p.tau_s);
  integer(p.particles);
  integer(p.pso_iterations);
  f64(p.alpha);
  f64(p.beta);
  for (int i = 0; i < kNumJoints; ++i) f64(p.lambda(i));
  f64(p.epsilon_mps);
  f64(p.margin_m);
  f64(p.c1);
  f64(p.c2);
  f64(p.seed_spread_rad);
  f64(p.acceleration_limit_radps2);
  integer(p.ik_iterations);
  auto lo = static_cast<std::uint32_t>(p.random_seed & 0xFFFFFFFFU),
       hi = static_cast<std::uint32_t>(p.random_seed >> 32U);
  u32(lo);
  u32(hi);
  p.random_seed = (static_cast<std::uint64_t>(hi) << 32U) | lo;
  control::CfkParameters& c = p.cfk;
  // Every field of CfkParameters is a double and is listed here: a field added there and not here fails this.
  static_assert(sizeof(control::CfkParameters) == 28 * sizeof(double),
                "workload_format: list every CfkParameters field");
  for (double* v : {&c.tau_s,
                    &c.margin_m,
                    &c.orca_rate,
                    &c.orientation_weight_m,
                    &c.smoothness_weight,
                    &c.jerk_limit_radps3,
                    &c.acceleration_margin_radps2,
                    &c.deviation_weight,
                    &c.reference_damping,
                    &c.slack_weight,
                    &c.slack_linear,
                    &c.convergence_time_s,
                    &c.task_speed_mps,
                    &c.task_acceleration_mps2,
                    &c.task_rate_radps,
                    &c.task_angular_acceleration_radps2,
                    &c.stall_time_s,
                    &c.escape_rate_radps,
                    &c.escape_time_s,
                    &c.clearance_distance_m,
                    &c.clearance_rate_radps,
                    &c.anticipation,
                    &c.max_tau_s,
                    &c.escape_acceleration_share,
                    &c.evasion_horizon_s,
                    &c.evasion_gain_m,
                    &c.station_rate_radps,
                    &c.station_gain}) {
    f64(*v);
  }
}

struct Header {
  std::uint32_t cycles = 0, robots = 0, obstacles = 0;
  int arms = 0;  ///< the cell's arms, from the robots' types
};

/// Reads the header, the setup; leaves `r` at the first cycle. False on a malformed stream.
inline bool read_setup(Reader& r, Header& h, control::Setup& setup) noexcept {
  if (r.u32() != kMagic || r.u32() != kVersion) return false;
  h.cycles = r.u32();
  h.robots = r.u32();
  h.obstacles = r.u32();
  if (!r.ok() || h.robots < 1 || h.robots > kMaxRobots || h.obstacles > kMaxObstacles) return false;
  std::uint32_t planner = 0, spheres = 0;
  parameter_fields(
      setup.parameters, planner, spheres, [&r](double& v) { v = r.f64(); }, [&r](std::uint32_t& v) { v = r.u32(); });
  setup.parameters.planner = static_cast<control::Planner>(planner);
  setup.parameters.spheres = static_cast<control::SphereModel>(spheres);
  setup.num_robots = static_cast<int>(h.robots);
  for (std::uint32_t k = 0; k < h.robots; ++k) {
    const std::uint32_t type = r.u32();
    if (type >= static_cast<std::uint32_t>(kNumRobotTypes)) return false;
    setup.robot_type[k] = static_cast<RobotType>(type);
    Pose& base = setup.robot_base[k];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) base.R(i, j) = r.f64();
    }
    r.vec(base.p, 3);
  }
  CellLayout layout;
  if (!make_cell_layout(setup.robot_type, setup.num_robots, layout)) return false;
  h.arms = layout.num_arms;
  return r.ok();
}

/// Reads one cycle's inputs.
inline bool read_cycle(Reader& r, const Header& h, control::Inputs& in) noexcept {
  for (int a = 0; a < h.arms; ++a) {
    control::ArmInput& arm = in.arms[static_cast<std::size_t>(a)];
    r.vec(arm.q_rad, kNumJoints);
    r.vec(arm.qd_radps, kNumJoints);
    arm.has_target = r.u32() != 0;
    r.vec(arm.target.position_m, 3);
    const double x = r.f64(), y = r.f64(), z = r.f64(), w = r.f64();
    arm.target.orientation = Eigen::Quaterniond(w, x, y, z);
  }
  if (!in.obstacles.resize(static_cast<int>(h.obstacles))) return false;  // the header check bounds it
  for (control::Obstacle& ob : in.obstacles) {
    r.vec(ob.center_m, 3);
    ob.radius_m = r.f64();
    r.vec(ob.velocity_mps, 3);
  }
  return r.ok();
}

}  // namespace cfk::workload
