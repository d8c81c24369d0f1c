#include "collision/safety_filter.hpp"

namespace cfk {

JointVector project_step(const JointVector& desired, const JointVector& lower, const JointVector& upper,
                         const StepConstraint* constraints, int count) noexcept {
  if (count > kMaxOrcaConstraints) count = kMaxOrcaConstraints;
  // Dykstra keeps one correction per set; the box is set 0, constraint k is set k + 1.
  JointVector x = desired;
  JointVector box_correction = JointVector::Zero();
  std::array<JointVector, kMaxOrcaConstraints> correction;
  for (int k = 0; k < count; ++k) correction[static_cast<unsigned>(k)].setZero();

  for (int sweep = 0; sweep < kSafetyFilterSweeps; ++sweep) {
    for (int k = 0; k < count; ++k) {
      const StepConstraint& c = constraints[k];
      const double norm2 = c.row.squaredNorm();
      if (!(norm2 > 1e-18)) continue;
      JointVector& p = correction[static_cast<unsigned>(k)];
      const JointVector y = x + p;
      const double slack = c.row.dot(y) - c.offset;
      const JointVector projected = slack < 0.0 ? JointVector(y - (slack / norm2) * c.row) : y;
      p = y - projected;
      x = projected;
    }
    const JointVector y = x + box_correction;
    const JointVector projected = y.cwiseMax(lower).cwiseMin(upper);
    box_correction = y - projected;
    x = projected;
  }
  return x;  // the box was projected last: always within it
}

}  // namespace cfk
