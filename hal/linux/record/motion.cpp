#include "linux/record/motion.hpp"

#include <algorithm>
#include <cmath>

namespace cfk::record {

void MotionMeter::add(double t_s, const JointVector& q, const JointVector& qd, bool at_goal) {
  if (samples_ > 0) {
    travel_ += (q - q_last_).cwiseAbs().sum();
    const JointVector acc = (qd - qd_last_) / dt_;
    acc_sq_ += acc.squaredNorm();
    acc_max_ = std::max(acc_max_, acc.cwiseAbs().maxCoeff());
    acc_n_ += kNumJoints;
    if (samples_ > 1) {
      const JointVector jerk = (acc - acc_last_) / dt_;
      jerk_sq_ += jerk.squaredNorm();
      jerk_max_ = std::max(jerk_max_, jerk.cwiseAbs().maxCoeff());
      jerk_n_ += kNumJoints;
    }
    acc_last_ = acc;
  }
  for (int j = 0; j < kNumJoints; ++j) {
    // sign_ is 0 after a sample at or below the reversal speed: a stop is not a reversal.
    const double s = std::abs(qd(j)) <= kReversalSpeed_radps ? 0.0 : (qd(j) > 0.0 ? 1.0 : -1.0);
    if (s != 0.0 && sign_(j) != 0.0 && s != sign_(j)) ++reversals_;
    sign_(j) = s;
  }
  if (at_goal && !at_goal_) goal_since_s_ = t_s;
  at_goal_ = at_goal;
  q_last_ = q;
  qd_last_ = qd;
  last_t_ = t_s;
  ++samples_;
}

MotionSummary MotionMeter::summary() const {
  MotionSummary m;
  m.joints = kNumJoints;
  m.duration_s = static_cast<double>(samples_ > 1 ? samples_ - 1 : 0) * dt_;
  m.reversals = reversals_;
  m.reversals_per_joint_s = m.duration_s > 0.0 ? static_cast<double>(reversals_) / (kNumJoints * m.duration_s) : 0.0;
  m.acceleration_samples = acc_n_;
  m.jerk_samples = jerk_n_;
  m.acceleration_rms_radps2 = acc_n_ > 0 ? std::sqrt(acc_sq_ / static_cast<double>(acc_n_)) : 0.0;
  m.acceleration_max_radps2 = acc_max_;
  m.jerk_rms_radps3 = jerk_n_ > 0 ? std::sqrt(jerk_sq_ / static_cast<double>(jerk_n_)) : 0.0;
  m.jerk_max_radps3 = jerk_max_;
  m.travel_rad = travel_;
  m.goal_reached = at_goal_;
  m.time_to_goal_s = at_goal_ ? goal_since_s_ : 0.0;
  return m;
}

MotionSummary MotionMeter::combine(const std::vector<MotionSummary>& arms) {
  MotionSummary m;
  if (arms.empty()) return m;
  double acc_sq = 0.0, jerk_sq = 0.0;
  m.goal_reached = true;
  for (const MotionSummary& a : arms) {
    m.joints += a.joints;
    m.duration_s = std::max(m.duration_s, a.duration_s);
    m.reversals += a.reversals;
    acc_sq += a.acceleration_rms_radps2 * a.acceleration_rms_radps2 * static_cast<double>(a.acceleration_samples);
    jerk_sq += a.jerk_rms_radps3 * a.jerk_rms_radps3 * static_cast<double>(a.jerk_samples);
    m.acceleration_samples += a.acceleration_samples;
    m.jerk_samples += a.jerk_samples;
    m.acceleration_max_radps2 = std::max(m.acceleration_max_radps2, a.acceleration_max_radps2);
    m.jerk_max_radps3 = std::max(m.jerk_max_radps3, a.jerk_max_radps3);
    m.travel_rad += a.travel_rad;
    m.goal_reached = m.goal_reached && a.goal_reached;
    m.time_to_goal_s = std::max(m.time_to_goal_s, a.time_to_goal_s);
  }
  if (!m.goal_reached) m.time_to_goal_s = 0.0;
  m.reversals_per_joint_s = m.duration_s > 0.0 ? static_cast<double>(m.reversals) / (m.joints * m.duration_s) : 0.0;
  m.acceleration_rms_radps2 =
      m.acceleration_samples > 0 ? std::sqrt(acc_sq / static_cast<double>(m.acceleration_samples)) : 0.0;
  m.jerk_rms_radps3 = m.jerk_samples > 0 ? std::sqrt(jerk_sq / static_cast<double>(m.jerk_samples)) : 0.0;
  return m;
}

nlohmann::json MotionSummary::json() const {
  nlohmann::json j{{"joints", joints},
                   {"duration_s", duration_s},
                   {"reversals", reversals},
                   {"reversals_per_joint_s", reversals_per_joint_s},
                   {"acceleration_rms_radps2", acceleration_rms_radps2},
                   {"acceleration_max_radps2", acceleration_max_radps2},
                   {"jerk_rms_radps3", jerk_rms_radps3},
                   {"jerk_max_radps3", jerk_max_radps3},
                   {"travel_rad", travel_rad},
                   {"goal_reached", goal_reached}};
  j["time_to_goal_s"] = goal_reached ? nlohmann::json(time_to_goal_s) : nlohmann::json(nullptr);
  return j;
}

}  // namespace cfk::record
