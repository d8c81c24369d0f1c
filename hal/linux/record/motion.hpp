#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "model/model.hpp"

/// Motion quality of a run, measured the same way for the kinematic runner (commanded joints),
/// cfk-controller and cfk-sim (measured joints): firmware/DESIGN.md §2, "motion quality is measured, not
/// assumed". One MotionMeter per arm, fed one sample per control period; combine() sums the arms.
/// Host code.

namespace cfk::record {

/// A joint's velocity reverses when its sign flips between two consecutive samples (one control
/// period apart) whose speeds both exceed this (rad/s). A move that comes to rest and then goes
/// back (a pick and place between its waypoints) is a stop, not a reversal; an oscillation is.
inline constexpr double kReversalSpeed_radps = 1e-3;

struct MotionSummary {
  int joints = 0;           ///< joints measured (7 per arm)
  double duration_s = 0.0;  ///< the run's time (samples x period)
  long reversals = 0;       ///< joint-velocity sign reversals, all joints together
  double reversals_per_joint_s = 0.0;
  double acceleration_rms_radps2 = 0.0;  ///< over every joint and period (backward differences)
  double acceleration_max_radps2 = 0.0;
  double jerk_rms_radps3 = 0.0;
  double jerk_max_radps3 = 0.0;
  long acceleration_samples = 0;  ///< joint-periods behind the RMS figures (for combine())
  long jerk_samples = 0;
  double travel_rad = 0.0;    ///< sum over joints of the path length |dq|
  bool goal_reached = false;  ///< every arm at its goal at the end
  double time_to_goal_s =
      0.0;  ///< when the last arm arrived for good (the final streak at the goal began); valid if goal_reached

  [[nodiscard]] nlohmann::json json() const;
};

/// One arm's motion, sample by sample (one per control period).
class MotionMeter {
 public:
  explicit MotionMeter(double period_s) : dt_(period_s) {}

  /// The joints and joint velocities at time t (s) and whether the arm is at its goal then.
  void add(double t_s, const JointVector& q_rad, const JointVector& qd_radps, bool at_goal);

  [[nodiscard]] MotionSummary summary() const;
  /// The arms of one run together: counts, travel and squares summed, maxima taken; the goal is
  /// reached when every arm's is, at the latest arrival.
  [[nodiscard]] static MotionSummary combine(const std::vector<MotionSummary>& arms);

 private:
  double dt_;
  long samples_ = 0;
  JointVector q_last_ = JointVector::Zero();
  JointVector qd_last_ = JointVector::Zero();
  JointVector acc_last_ = JointVector::Zero();
  JointVector sign_ = JointVector::Zero();  ///< each joint's last sign (+1, -1; 0 at or below the reversal speed)
  long reversals_ = 0;
  double acc_sq_ = 0.0, acc_max_ = 0.0, jerk_sq_ = 0.0, jerk_max_ = 0.0;
  long acc_n_ = 0, jerk_n_ = 0;
  double travel_ = 0.0;
  bool at_goal_ = false;
  double goal_since_s_ = 0.0;
  double last_t_ = 0.0;
};

}  // namespace cfk::record
