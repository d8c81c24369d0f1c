#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "config.hpp"

/// The controller's filter of the tracker's objects (issue 19): each object the tracker follows
/// (one track identity from list to list) is estimated by a constant-velocity Kalman filter from
/// its measured positions and velocities, each placed at the time it was measured. The noise of a
/// tracker's positions (5 mm in the simulated one) otherwise reaches the rows as the obstacle
/// jumping about, and the arm with it; a fast object's velocity is the filter's, not one list's.
///
/// Per axis the state is (position, velocity); every axis has the same covariance (the noises are
/// isotropic), so one 2x2 covariance a track serves all three:
///   predict over dt:  x <- F x, P <- F P F^T + q_a^2 [dt^4/4, dt^3/2; dt^3/2, dt^2], F = [1, dt; 0, 1]
///   update with z = (measured position, measured velocity), R = diag(sigma_p^2, sigma_v^2):
///                     S = P + R, K = P S^-1, x <- x + K (z - x), P <- (I - K) P.
/// A measurement further from the prediction than the gate starts the track again (the identity
/// went to another object). No heap, no OS: times are the caller's (ns).

namespace cfk::node {

struct TrackNoise {
  double position_sigma_m = 0.005;       ///< the tracker's position noise (1 sigma)
  double velocity_sigma_mps = 0.05;      ///< its velocity noise
  double acceleration_sigma_mps2 = 2.0;  ///< how much an object's velocity may change (a walker starts at 2 m/s^2)
  double gate_m = 0.1;                   ///< beyond this (and 5 sigma) from the prediction: another object
};

/// One tracked object's estimate at time t_ns.
struct TrackEstimate {
  bool valid = false;
  std::uint8_t track = 0;
  std::uint64_t t_ns = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  double var_p = 0.0, cov_pv = 0.0, var_v = 0.0;  ///< per axis (m^2, m^2/s, m^2/s^2)
};

/// The filters of every object the tracker follows (at most kMaxObstacles at once).
/// Whether the noises make a filter (positive, finite sigmas of position and velocity).
[[nodiscard]] bool valid(const TrackNoise& noise) noexcept;

class TrackFilters {
 public:
  /// False (and the default noises used) when `noise` is not valid().
  [[nodiscard]] bool configure(const TrackNoise& noise) noexcept;
  void clear() noexcept;

  /// One list's measurements, all taken at t_ns: `tracks[i]` the identity of obstacle i (every one
  /// different, none kNoTrack). Tracks not in the list are dropped; one not seen before starts from its
  /// measurement; a list older than a track's estimate leaves it as it is.
  void update(const std::uint8_t* tracks, const Eigen::Vector3d* positions, const Eigen::Vector3d* velocities, int n,
              std::uint64_t t_ns) noexcept;

  /// The estimate of `track`, or nullptr when it is not followed.
  [[nodiscard]] const TrackEstimate* find(std::uint8_t track) const noexcept;

 private:
  TrackNoise noise_{};
  std::array<TrackEstimate, kMaxObstacles> tracks_{};
};

}  // namespace cfk::node
