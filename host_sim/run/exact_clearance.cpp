#include "run/exact_clearance.hpp"

#include <algorithm>
#include <exception>
#include <memory>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

namespace cfk::sim {
namespace {

using Shape = std::shared_ptr<fcl::CollisionGeometryd>;

Shape shape_of(const PrimitiveTable& p) {
  switch (p.kind) {
    case PrimitiveKind::kCylinder:
      return std::make_shared<fcl::Cylinderd>(p.size_m[0], p.size_m[1]);
    case PrimitiveKind::kSphere:
      return std::make_shared<fcl::Sphered>(p.size_m[0]);
    case PrimitiveKind::kBox:
      return std::make_shared<fcl::Boxd>(p.size_m[0], p.size_m[1], p.size_m[2]);
  }
  return nullptr;
}

fcl::Transform3d to_fcl(const Pose& pose) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = pose.R;
  t.translation() = pose.p;
  return t;
}

}  // namespace

struct ExactClearance::Impl {
  struct Part {
    int arm;   ///< -1 for base-fixed
    int body;  ///< arm body, or robot index for base-fixed
    Pose local;
    Shape shape;
  };
  std::vector<Part> arm_parts;
  std::vector<int> robot_of;                                                    ///< per arm: its robot
  std::vector<std::pair<int, std::unique_ptr<fcl::CollisionObjectd>>> statics;  // (robot, object)
};

ExactClearance::ExactClearance(const control::Setup& setup) : impl_(new Impl) {
  CellLayout layout;
  if (!make_cell_layout(setup.robot_type, setup.num_robots, layout)) return;
  for (int r = 0; r < setup.num_robots; ++r) {
    const RobotTable& robot = *robot_model(setup.robot_type[static_cast<unsigned>(r)]).robot;
    for (int side = 0; side < layout.arms_of(r); ++side) {
      const ArmTable& arm = robot.arms[static_cast<unsigned>(side)];
      for (int k = 0; k < kNumJoints; ++k) {
        const BodyTable& body = arm.bodies[static_cast<unsigned>(k)];
        for (int p = 0; p < body.num_primitives; ++p) {
          const PrimitiveTable& prim = body.primitives[static_cast<unsigned>(p)];
          impl_->arm_parts.push_back({layout.arm(r, side), k, pose_from_table(prim.pose), shape_of(prim)});
        }
      }
    }
    for (int p = 0; p < robot.num_static_primitives; ++p) {
      const PrimitiveTable& prim = robot.static_primitives[static_cast<unsigned>(p)];
      const Pose world = setup.robot_base[static_cast<unsigned>(r)] * pose_from_table(prim.pose);
      impl_->statics.emplace_back(r, std::make_unique<fcl::CollisionObjectd>(shape_of(prim), to_fcl(world)));
    }
  }
  impl_->robot_of.assign(layout.robot_of.begin(), layout.robot_of.begin() + layout.num_arms);
}

ExactClearance::~ExactClearance() { delete impl_; }

ClearanceReport ExactClearance::measure(const std::vector<ArmModel>& models, const std::vector<JointVector>& q,
                                        const std::vector<control::Obstacle>& obstacles) const {
  std::vector<ArmData> data(models.size());
  for (std::size_t a = 0; a < models.size(); ++a) forward_kinematics(models[a], data[a], q[a]);
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> parts;
  for (const auto& part : impl_->arm_parts) {
    const Pose world = data[static_cast<std::size_t>(part.arm)].body[static_cast<unsigned>(part.body)] * part.local;
    parts.push_back(std::make_unique<fcl::CollisionObjectd>(part.shape, to_fcl(world)));
  }
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> spheres;
  for (const auto& o : obstacles) {
    fcl::Transform3d t = fcl::Transform3d::Identity();
    t.translation() = o.center_m;
    spheres.push_back(std::make_unique<fcl::CollisionObjectd>(std::make_shared<fcl::Sphered>(o.radius_m), t));
  }

  ClearanceReport report;
  const auto& arm_parts = impl_->arm_parts;
  auto account = [&](const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b, std::size_t i, ClearancePair pair,
                     int other, int other_body) {
    fcl::DistanceRequestd request;
    request.enable_signed_distance = true;
    fcl::DistanceResultd result;
    double d = 0.0;
    try {
      fcl::distance(&a, &b, request, result);
      d = result.min_distance;
    } catch (const std::exception&) {
      // FCL 0.7's signed distance (libccd EPA) throws on some deeply overlapping cylinder pairs
      // ("origin is outside of the polytope"): fall back to the boolean test; depth unknown (0).
      fcl::CollisionRequestd creq;
      fcl::CollisionResultd cres;
      fcl::collide(&a, &b, creq, cres);
      if (cres.isCollision()) {
        d = 0.0;
      } else {
        fcl::DistanceRequestd unsigned_request;
        fcl::DistanceResultd unsigned_result;
        fcl::distance(&a, &b, unsigned_request, unsigned_result);
        d = unsigned_result.min_distance;
      }
    }
    if (d < report.min_distance_m) {
      report.min_distance_m = d;
      report.nearest = pair;
      report.arm = arm_parts[i].arm;
      report.body = arm_parts[i].body;
      report.other = other;
      report.other_body = other_body;
    }
    if (d <= 0.0) ++report.contacts;
    double& by_pair = report.min_by_pair_m[static_cast<std::size_t>(pair)];
    by_pair = std::min(by_pair, d);
  };
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const auto& pi = impl_->arm_parts[i];
    for (std::size_t o = 0; o < spheres.size(); ++o) {
      account(*parts[i], *spheres[o], i, ClearancePair::kArmObstacle, static_cast<int>(o), -1);
    }
    for (const auto& [robot, object] : impl_->statics) {
      // An arm's shoulder is mounted on its own torso: body 0 against its own robot is not a pair.
      if (robot == impl_->robot_of[static_cast<std::size_t>(pi.arm)] && pi.body == 0) continue;
      account(*parts[i], *object, i, ClearancePair::kArmBody, robot, -1);
    }
    for (std::size_t j = i + 1; j < parts.size(); ++j) {
      const auto& pj = arm_parts[j];
      if (pj.arm != pi.arm) account(*parts[i], *parts[j], i, ClearancePair::kArmArm, pj.arm, pj.body);
    }
  }
  return report;
}

}  // namespace cfk::sim
