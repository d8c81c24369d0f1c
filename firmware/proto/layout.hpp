#pragma once

#include <cstdint>

#include "config.hpp"

/// The one definition of cfk's CAN frames (DESIGN §4): identifiers, lengths, byte offsets and
/// scales. The codec (frames.cpp) packs and unpacks with these constants, and the DBC generator
/// (codegen/dbc) prints the same table, so candump and DBC tools read what the codec writes.

namespace cfk::proto {

// Identifiers. Node n per arm: robot k's left arm is 2k+1, its right arm 2k+2.
inline constexpr std::uint32_t kNmtId = 0x000;
inline constexpr std::uint32_t kSyncId = 0x080;
inline constexpr std::uint32_t kEmcyBase = 0x080;       ///< + node
inline constexpr std::uint32_t kStateBase = 0x180;      ///< + node
inline constexpr std::uint32_t kCommandBase = 0x200;    ///< + node
inline constexpr std::uint32_t kSphereBase = 0x280;     ///< + robot index k
inline constexpr std::uint32_t kHeartbeatBase = 0x700;  ///< + node

inline constexpr int kMaxNodes = kMaxArms;  ///< nodes 1..kMaxNodes
[[nodiscard]] constexpr int node_of_arm(int arm) noexcept { return arm + 1; }

// Lengths (bytes) and formats.
inline constexpr int kNmtLen = 2;        // classic
inline constexpr int kSyncLen = 1;       // classic
inline constexpr int kCommandLen = 32;   // FD
inline constexpr int kStateLen = 48;     // FD
inline constexpr int kEmcyLen = 8;       // classic
inline constexpr int kHeartbeatLen = 1;  // classic
inline constexpr int kSphereLen = 64;    // FD

// Scales of the 16-bit signals; 0x7FFF and -0x8000 are reserved as invalid in every one of them.
inline constexpr double kPositionLsb_rad = 1e-4;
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

// Sphere broadcast (0x280 + k), FD 64: sequence, fragment (index << 4 | count), spheres in this
// frame, reserved 0, then kSpheresPerFrame x (centre i16[3], velocity i16[3], radius u16),
// reserved 0 to byte 61, CRC over the identifier and bytes 0..61.
inline constexpr int kSphereSequence = 0;
inline constexpr int kSphereFragment = 1;
inline constexpr int kSphereCount = 2;
inline constexpr int kSphereFirst = 4;
inline constexpr int kSphereStride = 14;
inline constexpr int kSpheresPerFrame = 4;
inline constexpr int kSphereCrc = 62;
inline constexpr int kMaxSphereFragments = 15;  ///< up to 60 spheres per robot and cycle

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
