#include "node/track_filter.hpp"

#include <cmath>

#include "hal/time.hpp"

namespace cfk::node {
namespace {

/// Starts a track from one measurement: the measurement itself, its noise as the covariance.
void start(TrackEstimate& e, std::uint8_t track, const Eigen::Vector3d& p, const Eigen::Vector3d& v, std::uint64_t t_ns,
           const TrackNoise& n) {
  e.valid = true;
  e.track = track;
  e.t_ns = t_ns;
  e.position_m = p;
  e.velocity_mps = v;
  e.var_p = n.position_sigma_m * n.position_sigma_m;
  e.cov_pv = 0.0;
  e.var_v = n.velocity_sigma_mps * n.velocity_sigma_mps;
}

/// Predicts to t_ns and takes the measurement in (see the file comment).
void correct(TrackEstimate& e, const Eigen::Vector3d& p, const Eigen::Vector3d& v, std::uint64_t t_ns,
             const TrackNoise& n) {
  const double dt = hal::seconds_of(t_ns - e.t_ns);
  const double qa = n.acceleration_sigma_mps2 * n.acceleration_sigma_mps2;
  // Predict.
  const Eigen::Vector3d x = e.position_m + e.velocity_mps * dt;
  double pp = e.var_p + 2.0 * dt * e.cov_pv + dt * dt * e.var_v + qa * dt * dt * dt * dt / 4.0;
  double pv = e.cov_pv + dt * e.var_v + qa * dt * dt * dt / 2.0;
  double vv = e.var_v + qa * dt * dt;
  // Gate: a measurement this far from the prediction is another object.
  const double gate = n.gate_m + 5.0 * std::sqrt(pp + n.position_sigma_m * n.position_sigma_m);
  if ((p - x).norm() > gate) {
    start(e, e.track, p, v, t_ns, n);
    return;
  }
  // Update with both measurements: K = P S^-1, S = P + R.
  const double s_pp = pp + n.position_sigma_m * n.position_sigma_m,
               s_vv = vv + n.velocity_sigma_mps * n.velocity_sigma_mps;
  const double det = s_pp * s_vv - pv * pv;
  const double i_pp = s_vv / det, i_pv = -pv / det, i_vv = s_pp / det;  // S^-1
  const double k_pp = pp * i_pp + pv * i_pv, k_pv = pp * i_pv + pv * i_vv;
  const double k_vp = pv * i_pp + vv * i_pv, k_vv = pv * i_pv + vv * i_vv;
  const Eigen::Vector3d dp = p - x, dv = v - e.velocity_mps;
  e.position_m = x + k_pp * dp + k_pv * dv;
  e.velocity_mps = e.velocity_mps + k_vp * dp + k_vv * dv;
  // P <- (I - K) P.
  const double npp = (1.0 - k_pp) * pp - k_pv * pv, npv = (1.0 - k_pp) * pv - k_pv * vv;
  const double nvv = -k_vp * pv + (1.0 - k_vv) * vv;
  e.var_p = npp;
  e.cov_pv = npv;
  e.var_v = nvv;
  e.t_ns = t_ns;
}

}  // namespace

bool valid(const TrackNoise& n) noexcept {
  return std::isfinite(n.position_sigma_m) && n.position_sigma_m > 0.0 && std::isfinite(n.velocity_sigma_mps) &&
         n.velocity_sigma_mps > 0.0 && std::isfinite(n.acceleration_sigma_mps2) && n.acceleration_sigma_mps2 >= 0.0 &&
         std::isfinite(n.gate_m) && n.gate_m >= 0.0;
}

bool TrackFilters::configure(const TrackNoise& noise) noexcept {
  clear();
  if (!valid(noise)) {
    noise_ = TrackNoise{};  // never a filter that divides by zero
    return false;
  }
  noise_ = noise;
  return true;
}

void TrackFilters::clear() noexcept {
  for (TrackEstimate& e : tracks_) e = TrackEstimate{};
}

const TrackEstimate* TrackFilters::find(std::uint8_t track) const noexcept {
  for (const TrackEstimate& e : tracks_) {
    if (e.valid && e.track == track) return &e;
  }
  return nullptr;
}

void TrackFilters::update(const std::uint8_t* tracks, const Eigen::Vector3d* positions,
                          const Eigen::Vector3d* velocities, int n, std::uint64_t t_ns) noexcept {
  if (n > kMaxObstacles) n = kMaxObstacles;  // the capacity: a list beyond it is refused before it gets here
  // What the list no longer holds is no longer followed.
  for (TrackEstimate& e : tracks_) {
    bool listed = false;
    for (int i = 0; i < n && !listed; ++i) listed = e.valid && tracks[i] == e.track;
    if (!listed) e.valid = false;
  }
  for (int i = 0; i < n; ++i) {
    TrackEstimate* e = nullptr;
    for (TrackEstimate& t : tracks_) {
      if (t.valid && t.track == tracks[i]) e = &t;
    }
    if (e != nullptr) {
      if (t_ns > e->t_ns) correct(*e, positions[i], velocities[i], t_ns, noise_);
      continue;
    }
    for (TrackEstimate& t : tracks_) {
      if (!t.valid) {
        start(t, tracks[i], positions[i], velocities[i], t_ns, noise_);
        break;
      }
    }
  }
}

}  // namespace cfk::node
