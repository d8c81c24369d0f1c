#pragma once

#include <cstddef>
#include <cstdio>

#include "control/controller.hpp"

/// The per-cycle CSV and the 3-D geometry snapshots that tools/plot reads. One writer for
/// cfk-run (kinematic plant) and cfk-controller (over CAN), so both runs plot the same way.

namespace cfk::record {

/// A read-only view of contiguous elements (C++17 has no std::span): what the writers take, so a
/// program's loop passes its fixed arrays or vectors as they are, allocating nothing.
template <class T>
class View {
 public:
  constexpr View(const T* data, std::size_t size) noexcept : data_(data), size_(size) {}
  template <class Container>
  constexpr View(const Container& c) noexcept : data_(c.data()), size_(static_cast<std::size_t>(c.size())) {}  // NOLINT
  [[nodiscard]] constexpr std::size_t size() const noexcept { return size_; }
  constexpr const T& operator[](std::size_t i) const noexcept { return data_[i]; }
  [[nodiscard]] constexpr const T* begin() const noexcept { return data_; }
  [[nodiscard]] constexpr const T* end() const noexcept { return data_ + size_; }

 private:
  const T* data_;
  std::size_t size_;
};

/// Every cycle: each arm's joints and joint velocities, the cfk planner's diagnostics (rows
/// binding, violation, sphere clearance, QP iterations), target, tool, status and the paper
/// planner's psi diagnostics, the obstacles, the exact clearance (NaN when the writer does not
/// know it) and the cycle's time.
class CycleCsv {
 public:
  /// `obstacles` columns: a row with fewer obstacles leaves the rest empty, one with more drops them.
  CycleCsv(std::FILE* file, int arms, int obstacles);
  /// `q`, `qd`: the joints and velocities the row reports (after the step for cfk-run, measured for the controller).
  void row(double t_s, const control::Controller& controller, const control::Inputs& inputs,
           const control::Outputs& outputs, View<JointVector> q, View<JointVector> qd,
           View<control::Obstacle> obstacles, double min_clearance_m, double cycle_us);

 private:
  std::FILE* file_;
  int arms_;
  int obstacles_;
};

/// Snapshots of every arm's collision cylinders and spheres and of the obstacles at time t.
class GeometryCsv {
 public:
  explicit GeometryCsv(std::FILE* file);
  void snapshot(double t_s, const control::Controller& controller, View<JointVector> q,
                View<control::Obstacle> obstacles);

 private:
  std::FILE* file_;
};

}  // namespace cfk::record
