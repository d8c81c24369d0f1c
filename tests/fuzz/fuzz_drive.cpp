// libFuzzer target: the drive node fed a sequence of frames and clock steps built from the input
// (valid commands with random positions, sequences and control bits, SYNCs, NMT, corrupted copies,
// silence). Invariants after every event: the setpoint is finite and within the joint limits; a
// new setpoint is never further than the drive's step bound from the previous one; counters never
// decrease.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "drive/drive_node.hpp"
#include "generated/baxter_model.hpp"
#include "require.hpp"

using namespace cfk;
using namespace cfk::proto;
using namespace cfk::drive;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static ArmModel model = [] {
    ArmModel m;
    if (make_arm_model(generated::kBaxter.arms[1], m) != ModelStatus::kOk) std::abort();
    return m;
  }();
  DriveConfig cfg;
  cfg.node = 2;
  DriveNode drive;
  drive.configure(cfg, model);
  const JointVector start = joint_midpoint(model);
  drive.boot(start, std::uint64_t{0});
  std::uint64_t t = 0;    // the drive's clock (ns)
  JointVector q = start;  // where the "arm" is: follows the setpoint
  std::uint32_t last_rejected = 0;
  for (std::size_t i = 0; i + 3 <= size; i += 3) {
    const std::uint8_t op = data[i], a = data[i + 1], b = data[i + 2];
    const JointVector before = drive.setpoint().q_to;
    CanFrame f;
    switch (op % 6) {
      case 0: {  // a command near (or far from) the current setpoint
        ArmCommand c;
        c.position_rad = drive.setpoint().q_to;
        c.position_rad(a % kNumJoints) += (static_cast<int>(b) - 128) * 1e-3;
        c.position_rad = c.position_rad.cwiseMax(model.lower_rad).cwiseMin(model.upper_rad);
        c.control = static_cast<std::uint8_t>(a >> 4U) & 0x07U;
        c.sequence = b;
        if (encode_command(2, c, f) == EncodeStatus::kOk) {
          if ((op & 0x80U) != 0U)
            f.data[a % kCommandLen] = static_cast<std::uint8_t>(f.data[a % kCommandLen] ^ (1U << (b % 8U)));
          drive.on_frame(f, t);
        }
        break;
      }
      case 1:
        encode_sync(static_cast<std::uint8_t>(b % 242), f);
        drive.on_frame(f, t);
        break;
      case 2:
        encode_nmt(Nmt{static_cast<NmtCommand>(a % 3 == 0 ? 0x01 : (a % 3 == 1 ? 0x80 : 0x81)),
                       static_cast<std::uint8_t>(b % 4)},
                   f);
        drive.on_frame(f, t);
        break;
      case 3:  // a period of motion: the arm reaches the setpoint (or is pushed off it)
        q = drive.setpoint().q_to;
        if ((a & 0x0FU) == 0U) q(b % kNumJoints) += 0.3;
        t += cfg.period_ns;
        drive.report(q, JointVector::Zero(), JointVector::Zero(), t);
        break;
      case 4:  // silence
        t += cfg.period_ns * (1U + a % 30U);
        drive.idle(t);
        break;
      default: {  // an arbitrary frame on one of the drive's ids
        f.id = (a & 1U) != 0U ? kCommandBase + 2 : (a & 2U) != 0U ? kSyncId : kNmtId;
        f.flags = static_cast<std::uint8_t>(b & 0x1FU);
        f.len = static_cast<std::uint8_t>(b % 65);
        for (std::size_t k = 0; k < f.len; ++k) f.data[k] = data[(i + k) % size];
        drive.on_frame(f, t);
      }
    }
    const Setpoint& sp = drive.setpoint();
    for (int j = 0; j < kNumJoints; ++j) {
      require(std::isfinite(sp.q_to(j)) && std::isfinite(sp.q_from(j)));
      require(sp.q_to(j) >= std::fmin(model.lower_rad(j), q(j)) - 1e-9 &&
              sp.q_to(j) <= std::fmax(model.upper_rad(j), q(j)) + 1e-9);
      // A new setpoint (from a command) is within the step bound of the last one, or a hold where the arm is.
      const double reach =
          cfg.step_factor * model.velocity_limit_radps(j) * hal::seconds_of(cfg.period_ns) + kPositionLsb_rad + 1e-9;
      require(std::fabs(sp.q_to(j) - before(j)) <= reach || std::fabs(sp.q_to(j) - q(j)) <= 1e-9);
    }
    require(drive.counters().rejected() >= last_rejected);
    last_rejected = drive.counters().rejected();
    CanFrame out;
    while (drive.pop(out)) {
    }
  }
  return 0;
}
