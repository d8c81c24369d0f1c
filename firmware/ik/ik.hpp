#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "config.hpp"
#include "model/model.hpp"

namespace cfk::ik {

/// What to return (TRAC-IK's solve types).
enum class Mode : std::uint8_t {
  kSpeed,           ///< the first solution either solver finds
  kDistance,        ///< of the solutions found within the budget, the closest to the seed
  kManipulability,  ///< of the solutions found, the largest TRAC-IK Manip1 measure
};

enum class Status : std::uint8_t {
  kSolved,        ///< pose error below the tolerance on each of x, y, z, roll, pitch, yaw
  kNotConverged,  ///< the budget ran out; `q` is the best iterate (always within limits)
  kInvalidInput,  ///< non-finite target or seed, or a quaternion that is not of unit length
};

enum class Solver : std::uint8_t { kNone, kDls, kSqp };

/// Target tool pose in the robot base frame.
struct Target {
  Eigen::Vector3d position_m;
  Eigen::Quaterniond orientation;  ///< unit quaternion, |q| within kQuaternionTolerance of 1
};

inline constexpr double kQuaternionTolerance = 1e-9;

struct Options {
  Mode mode = Mode::kSpeed;
  double tolerance = 1e-5;                ///< m and rad, per component (TRAC-IK's default)
  int max_iterations = kMaxIkIterations;  ///< clamped to [2, kMaxIkIterations]
  std::uint64_t random_seed = 1;          ///< restarts are drawn from this; same seed, same result
};

struct Result {
  JointVector q;  ///< the solution, or the best iterate (within limits)
  Status status = Status::kInvalidInput;
  Solver solved_by = Solver::kNone;
  int iterations = 0;  ///< iterations of both solvers together
  int solutions = 0;   ///< solutions found (Distance and Manipulability modes keep looking)
  double error = 0.0;  ///< largest pose-error component of q (m or rad)
};

/// True for a finite target with a unit quaternion (within kQuaternionTolerance); solve() returns
/// kInvalidInput for any other.
[[nodiscard]] bool valid_target(const Target& target) noexcept;

/// Inverse kinematics of one arm: damped least squares and an SQP, interleaved one iteration at
/// a time on one core from the same seed, within one iteration budget (TRAC-IK's two-thread race
/// made deterministic). Allocates nothing; same inputs, same bits on every target.
[[nodiscard]] Result solve(const ArmModel& model, const Target& target, const JointVector& seed,
                           const Options& options = Options{}) noexcept;

/// TRAC-IK's Manip1 measure: joint-limit penalty times sqrt(det(J J^T)).
[[nodiscard]] double manipulability(const ArmModel& model, const JointVector& q) noexcept;

}  // namespace cfk::ik
