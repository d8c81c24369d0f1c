#pragma once

#include <array>
#include <cstdint>

#include "hal/can_bus.hpp"
#include "model/model.hpp"
#include "proto/layout.hpp"

/// Encoding and decoding of every cfk frame (firmware/DESIGN.md §4). Decoders check, in this order, the
/// identifier, the format (classic/FD, no RTR, no extended id), the length, the CRC, reserved
/// values, value limits and last the sequence, and write nothing to their output unless the frame
/// is valid: a rejected frame can never be used by mistake.

namespace cfk::proto {

using hal::CanFrame;

enum class DecodeStatus : std::uint8_t {
  kOk,
  kWrongId,        ///< not the identifier this decoder reads
  kWrongFormat,    ///< classic on an FD identifier or FD on a classic one, RTR, extended id, error frame
  kWrongLength,    ///< payload length differs from the frame's definition
  kBadCrc,         ///< CRC-16/CCITT mismatch
  kReservedValue,  ///< a 16-bit signal holds 0x7FFF or -0x8000 (invalid)
  kOutOfLimits,    ///< a position, velocity or effort beyond the joint's limits, or a bad radius
  kBadField,       ///< a control byte, NMT command, SYNC counter, state or fragment not defined
  kDuplicate,      ///< sequence equal to the last accepted one
  kStale,          ///< sequence behind the last accepted one (reordered or replayed)
  kSequenceJump,   ///< sequence more than max_delta ahead (frames were lost)
};
inline constexpr int kNumDecodeStatus = 11;
[[nodiscard]] const char* to_string(DecodeStatus s) noexcept;

enum class EncodeStatus : std::uint8_t {
  kOk,
  kNonFinite,   ///< NaN or infinity: nothing is encoded
  kOutOfRange,  ///< the value does not fit the signal (or would hit a reserved value)
};

/// CRC-16/CCITT-FALSE: polynomial 0x1021, initial value `crc` (0xFFFF), no reflection, no final
/// xor ("123456789" gives 0x29B1).
[[nodiscard]] std::uint16_t crc16_ccitt(const std::uint8_t* data, int len, std::uint16_t crc = 0xFFFF) noexcept;
/// The frames' CRC: over the 11-bit identifier as two little-endian bytes, then `len` payload bytes.
[[nodiscard]] std::uint16_t frame_crc(std::uint32_t id, const std::uint8_t* data, int len) noexcept;

/// Sequence acceptance: a frame is accepted when (seq - last) mod 256 is in [1, max_delta];
/// before the first accepted frame (`has_last` false) any sequence is.
struct SequenceRule {
  bool has_last = false;
  std::uint8_t last = 0;
  std::uint8_t max_delta = 3;
};
[[nodiscard]] DecodeStatus check_sequence(const SequenceRule& rule, std::uint8_t seq) noexcept;

/// A joint's limits in signal counts (what the decoders compare against).
struct JointCounts {
  std::array<std::int32_t, kNumJoints> position_lo{};
  std::array<std::int32_t, kNumJoints> position_hi{};
  std::array<std::int32_t, kNumJoints> velocity_max{};
  std::array<std::int32_t, kNumJoints> effort_max{};
};
/// Limits of an arm in counts; a measured position may lie `slack_rad` beyond the URDF limits
/// (hard stops give a little), a commanded one may not (slack 0).
[[nodiscard]] JointCounts joint_counts(const ArmModel& model, double slack_rad, double velocity_factor) noexcept;

struct ArmCommand {
  JointVector position_rad = JointVector::Zero();
  JointVector velocity_radps = JointVector::Zero();
  std::uint8_t control = 0;   ///< ControlBit flags (mode 0: position)
  std::uint8_t sequence = 0;  ///< the control cycle's number mod 256
};

struct ArmState {
  JointVector position_rad = JointVector::Zero();
  JointVector velocity_radps = JointVector::Zero();
  JointVector effort_nm = JointVector::Zero();
  DriveState drive = DriveState::kDisabled;
  std::uint8_t fault_mask = 0;  ///< bit j: joint j caused the latched fault
  std::uint8_t applied = 0;     ///< sequence of the last command applied
  std::uint8_t counter = 0;     ///< the node's transmit counter (sequence of the state frames)
};

struct Emcy {
  EmcyCode code = EmcyCode::kNoError;
  std::uint8_t error_register = 0;
  std::uint8_t joint_mask = 0;
  std::uint32_t detail = 0;
};

struct Nmt {
  NmtCommand command = NmtCommand::kStart;
  std::uint8_t node = 0;  ///< 0: every node
};

/// One sphere of a broadcast (world frame).
struct BroadcastSphere {
  std::array<double, 3> center_m{};
  std::array<double, 3> velocity_mps{};
  double radius_m = 0.0;
};
/// One frame of a robot's sphere broadcast: up to kSpheresPerFrame spheres.
struct SphereFrame {
  std::uint8_t sequence = 0;
  std::uint8_t fragment = 0;        ///< 0..count-1
  std::uint8_t fragment_count = 1;  ///< 1..kMaxSphereFragments
  int num_spheres = 0;
  std::array<BroadcastSphere, kSpheresPerFrame> spheres{};
};

/// TIME (0x100): the SYNC that follows is control cycle `cycle`.
struct TimeFrame {
  std::uint64_t cycle = 0;  ///< at most kTimeCycleMax (40 bits)
  double period_s = 0.01;
};

/// One obstacle of the tracker's list: its sphere (the broadcast's layout) and the tracker's identity of
/// it (kNoTrack: none).
struct TrackedSphere {
  BroadcastSphere sphere{};
  std::uint8_t track = kNoTrack;
};

/// One frame of the tracker's obstacle list (world frame).
struct ObstacleFrame {
  std::uint8_t sequence = 0;
  std::uint8_t fragment = 0;        ///< 0..count-1
  std::uint8_t fragment_count = 1;  ///< 1..kMaxObstacleFragments
  int num_obstacles = 0;            ///< 0..kObstaclesPerFrame (0: the one frame of an empty list)
  std::uint8_t sync_counter = 1;    ///< the SYNC the measurement time refers to (1..kSyncCounterMax)
  double offset_s = 0.0;            ///< measurement time minus that SYNC's time (|offset| < 3.2 s)
  std::array<TrackedSphere, kObstaclesPerFrame> obstacles{};
};

/// A tool target for one arm (world frame), or hold.
struct TargetFrame {
  std::array<double, 3> position_m{};
  std::array<double, 4> quaternion{1.0, 0.0, 0.0, 0.0};  ///< w, x, y, z; unit length
  bool hold = false;
  std::uint8_t sequence = 0;
  double valid_for_s = 0.0;  ///< 0: a stream element (the controller's stale timeout applies)
};

/// What a controller reports about one arm.
struct StatusFrame {
  std::uint8_t planner = 0;          ///< control::ArmStatus
  std::uint8_t fault = 0;            ///< control::InputFault
  std::uint8_t flags = 0;            ///< kStatus* bits
  std::uint8_t target_sequence = 0;  ///< the last target accepted
  bool has_clearance = false;
  double clearance_m = 0.0;  ///< smallest gap to a neighbour, the planner's margin included (saturates at +-3.2 m)
  bool has_goal = false;
  double goal_distance_m = 0.0;  ///< saturates at 6.5 m
  double goal_angle_rad = 0.0;
  std::uint8_t counter = 0;
};

// Encoders: fill `frame` completely (id, format, length, payload, CRC) or return an error and
// leave it untouched. Commands and states: without a window a position beyond the 16 bits is out
// of range; with the sender's window of the arm (its joint_counts) one beyond the bits but within
// the window goes one turn round (layout.hpp), as the receiver, who knows the limits, reads it.
[[nodiscard]] EncodeStatus encode_command(int node, const ArmCommand& c, CanFrame& frame) noexcept;
[[nodiscard]] EncodeStatus encode_command(int node, const ArmCommand& c, const JointCounts& window,
                                          CanFrame& frame) noexcept;
[[nodiscard]] EncodeStatus encode_state(int node, const ArmState& s, CanFrame& frame) noexcept;
[[nodiscard]] EncodeStatus encode_state(int node, const ArmState& s, const JointCounts& window,
                                        CanFrame& frame) noexcept;
[[nodiscard]] EncodeStatus encode_sphere_frame(int robot, const SphereFrame& s, CanFrame& frame) noexcept;
[[nodiscard]] EncodeStatus encode_time(const TimeFrame& t, CanFrame& frame) noexcept;
[[nodiscard]] EncodeStatus encode_obstacle_frame(const ObstacleFrame& o, CanFrame& frame) noexcept;
[[nodiscard]] EncodeStatus encode_target(int node, const TargetFrame& t, CanFrame& frame) noexcept;
[[nodiscard]] EncodeStatus encode_arm_status(int node, const StatusFrame& s, CanFrame& frame) noexcept;
void encode_emcy(int node, const Emcy& e, CanFrame& frame) noexcept;
void encode_heartbeat(int node, NmtState state, CanFrame& frame) noexcept;
void encode_nmt(const Nmt& n, CanFrame& frame) noexcept;
void encode_sync(std::uint8_t counter, CanFrame& frame) noexcept;

// Decoders (see the file comment for the order of checks).
[[nodiscard]] DecodeStatus decode_command(const CanFrame& frame, int node, const JointCounts& limits,
                                          const SequenceRule& sequence, ArmCommand& out) noexcept;
[[nodiscard]] DecodeStatus decode_state(const CanFrame& frame, int node, const JointCounts& limits,
                                        const SequenceRule& counter, ArmState& out) noexcept;
[[nodiscard]] DecodeStatus decode_sphere_frame(const CanFrame& frame, int robot, const SequenceRule& sequence,
                                               SphereFrame& out) noexcept;
[[nodiscard]] DecodeStatus decode_time(const CanFrame& frame, TimeFrame& out) noexcept;
[[nodiscard]] DecodeStatus decode_obstacle_frame(const CanFrame& frame, const SequenceRule& sequence,
                                                 ObstacleFrame& out) noexcept;
/// Refuses (kOutOfLimits) a coordinate beyond kMaxTargetDistance_m and a quaternion off unit length
/// by more than kTargetUnitTolerance; a hold frame's pose must be zero.
[[nodiscard]] DecodeStatus decode_target(const CanFrame& frame, int node, const SequenceRule& sequence,
                                         TargetFrame& out) noexcept;
[[nodiscard]] DecodeStatus decode_arm_status(const CanFrame& frame, int node, StatusFrame& out) noexcept;
[[nodiscard]] DecodeStatus decode_emcy(const CanFrame& frame, int node, Emcy& out) noexcept;
[[nodiscard]] DecodeStatus decode_heartbeat(const CanFrame& frame, int node, NmtState& out) noexcept;
[[nodiscard]] DecodeStatus decode_nmt(const CanFrame& frame, Nmt& out) noexcept;
[[nodiscard]] DecodeStatus decode_sync(const CanFrame& frame, std::uint8_t& counter) noexcept;

/// The SYNC counter of control cycle `cycle` (1..240) and the command sequence (cycle mod 256).
/// Both come from the one cycle number; the sequence rule works on the 8-bit value.
[[nodiscard]] constexpr std::uint8_t sync_counter_of(std::uint64_t cycle) noexcept {
  return static_cast<std::uint8_t>(cycle % kSyncCounterMax + 1U);
}
[[nodiscard]] constexpr std::uint8_t sequence_of(std::uint64_t cycle) noexcept {
  return static_cast<std::uint8_t>(cycle & 0xFFU);
}

/// Bits a frame occupies on the wire: classic frames at the nominal rate, FD frames with the
/// arbitration phase at the nominal rate and, with BRS, the data phase at the data rate; worst
/// case stuffing (one stuff bit per 4 bits in the stuffed fields) when `worst_case_stuffing`,
/// else none. Returns the frame's time in ns.
[[nodiscard]] double frame_time_ns(const CanFrame& frame, double nominal_bps, double data_bps,
                                   bool worst_case_stuffing) noexcept;

}  // namespace cfk::proto
