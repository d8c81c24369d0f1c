#include "spheres.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>

namespace cfk::codegen {
namespace {

/// Distance from `c` to the farthest point of a cylinder (axis from a to b, radius r): the
/// farthest points lie on the rim circles.
double farthest_on_cylinder(const Eigen::Vector3d& c, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
  const Eigen::Vector3d u = (b - a).normalized();
  double worst = 0.0;
  for (const Eigen::Vector3d& end : {a, b}) {
    const Eigen::Vector3d d = end - c;
    const double h = d.dot(u);
    const double rho = (d - h * u).norm();
    worst = std::max(worst, std::sqrt(h * h + (rho + r) * (rho + r)));
  }
  return worst;
}

void cylinder_axis(const Primitive& p, Eigen::Vector3d& a, Eigen::Vector3d& b) {
  const Eigen::Vector3d half = p.pose.linear().col(2) * (0.5 * p.size_m[1]);
  a = p.pose.translation() - half;
  b = p.pose.translation() + half;
}

/// The farthest point of any primitive from c (boxes: corners; spheres: centre + radius).
double farthest(const Eigen::Vector3d& c, const Primitive& p) {
  switch (p.kind) {
    case PrimitiveKind::kSphere:
      return (p.pose.translation() - c).norm() + p.size_m[0];
    case PrimitiveKind::kCylinder: {
      Eigen::Vector3d a, b;
      cylinder_axis(p, a, b);
      return farthest_on_cylinder(c, a, b, p.size_m[0]);
    }
    case PrimitiveKind::kBox: {
      double worst = 0.0;
      for (int corner = 0; corner < 8; ++corner) {
        const Eigen::Vector3d local(((corner & 1) ? 0.5 : -0.5) * p.size_m[0],
                                    ((corner & 2) ? 0.5 : -0.5) * p.size_m[1],
                                    ((corner & 4) ? 0.5 : -0.5) * p.size_m[2]);
        worst = std::max(worst, (p.pose * local - c).norm());
      }
      return worst;
    }
  }
  return 0.0;
}

/// One sphere around all primitives: centred on the middle of their extreme points along the
/// dominant direction (exact for collinear cylinders), radius to the farthest point.
Sphere enclose_all(int body, const std::vector<Primitive>& prims) {
  std::vector<Eigen::Vector3d> anchors;
  for (const auto& p : prims) {
    if (p.kind == PrimitiveKind::kCylinder) {
      Eigen::Vector3d a, b;
      cylinder_axis(p, a, b);
      anchors.push_back(a);
      anchors.push_back(b);
    } else {
      anchors.push_back(p.pose.translation());
    }
  }
  // The two anchors farthest apart span the body; centre between them.
  Eigen::Vector3d lo = anchors.front(), hi = anchors.front();
  double span = -1.0;
  for (const auto& x : anchors) {
    for (const auto& y : anchors) {
      if ((x - y).norm() > span) {
        span = (x - y).norm();
        lo = x;
        hi = y;
      }
    }
  }
  const Eigen::Vector3d c = 0.5 * (lo + hi);
  double r = 0.0;
  for (const auto& p : prims) r = std::max(r, farthest(c, p));
  return Sphere{body, c, r};
}

/// Slices a cylinder into n pieces of half-length <= half_m; one enclosing sphere per slice.
void slice_cylinder(int body, const Primitive& p, double half_m, std::vector<Sphere>& out) {
  Eigen::Vector3d a, b;
  cylinder_axis(p, a, b);
  const double length = p.size_m[1];
  const int n = std::max(1, static_cast<int>(std::ceil(length / (2.0 * half_m) - 1e-9)));
  const double h = 0.5 * length / n;
  const double r = std::sqrt(p.size_m[0] * p.size_m[0] + h * h);
  for (int i = 0; i < n; ++i) out.push_back(Sphere{body, a + (b - a) * ((i + 0.5) / n), r});
}

/// Covers a primitive: cylinders in slices of half-length <= half_m, boxes in cells of edge
/// <= 2 half_m, spheres by themselves.
void cover(int body, const Primitive& p, double half_m, std::vector<Sphere>& out) {
  if (p.kind == PrimitiveKind::kSphere) {
    out.push_back(Sphere{body, p.pose.translation(), p.size_m[0]});
    return;
  }
  if (p.kind == PrimitiveKind::kCylinder) {
    slice_cylinder(body, p, half_m, out);
    return;
  }
  int n[3];
  double cell[3];
  for (int k = 0; k < 3; ++k) {
    const double edge = p.size_m[static_cast<std::size_t>(k)];
    n[k] = std::max(1, static_cast<int>(std::ceil(edge / (2.0 * half_m) - 1e-9)));
    cell[k] = edge / n[k];
  }
  const double r = 0.5 * std::sqrt(cell[0] * cell[0] + cell[1] * cell[1] + cell[2] * cell[2]);
  for (int i = 0; i < n[0]; ++i) {
    for (int j = 0; j < n[1]; ++j) {
      for (int k = 0; k < n[2]; ++k) {
        const Eigen::Vector3d local(-0.5 * p.size_m[0] + (i + 0.5) * cell[0], -0.5 * p.size_m[1] + (j + 0.5) * cell[1],
                                    -0.5 * p.size_m[2] + (k + 0.5) * cell[2]);
        out.push_back(Sphere{body, p.pose * local, r});
      }
    }
  }
}

/// Body frames of `arm` at joints q (base frame), from the extracted chain.
std::vector<Eigen::Isometry3d> body_frames(const Arm& arm, const std::array<double, kNumJoints>& q) {
  std::vector<Eigen::Isometry3d> out;
  Eigen::Isometry3d T = arm.mount;
  for (int k = 0; k < kNumJoints; ++k) {
    const Joint& j = arm.joints[static_cast<std::size_t>(k)];
    T = T * j.origin * Eigen::AngleAxisd(q[static_cast<std::size_t>(k)], j.axis);
    out.push_back(T);
  }
  return out;
}

/// Bit j set: static sphere j overlaps the arm sphere in every one of `samples` configurations
/// drawn over the joint ranges (a deterministic grid-like sequence), so the pair is ignored.
std::uint32_t always_overlapping(const Arm& arm, const Sphere& s, const std::vector<Sphere>& statics) {
  std::uint32_t mask = statics.size() >= 32 ? 0xFFFFFFFFu : ((1u << statics.size()) - 1u);
  constexpr int kSamples = 4096;
  for (int i = 0; i < kSamples && mask != 0; ++i) {
    std::array<double, kNumJoints> q{};
    for (int k = 0; k < kNumJoints; ++k) {
      // Van der Corput-style fractions per joint: covers the ranges without a random generator.
      const double f = std::fmod((i + 1) * (0.6180339887498949 + 0.1 * k), 1.0);
      const Joint& j = arm.joints[static_cast<std::size_t>(k)];
      q[static_cast<std::size_t>(k)] = j.lower_rad + f * (j.upper_rad - j.lower_rad);
    }
    const Eigen::Vector3d c = body_frames(arm, q)[static_cast<std::size_t>(s.body)] * s.center_m;
    for (std::size_t j = 0; j < statics.size(); ++j) {
      if ((c - statics[j].center_m).norm() >= s.radius_m + statics[j].radius_m) mask &= ~(1u << j);
    }
  }
  return mask;
}

}  // namespace

std::vector<SphereSet> build_sphere_sets(const std::string& path, const Robot& robot) {
  std::ifstream file(path);
  if (!file) throw InputError(path + ": cannot open file");
  std::vector<SphereSet> sets;
  double static_half = -1.0;
  std::string line;
  int number = 0;
  while (std::getline(file, line)) {
    ++number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::string keyword;
    if (!(words >> keyword)) continue;
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (keyword == "static") {
      if (!(words >> static_half) || !(static_half > 0.0))
        throw InputError(where + "'static' needs a positive half-length (m)");
      continue;
    }
    if (keyword != "set") throw InputError(where + "unknown keyword '" + keyword + "' (expected 'set' or 'static')");
    SphereSet set;
    std::string rule;
    if (!(words >> set.name >> rule))
      throw InputError(where + "'set' needs NAME and a rule (per_body or per_cylinder)");
    double half = 0.0;
    if (rule == "per_cylinder" && !(words >> half && half > 0.0)) {
      throw InputError(where + "per_cylinder needs a positive slice half-length (m)");
    }
    if (rule != "per_body" && rule != "per_cylinder") throw InputError(where + "unknown rule '" + rule + "'");
    for (const Arm& arm : robot.arms) {
      std::vector<Sphere> spheres;
      for (int k = 0; k < kNumJoints; ++k) {
        const auto& prims = arm.bodies[static_cast<std::size_t>(k)].primitives;
        if (prims.empty()) continue;
        if (rule == "per_body") {
          spheres.push_back(enclose_all(k, prims));
        } else {
          for (const auto& p : prims) {
            if (p.kind == PrimitiveKind::kCylinder) {
              slice_cylinder(k, p, half, spheres);
            } else {
              cover(k, p, half, spheres);
            }
          }
        }
      }
      if (spheres.size() > static_cast<std::size_t>(kMaxSpheresPerArm)) {
        throw InputError(where + "set '" + set.name + "' needs " + std::to_string(spheres.size()) +
                         " spheres for arm '" + arm.spec.name + "'; kMaxSpheresPerArm is " +
                         std::to_string(kMaxSpheresPerArm));
      }
      set.arms.push_back(spheres);
    }
    sets.push_back(set);
  }
  if (sets.empty()) throw InputError(path + ": no 'set' lines");
  if (!(static_half > 0.0)) throw InputError(path + ": no 'static' line");
  std::vector<Sphere> statics;
  for (const auto& p : robot.static_primitives) cover(-1, p, static_half, statics);
  if (statics.size() > static_cast<std::size_t>(kMaxStaticSpheres)) {
    throw InputError(path + ": the static primitives need " + std::to_string(statics.size()) +
                     " spheres; kMaxStaticSpheres is " + std::to_string(kMaxStaticSpheres));
  }
  for (auto& set : sets) {
    set.statics = statics;
    set.static_masks.resize(set.arms.size());
    for (std::size_t a = 0; a < set.arms.size(); ++a) {
      for (const auto& s : set.arms[a]) set.static_masks[a].push_back(always_overlapping(robot.arms[a], s, statics));
    }
  }
  return sets;
}

}  // namespace cfk::codegen
