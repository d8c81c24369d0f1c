#pragma once

/// Every fixed capacity of the firmware core, in one place. Codegen reads the same header, so a
/// model that does not fit is refused when the tables are generated, not when the firmware runs.

namespace cfk {

/// Revolute joints per arm (Baxter: s0 s1 e0 e1 w0 w1 w2).
inline constexpr int kNumJoints = 7;

/// Arms one generated robot table can describe (Baxter: left, right; Panda, iiwa: one).
inline constexpr int kMaxArmsPerRobot = 2;

/// Collision primitives attached to one moving body of an arm (a body is a revolute joint's child
/// link together with every link fixed to it).
inline constexpr int kMaxPrimitivesPerBody = 4;

/// Collision primitives fixed to the robot's base (torso, pedestal, head).
inline constexpr int kMaxStaticPrimitives = 8;

/// Spheres covering one arm's collision geometry, and the robot's base-fixed bodies, in one
/// sphere set (codegen/models/*.spheres).
inline constexpr int kMaxSpheresPerArm = 32;
inline constexpr int kMaxStaticSpheres = 32;  // at most 32: SphereTable::static_mask has a bit each

/// Iterations one IK solve may use, both racing solvers together (each iteration is at most
/// 1 + SqpSolver::kMaxLineSearch forward-kinematics evaluations), so a solve's work is bounded.
inline constexpr int kMaxIkIterations = 600;

/// A cell on one CAN FD bus: three robots' commands, states, broadcasts and SYNC take 75.8 % of it
/// at 100 Hz; a larger cell keeps each robot's drives on their own bus and coordinates over DDS
/// (hal/linux/dds).
inline constexpr int kMaxRobotsPerBus = 3;

/// The control cycle: robots (of one or two arms each) and obstacles one controller handles. A
/// build's capacity (CMake's CFK_MAX_ROBOTS): the Cortex-M7 image, a controller on one bus, holds
/// kMaxRobotsPerBus; the Linux builds hold a DDS cell of eight.
#ifndef CFK_MAX_ROBOTS
#define CFK_MAX_ROBOTS 3
#endif
inline constexpr int kMaxRobots = CFK_MAX_ROBOTS;
inline constexpr int kMaxArms = kMaxArmsPerRobot * kMaxRobots;
inline constexpr int kMaxObstacles = 8;

/// A cell of several controllers (firmware/DESIGN.md §4, 0x280+k): the spheres one robot broadcasts per cycle
/// (15 fragments of 4, the frame's limit), and the other robots' spheres one controller takes in.
inline constexpr int kMaxBroadcastSpheres = 60;
inline constexpr int kMaxPeerSpheres = (kMaxRobots - 1) * kMaxBroadcastSpheres;

/// The control rate a controller accepts: below 10 Hz a period's step is too coarse for the
/// planners' windows; above 1 kHz two arms' commands, states and SYNC no longer fit one CAN FD bus
/// (46 % at 1 kHz, firmware/DESIGN.md §4).
inline constexpr double kMinRateHz = 10.0;
inline constexpr double kMaxRateHz = 1000.0;

/// PSO (paper Algorithm 1): particles N and iterations T per arm and cycle.
inline constexpr int kMaxParticles = 8;
inline constexpr int kMaxPsoIterations = 8;

/// ORCA half-spaces one arm's step respects in the cfk planner (the closest pairs are kept).
inline constexpr int kMaxOrcaConstraints = 48;

static_assert(kNumJoints == 7, "cfk's solvers and tables are written for 7-DOF arms");
static_assert(kMaxRobots >= 1 && kMaxRobots <= 16, "CFK_MAX_ROBOTS: 1 to 16 (CAN node ids 1..32)");
static_assert(kMaxArmsPerRobot >= 1 && kMaxPrimitivesPerBody >= 1 && kMaxStaticPrimitives >= 1);
static_assert(kMaxIkIterations >= 2, "both racing solvers need at least one iteration");

}  // namespace cfk
