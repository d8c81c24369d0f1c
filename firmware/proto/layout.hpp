#pragma once

#include <cstdint>

#include "config.hpp"

/// The one definition of cfk's CAN frames (firmware/DESIGN.md §4): identifiers, lengths, byte offsets and
/// scales. The codec (frames.cpp) packs and unpacks with these constants, and the DBC generator
/// (codegen/dbc) prints the same table, so candump and DBC tools read what the codec writes.

namespace cfk::proto {

// Identifiers. Node n per arm: cell arm a (robot by robot, each robot's arms in its model's order,
// robots/robot_types.hpp CellLayout) is node a + 1; in a cell of Baxters robot k has 2k+1, 2k+2.
inline constexpr std::uint32_t kNmtId = 0x000;
inline constexpr std::uint32_t kSyncId = 0x080;
inline constexpr std::uint32_t kEmcyBase = 0x080;       ///< + node
inline constexpr std::uint32_t kStateBase = 0x180;      ///< + node
inline constexpr std::uint32_t kCommandBase = 0x200;    ///< + node
inline constexpr std::uint32_t kSphereBase = 0x280;     ///< + robot index k
inline constexpr std::uint32_t kTimeId = 0x100;         ///< the SYNC producer's cycle number
inline constexpr std::uint32_t kObstacleId = 0x2C0;     ///< the tracker's obstacle list
inline constexpr std::uint32_t kTargetBase = 0x300;     ///< + node: the arm's task target
inline constexpr std::uint32_t kArmStatusBase = 0x380;  ///< + node: what the controller makes of the arm
inline constexpr std::uint32_t kHeartbeatBase = 0x700;  ///< + node

inline constexpr int kMaxNodes = kMaxArms;  ///< nodes 1..kMaxNodes
[[nodiscard]] constexpr int node_of_arm(int arm) noexcept { return arm + 1; }

// Lengths (bytes) and formats.
inline constexpr int kNmtLen = 2;         // classic
inline constexpr int kSyncLen = 1;        // classic
inline constexpr int kCommandLen = 32;    // FD
inline constexpr int kStateLen = 48;      // FD
inline constexpr int kEmcyLen = 8;        // classic
inline constexpr int kHeartbeatLen = 1;   // classic
inline constexpr int kSphereLen = 64;     // FD
inline constexpr int kTimeLen = 8;        // classic
inline constexpr int kObstacleLen = 64;   // FD
inline constexpr int kTargetLen = 48;     // FD
inline constexpr int kArmStatusLen = 16;  // FD

// Scales of the 16-bit signals; 0x7FFF and -0x8000 are reserved as invalid in every one of them.
inline constexpr double kPositionLsb_rad = 1e-4;
// A joint position beyond the 16 bits' +-3.2766 rad (the Panda's joint 6 reaches 3.7525) is sent
// one turn round: kPositionTurnCounts (2 pi in counts, rounded) less, or more; the receiver, who
// knows the joint's limits, adds it back. Exact in counts both ways, and unambiguous for a joint
// whose range is less than a turn: codegen refuses one whose span or limits pass kMaxJointSpan_rad.
inline constexpr std::int32_t kPositionTurnCounts = 62832;
inline constexpr double kMaxJointSpan_rad = 6.2;
// A measured position may lie this far beyond the limits (hard stops give a little): the state
// decoder's slack, and the drive's window for sending one a turn round. Span + 2 x this stays
// below a turn, so a turned position never lands within the receiver's limits.
inline constexpr double kMeasuredSlack_rad = 0.02;
static_assert(kMaxJointSpan_rad + 2.0 * kMeasuredSlack_rad < kPositionTurnCounts * kPositionLsb_rad,
              "a position sent a turn round must land outside every joint's limits");
inline constexpr double kVelocityLsb_radps = 2e-4;
inline constexpr double kEffortLsb_nm = 0.01;
inline constexpr double kSphereCenterLsb_m = 1e-3;
inline constexpr double kSphereVelocityLsb_mps = 1e-3;
inline constexpr double kSphereRadiusLsb_m = 1e-4;  // unsigned 16 bit
inline constexpr std::int16_t kInvalidHigh = 0x7FFF;
inline constexpr std::int16_t kInvalidLow = -0x8000;

// Arm command (0x200 + n), FD 32: position[7] i16, velocity feed-forward[7] i16, control, sequence,
// CRC-16/CCITT over the identifier (2 bytes, little-endian) and bytes 0..29.
inline constexpr int kCmdPosition = 0;
inline constexpr int kCmdVelocity = 14;
inline constexpr int kCmdControl = 28;
inline constexpr int kCmdSequence = 29;
inline constexpr int kCmdCrc = 30;

/// Bits of the command's control byte; bits 4..5 are the mode (0: position), 6..7 must be 0.
enum ControlBit : std::uint8_t {
  kControlEnable = 1U << 0,
  kControlHold = 1U << 1,
  kControlFaultReset = 1U << 2,
  kControlReserved3 = 1U << 3,
};
inline constexpr std::uint8_t kControlModeShift = 4;
inline constexpr std::uint8_t kControlModeMask = 0x30;
inline constexpr std::uint8_t kControlValidMask = kControlEnable | kControlHold | kControlFaultReset;

// Arm state (0x180 + n), FD 48: position[7], velocity[7], effort[7] i16, drive state, joint-fault
// mask, last applied sequence, tx counter, CRC over the identifier and bytes 0..45.
inline constexpr int kStatePosition = 0;
inline constexpr int kStateVelocity = 14;
inline constexpr int kStateEffort = 28;
inline constexpr int kStateDrive = 42;
inline constexpr int kStateFaultMask = 43;
inline constexpr int kStateApplied = 44;
inline constexpr int kStateCounter = 45;
inline constexpr int kStateCrc = 46;

// EMCY (0x080 + n), classic 8: error code u16, error register u8, joint mask u8, detail u32.
inline constexpr int kEmcyCode = 0;
inline constexpr int kEmcyRegister = 2;
inline constexpr int kEmcyJoints = 3;
inline constexpr int kEmcyDetail = 4;

// The fragment header both fragmented frames (sphere broadcast, obstacle list) begin with: the
// list's sequence (every fragment of a list repeats it; only the first advances it), then the
// fragment's index << 4 | the list's count of fragments (1..15).
inline constexpr int kFragmentSequence = 0;
inline constexpr int kFragmentIndex = 1;
inline constexpr int kMaxFragments = 15;

// Sphere broadcast (0x280 + k), FD 64: the fragment header, spheres in this
// frame, reserved 0, then kSpheresPerFrame x (centre i16[3], velocity i16[3], radius u16),
// reserved 0 to byte 61, CRC over the identifier and bytes 0..61.
inline constexpr int kSphereSequence = kFragmentSequence;
inline constexpr int kSphereFragment = kFragmentIndex;
inline constexpr int kSphereCount = 2;
inline constexpr int kSphereFirst = 4;
inline constexpr int kSphereStride = 14;
inline constexpr int kSpheresPerFrame = 4;
inline constexpr int kSphereCrc = 62;
inline constexpr int kMaxSphereFragments = kMaxFragments;  ///< up to 60 spheres per robot and cycle

// TIME (0x100), classic 8, sent by the SYNC producer right before the SYNC of every
// kTimeEveryCycles-th cycle: the cycle number's low 32 bits (the cycle whose SYNC follows), that
// cycle's SYNC counter, the period in units of 10 us (u16), the cycle number's bits 32..39. Programs
// that act at scenario time (the tracker, the task source) take the cycle from it, however late
// they join: 2^40 cycles are 348 years at 100 Hz, 34.8 at 1 kHz.
inline constexpr int kTimeCycle = 0;
inline constexpr int kTimeSyncCounter = 4;
inline constexpr int kTimePeriod = 5;
inline constexpr int kTimeCycleHigh = 7;
inline constexpr std::uint64_t kTimeCycleMax = (1ULL << 40U) - 1U;
inline constexpr double kTimePeriodLsb_s = 1e-5;
inline constexpr int kTimeEveryCycles = 10;

// Obstacle list (0x2C0), FD 64, from the tracker: the fragment header, obstacles in this frame (0..3; 0 only in the one
// frame of an empty list: "nothing seen"), the reference SYNC counter, the measurement's time relative to that SYNC
// (i16, 0.1 ms; negative: before it), then kObstaclesPerFrame x (centre i16[3], velocity i16[3],
// radius u16 at the sphere broadcast's scales, track u8: the tracker's identity of the object,
// the same from list to list while it follows it; kNoTrack: none), reserved 0 to byte 61, CRC over
// the identifier and bytes 0..61.
inline constexpr int kObstacleSequence = kFragmentSequence;
inline constexpr int kObstacleFragment = kFragmentIndex;
inline constexpr int kObstacleCount = 2;
inline constexpr int kObstacleSync = 3;
inline constexpr int kObstacleOffset = 4;
inline constexpr int kObstacleFirst = 6;
inline constexpr int kObstacleStride = 15;
inline constexpr int kObstacleTrack = 14;  ///< within one obstacle
inline constexpr int kObstaclesPerFrame = 3;
inline constexpr int kObstacleCrc = 62;
inline constexpr int kMaxObstacleFragments = kMaxFragments;  ///< up to 45 obstacles per list
inline constexpr std::uint8_t kNoTrack = 0xFF;               ///< an obstacle the tracker does not follow (not filtered)
inline constexpr double kObstacleOffsetLsb_s = 1e-4;

// Target (0x300 + n), FD 48: tool position i32[3] (1 um), orientation as a unit quaternion
// (w, x, y, z) i32[4] (2^-30), flags, sequence, validity u16 (10 ms; 0: a stream, valid until the
// controller's stale timeout), reserved 0 to byte 45, CRC over the identifier and bytes 0..45.
// (The quaternion has 30 fractional bits: at 16 bits its rounding, 6e-5 rad, moved a held tool by
// more than the 1 mrad/s the motion metrics count as a reversal.)
inline constexpr int kTargetPosition = 0;
inline constexpr int kTargetQuaternion = 12;
inline constexpr int kTargetFlags = 28;
inline constexpr int kTargetSequence = 29;
inline constexpr int kTargetValidity = 30;
inline constexpr int kTargetCrc = 46;
inline constexpr double kTargetPositionLsb_m = 1e-6;
inline constexpr double kTargetQuaternionLsb = 1.0 / 1073741824.0;
inline constexpr double kTargetValidityLsb_s = 0.01;
inline constexpr double kMaxTargetDistance_m = 10.0;  ///< a coordinate beyond this is refused (out of limits)
/// A quaternion whose length after dequantisation is further than this from 1 is refused; the
/// quantisation itself moves it by at most 2 x half an LSB (1e-9).
inline constexpr double kTargetUnitTolerance = 1e-6;
/// The target's flags byte: bit 0 hold (no target: the arm holds and still avoids; the pose is
/// zero), the others 0.
inline constexpr unsigned kTargetHold = 1U << 0;

// Arm status (0x380 + n), FD 16, from the controller at a low rate: planner status (ArmStatus),
// input fault (InputFault), link flags (kStatus* bits), last accepted target sequence, smallest
// clearance margin i16 (0.1 mm; reserved 0x7FFF: no pair examined), distance to the target u16
// (0.1 mm; 0xFFFF: none), its angle u16 (1 mrad; 0xFFFF: none), a counter, reserved 0 to byte
// 13, CRC over the identifier and bytes 0..13.
inline constexpr int kStatusPlanner = 0;
inline constexpr int kStatusFault = 1;
inline constexpr int kStatusFlags = 2;
inline constexpr int kStatusTargetSequence = 3;
inline constexpr int kStatusClearance = 4;
inline constexpr int kStatusGoalDistance = 6;
inline constexpr int kStatusGoalAngle = 8;
inline constexpr int kStatusCounter = 10;
inline constexpr int kStatusCrc = 14;
inline constexpr double kStatusClearanceLsb_m = 1e-4;
inline constexpr double kStatusGoalDistanceLsb_m = 1e-4;
inline constexpr double kStatusGoalAngleLsb_rad = 1e-3;
inline constexpr std::uint16_t kStatusNone = 0xFFFF;
// Bits of the arm status's flags byte.
inline constexpr unsigned kStatusTargetLive = 1U << 0;    ///< a valid target is being followed
inline constexpr unsigned kStatusTargetHold = 1U << 1;    ///< the target source asked to hold
inline constexpr unsigned kStatusTrackerFresh = 1U << 2;  ///< obstacles as measured
inline constexpr unsigned kStatusTrackerStale = 1U << 3;  ///< obstacles static and inflated
inline constexpr unsigned kStatusStopping = 1U << 4;      ///< brought to a stop: the tracker or a peer is silent
inline constexpr unsigned kStatusDriveUsable = 1U << 5;   ///< the drive is enabled and its state fresh
inline constexpr std::uint8_t kStatusFlagsMask = 0x3F;
inline constexpr int kStatusEveryCycles = 10;  ///< 10 Hz at 100 Hz
/// Values the planner status and input fault bytes may take (control::ArmStatus, InputFault; the
/// node checks they agree).
inline constexpr std::uint8_t kStatusPlannerValues = 5;
inline constexpr std::uint8_t kStatusFaultValues = 10;

/// Drive states reported in the state frame (CiA 402-like).
enum class DriveState : std::uint8_t {
  kDisabled = 0,  ///< pre-operational or stopped: setpoints are not accepted
  kReady = 1,     ///< operational, not enabled: holds position, waits for an enabling command
  kEnabled = 2,   ///< operation enabled: follows the commanded setpoints
  kHold = 3,      ///< enabled but holding (hold bit or command timeout)
  kFault = 4,     ///< latched fault: holds; only a fault reset (when the cause is gone) leaves it
};
inline constexpr std::uint8_t kNumDriveStates = 5;

/// NMT commands (CiA 301) and heartbeat states.
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kPreOperational = 0x80,
  kResetNode = 0x81,
  kResetComm = 0x82
};
enum class NmtState : std::uint8_t { kBootUp = 0x00, kStopped = 0x04, kOperational = 0x05, kPreOperational = 0x7F };

/// EMCY error codes (CiA 301 / 402 where one fits).
enum class EmcyCode : std::uint16_t {
  kNoError = 0x0000,         ///< error reset
  kCommandTimeout = 0x8250,  ///< no valid command within the timeout: the drive holds
  kFollowingError = 0x8611,  ///< measured position too far from the setpoint: fault
  kStepTooLarge = 0x8612,    ///< a setpoint further than one period's travel: rejected
  kPositionLimit = 0x8613,   ///< a joint reached its limit switch range: fault
};

/// SYNC counter range (CiA 301): 1..kSyncCounterMax, then 1 again.
inline constexpr std::uint8_t kSyncCounterMax = 240;

}  // namespace cfk::proto
