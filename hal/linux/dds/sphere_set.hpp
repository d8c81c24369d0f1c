#pragma once

#include <cstdint>

#include "proto/frames.hpp"

/// The spheres of a cfk_msgs/SphereSet sample (hal/linux/dds/msg/cfk_msgs/msg/SphereSet.idl): a
/// flat sequence of float64, kValuesPerSphere to a sphere. The one place the layout is written:
/// the exchange, and the tools and tests that write sets as a peer would, read and fill it here.
namespace cfk::dds {

constexpr int kValuesPerSphere = 7;  ///< centre x, y, z (m), velocity x, y, z (m/s), radius (m)
constexpr std::uint32_t kMaxSphereValues = kValuesPerSphere * kMaxBroadcastSpheres;
static_assert(kMaxSphereValues == 420, "SphereSet.idl bounds the sequence at 420 values");

inline void put_sphere(const proto::BroadcastSphere& s, double* values) noexcept {
  values[0] = s.center_m[0];
  values[1] = s.center_m[1];
  values[2] = s.center_m[2];
  values[3] = s.velocity_mps[0];
  values[4] = s.velocity_mps[1];
  values[5] = s.velocity_mps[2];
  values[6] = s.radius_m;
}

[[nodiscard]] inline proto::BroadcastSphere get_sphere(const double* values) noexcept {
  return proto::BroadcastSphere{{values[0], values[1], values[2]}, {values[3], values[4], values[5]}, values[6]};
}

/// The number of spheres `length` values hold: -1 unless 1..kMaxBroadcastSpheres whole spheres.
[[nodiscard]] constexpr int spheres_in(std::uint32_t length) noexcept {
  return length < kValuesPerSphere || length > kMaxSphereValues || length % kValuesPerSphere != 0
             ? -1
             : static_cast<int>(length / kValuesPerSphere);
}

}  // namespace cfk::dds
