#include "pso/pso.hpp"

namespace cfk {

void Swarm::reset(const ArmModel& model, const JointVector& centre, int particles, double spread_rad,
                  Random& rng) noexcept {
  size_ = particles < 1 ? 1 : (particles > kMaxParticles ? kMaxParticles : particles);
  for (int i = 0; i < size_; ++i) {
    const auto ui = static_cast<unsigned>(i);
    JointVector x = centre;
    if (i > 0) {
      for (int j = 0; j < kNumJoints; ++j) x(j) += rng.uniform(-spread_rad, spread_rad);
    }
    x_[ui] = x.cwiseMax(model.lower_rad).cwiseMin(model.upper_rad);
    v_[ui].setZero();
    personal_[ui] = x_[ui];
    personal_fitness_[ui] = 0.0;
    personal_set_[ui] = false;
  }
  best_ = -1;
  best_fitness_ = 0.0;
}

void Swarm::report(int i, double fitness, const JointVector& produced) noexcept {
  const auto ui = static_cast<unsigned>(i);
  if (best_ < 0 || fitness < best_fitness_) {
    best_ = i;
    best_fitness_ = fitness;
    best_seed_ = x_[ui];
    best_produced_ = produced;
  }
  if (!personal_set_[ui] || fitness < personal_fitness_[ui]) {
    personal_set_[ui] = true;
    personal_fitness_[ui] = fitness;
    personal_[ui] = x_[ui];
  }
}

void Swarm::update(const ArmModel& model, double c1, double c2, Random& rng) noexcept {
  for (int i = 0; i < size_; ++i) {
    const auto ui = static_cast<unsigned>(i);
    for (int j = 0; j < kNumJoints; ++j) {
      const double r1 = rng.uniform();
      const double r2 = rng.uniform();
      v_[ui](j) += c1 * r1 * (personal_[ui](j) - x_[ui](j)) + c2 * r2 * (best_seed_(j) - x_[ui](j));
    }
    x_[ui] = (x_[ui] + v_[ui]).cwiseMax(model.lower_rad).cwiseMin(model.upper_rad);
  }
}

}  // namespace cfk
