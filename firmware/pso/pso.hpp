#pragma once

#include <array>

#include "config.hpp"
#include "math/random.hpp"
#include "model/model.hpp"

namespace cfk {

/// Particle swarm over IK seeds (paper §V, eq. 10, 11, 15, 16): each particle's position is a
/// seed within the joint limits; the caller evaluates a particle's fitness (lower is better) and
/// reports it; update() moves every particle toward its own best and the swarm's best.
class Swarm {
 public:
  /// N particles: particle 0 at `centre`, the others uniformly within +-spread_rad of it (clamped
  /// to the limits); velocities zero.
  void reset(const ArmModel& model, const JointVector& centre, int particles, double spread_rad, Random& rng) noexcept;

  [[nodiscard]] int size() const noexcept { return size_; }
  [[nodiscard]] const JointVector& position(int i) const noexcept { return x_[static_cast<unsigned>(i)]; }

  /// Records particle i's fitness at its current position, and the configuration it produced.
  void report(int i, double fitness, const JointVector& produced) noexcept;

  /// Eq. 15 and 16: v <- v + c1 r1 (p - x) + c2 r2 (g - x), x <- x + v, clamped to the limits
  /// (eq. 11); r1, r2 uniform per particle and joint.
  void update(const ArmModel& model, double c1, double c2, Random& rng) noexcept;

  [[nodiscard]] bool has_best() const noexcept { return best_ >= 0; }
  [[nodiscard]] double best_fitness() const noexcept { return best_fitness_; }
  /// The configuration the best particle produced (its IK solution), not its seed.
  [[nodiscard]] const JointVector& best_produced() const noexcept { return best_produced_; }

 private:
  int size_ = 0;
  std::array<JointVector, kMaxParticles> x_{};
  std::array<JointVector, kMaxParticles> v_{};
  std::array<JointVector, kMaxParticles> personal_{};
  std::array<double, kMaxParticles> personal_fitness_{};
  std::array<bool, kMaxParticles> personal_set_{};
  int best_ = -1;
  double best_fitness_ = 0.0;
  JointVector best_seed_{JointVector::Zero()};
  JointVector best_produced_{JointVector::Zero()};
};

}  // namespace cfk
