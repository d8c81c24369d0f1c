#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "extract.hpp"

/// Sphere models derived from a robot's collision primitives by the rules of a .spheres file.

namespace cfk::codegen {

struct Sphere {
  int body;  ///< arm body 0..6, or -1 for base-fixed
  Eigen::Vector3d center_m;
  double radius_m;
};

struct SphereSet {
  std::string name;
  std::vector<std::vector<Sphere>> arms;  ///< per arm
  std::vector<Sphere> statics;
  /// Per arm, per arm sphere: bit j set when static sphere j is ignored for it.
  std::vector<std::vector<std::uint32_t>> static_masks;
};

/// Parses `path` and builds its sphere sets for `robot`. Throws InputError naming the line.
std::vector<SphereSet> build_sphere_sets(const std::string& path, const Robot& robot);

}  // namespace cfk::codegen
