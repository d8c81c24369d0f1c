#include "extract.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <urdf_parser/urdf_parser.h>

#include "proto/layout.hpp"

namespace cfk::codegen {
namespace {

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  out.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  out.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return out;
}

const char* type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

/// Collects the links rigidly attached to `root` (through fixed joints only), each with its
/// transform from `root`'s frame.
void rigid_set(const urdf::LinkConstSharedPtr& root, const Eigen::Isometry3d& from_root,
               std::vector<std::pair<urdf::LinkConstSharedPtr, Eigen::Isometry3d>>& out) {
  for (const auto& [link, pose] : out) {
    if (link == root) throw InputError("fixed joints below link '" + root->name + "' form a loop");
  }
  out.emplace_back(root, from_root);
  for (const auto& joint : root->child_joints) {
    if (joint->type != urdf::Joint::FIXED) continue;
    // child_joints and child_links are filled in the same order by urdfdom's initTree.
    for (const auto& child : root->child_links) {
      if (child->name == joint->child_link_name) {
        rigid_set(child, from_root * to_isometry(joint->parent_to_joint_origin_transform), out);
      }
    }
  }
}

void add_primitives(const urdf::LinkConstSharedPtr& link, const Eigen::Isometry3d& link_in_frame,
                    std::vector<Primitive>& out, std::vector<std::string>& warnings) {
  for (const auto& collision : link->collision_array) {
    if (!collision || !collision->geometry) continue;
    Primitive p{PrimitiveKind::kSphere, link_in_frame * to_isometry(collision->origin), {0, 0, 0}};
    switch (collision->geometry->type) {
      case urdf::Geometry::SPHERE: {
        const auto& s = dynamic_cast<const urdf::Sphere&>(*collision->geometry);
        p.kind = PrimitiveKind::kSphere;
        p.size_m = {s.radius, 0.0, 0.0};
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = dynamic_cast<const urdf::Cylinder&>(*collision->geometry);
        p.kind = PrimitiveKind::kCylinder;
        p.size_m = {c.radius, c.length, 0.0};
        break;
      }
      case urdf::Geometry::BOX: {
        const auto& b = dynamic_cast<const urdf::Box&>(*collision->geometry);
        p.kind = PrimitiveKind::kBox;
        p.size_m = {b.dim.x, b.dim.y, b.dim.z};
        break;
      }
      default:
        warnings.push_back("link '" + link->name + "': mesh collision skipped (cfk needs box, cylinder or sphere)");
        continue;
    }
    for (double s : p.size_m) {
      if (!std::isfinite(s) || s < 0.0) {
        throw InputError("link '" + link->name + "': collision primitive has a negative or non-finite size");
      }
    }
    out.push_back(p);
  }
}

/// Lumps the inertials of a rigid set into the root's frame (parallel-axis theorem).
Inertial lump(const std::vector<std::pair<urdf::LinkConstSharedPtr, Eigen::Isometry3d>>& links) {
  Inertial out;
  struct Part {
    double m;
    Eigen::Vector3d c;
    Eigen::Matrix3d I;
  };
  std::vector<Part> parts;
  for (const auto& [link, pose] : links) {
    if (!link->inertial) continue;
    const auto& in = *link->inertial;
    const Eigen::Isometry3d frame = pose * to_isometry(in.origin);
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    parts.push_back({in.mass, frame.translation(), frame.linear() * I * frame.linear().transpose()});
    out.mass_kg += in.mass;
  }
  if (out.mass_kg <= 0.0) return out;
  for (const auto& p : parts) out.com_m += p.m * p.c;
  out.com_m /= out.mass_kg;
  for (const auto& p : parts) {
    const Eigen::Vector3d d = p.c - out.com_m;
    out.inertia_kgm2 += p.I + p.m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  return out;
}

/// The arm's neutral posture: the spec's, checked against the limits, or the limits' midpoint.
void set_neutral(Arm& arm, const std::string& path) {
  const std::vector<double>& given = arm.spec.neutral_rad;
  if (!given.empty() && given.size() != static_cast<std::size_t>(kNumJoints)) {
    throw InputError(path + ": arm '" + arm.spec.name + "': the neutral posture has " + std::to_string(given.size()) +
                     " values; the arm has " + std::to_string(kNumJoints) + " joints");
  }
  for (std::size_t k = 0; k < static_cast<std::size_t>(kNumJoints); ++k) {
    const Joint& j = arm.joints[k];
    const double q = given.empty() ? 0.5 * (j.lower_rad + j.upper_rad) : given[k];
    if (!(q >= j.lower_rad && q <= j.upper_rad)) {
      throw InputError(path + ": arm '" + arm.spec.name + "': neutral " + std::to_string(q) + " rad of joint '" +
                       j.name + "' is outside its limits [" + std::to_string(j.lower_rad) + ", " +
                       std::to_string(j.upper_rad) + "]");
    }
    arm.neutral_rad[k] = q;
  }
}

Arm extract_arm(const urdf::ModelInterface& model, const ArmSpec& spec, const std::string& path,
                std::vector<std::string>& warnings) {
  const auto base = model.getLink(spec.base_link);
  if (!base) throw InputError(path + ": arm '" + spec.name + "': no link named '" + spec.base_link + "'");
  const auto tip = model.getLink(spec.tip_link);
  if (!tip) throw InputError(path + ": arm '" + spec.name + "': no link named '" + spec.tip_link + "'");

  std::vector<urdf::JointConstSharedPtr> chain;  // base -> tip
  // urdfdom accepts joints that form a loop away from the root; a walk up from the tip is bounded
  // by the number of links (found by fuzzing: it used to go round for ever).
  const std::size_t max_depth = model.links_.size();
  for (auto link = tip; link != base; link = link->getParent()) {
    if (!link->parent_joint) {
      throw InputError(path + ": arm '" + spec.name + "': link '" + spec.tip_link + "' is not below link '" +
                       spec.base_link + "'");
    }
    if (chain.size() >= max_depth) {
      throw InputError(path + ": arm '" + spec.name + "': the joints above link '" + spec.tip_link +
                       "' form a loop (a kinematic tree has none)");
    }
    chain.insert(chain.begin(), link->parent_joint);
  }

  std::ostringstream movable;
  int num_movable = 0;
  bool all_revolute = true;
  for (const auto& joint : chain) {
    if (joint->type == urdf::Joint::FIXED) continue;
    movable << (num_movable ? ", " : "") << joint->name << " (" << type_name(joint->type) << ")";
    ++num_movable;
    all_revolute = all_revolute && joint->type == urdf::Joint::REVOLUTE;
  }
  for (const auto& joint : chain) {
    if (joint->mimic) {
      throw InputError(path + ": arm '" + spec.name + "': joint '" + joint->name + "' mimics joint '" +
                       joint->mimic->joint_name + "'; cfk needs 7 independent revolute joints");
    }
  }
  if (num_movable != kNumJoints || !all_revolute) {
    throw InputError(path + ": arm '" + spec.name + "': chain " + spec.base_link + " -> " + spec.tip_link + " has " +
                     std::to_string(num_movable) + " movable joints [" + movable.str() + "]; cfk needs exactly " +
                     std::to_string(kNumJoints) + " revolute joints");
  }

  Arm arm;
  arm.spec = spec;
  Eigen::Isometry3d pending = Eigen::Isometry3d::Identity();  // fixed joints since the last body
  bool mounted = false;
  int k = 0;
  for (const auto& joint : chain) {
    const Eigen::Isometry3d origin = to_isometry(joint->parent_to_joint_origin_transform);
    if (joint->type == urdf::Joint::FIXED) {
      pending = pending * origin;
      continue;
    }
    if (!joint->limits) throw InputError(path + ": joint '" + joint->name + "' has no <limit>");
    const auto& lim = *joint->limits;
    if (!(lim.lower < lim.upper) || !(lim.velocity > 0.0) || !(lim.effort > 0.0) || !std::isfinite(lim.lower) ||
        !std::isfinite(lim.upper)) {
      throw InputError(path + ": joint '" + joint->name +
                       "': <limit> needs finite lower < upper and velocity, effort > 0");
    }
    // The CAN frames carry positions, velocities and efforts in 16 bits (firmware/DESIGN.md §4): a
    // position beyond them goes one turn round, so a joint's range must be less than a turn.
    // (the controller accepts measured velocities up to 1.5 x the limit: those must fit too)
    constexpr double kMaxVelocity_radps = 32766.0 * proto::kVelocityLsb_radps / 1.5;
    constexpr double kMaxEffort_nm = 32766.0 * proto::kEffortLsb_nm;
    if (lim.upper - lim.lower > proto::kMaxJointSpan_rad || std::abs(lim.lower) > proto::kMaxJointSpan_rad ||
        std::abs(lim.upper) > proto::kMaxJointSpan_rad || lim.velocity > kMaxVelocity_radps ||
        lim.effort > kMaxEffort_nm) {
      throw InputError(path + ": joint '" + joint->name + "': its limits [" + std::to_string(lim.lower) + ", " +
                       std::to_string(lim.upper) + "] rad, " + std::to_string(lim.velocity) + " rad/s, " +
                       std::to_string(lim.effort) + " Nm pass what the CAN frames carry (a range and limits within " +
                       std::to_string(proto::kMaxJointSpan_rad) + " rad, " + std::to_string(kMaxVelocity_radps) +
                       " rad/s, " + std::to_string(kMaxEffort_nm) + " Nm)");
    }
    const Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
    if (!(axis.norm() > 1e-12)) throw InputError(path + ": joint '" + joint->name + "' has a zero axis");
    if (!mounted) {
      arm.mount = pending;
      pending = Eigen::Isometry3d::Identity();
      mounted = true;
    }
    Joint& j = arm.joints[static_cast<std::size_t>(k)];
    j.name = joint->name;
    j.origin = pending * origin;
    j.axis = axis.normalized();
    j.lower_rad = lim.lower;
    j.upper_rad = lim.upper;
    j.velocity_radps = lim.velocity;
    j.effort_nm = lim.effort;
    pending = Eigen::Isometry3d::Identity();

    // The body: the child link and everything fixed to it; the next chain joint hangs off one
    // of those links, reached through the fixed joints that `pending` accumulates.
    const auto child = model.getLink(joint->child_link_name);
    std::vector<std::pair<urdf::LinkConstSharedPtr, Eigen::Isometry3d>> links;
    rigid_set(child, Eigen::Isometry3d::Identity(), links);
    Body& body = arm.bodies[static_cast<std::size_t>(k)];
    body.link = child->name;
    body.inertial = lump(links);
    for (const auto& [link, pose] : links) add_primitives(link, pose, body.primitives, warnings);
    if (body.primitives.size() > static_cast<std::size_t>(kMaxPrimitivesPerBody)) {
      throw InputError(path + ": body '" + child->name + "' has " + std::to_string(body.primitives.size()) +
                       " collision primitives; kMaxPrimitivesPerBody is " + std::to_string(kMaxPrimitivesPerBody));
    }
    ++k;
  }
  arm.tool = pending;
  set_neutral(arm, path);
  return arm;
}

}  // namespace

Robot extract_robot(const std::string& urdf_path, const std::string& robot_name, const std::vector<ArmSpec>& arms) {
  std::ifstream file(urdf_path, std::ios::binary);
  if (!file) throw InputError(urdf_path + ": cannot open file");
  std::ostringstream text;
  text << file.rdbuf();
  return extract_robot_text(text.str(), urdf_path, robot_name, arms);
}

Robot extract_robot_text(const std::string& text, const std::string& urdf_path, const std::string& robot_name,
                         const std::vector<ArmSpec>& arms) {
  const auto model = urdf::parseURDF(text);
  if (!model) {
    throw InputError(urdf_path +
                     ": not a valid URDF (malformed XML or missing elements; "
                     "urdfdom's message is above)");
  }
  if (arms.empty() || arms.size() > static_cast<std::size_t>(kMaxArmsPerRobot)) {
    throw InputError("need 1 to " + std::to_string(kMaxArmsPerRobot) + " --arm specifications, got " +
                     std::to_string(arms.size()));
  }

  Robot robot;
  robot.name = robot_name;
  for (const auto& spec : arms) robot.arms.push_back(extract_arm(*model, spec, urdf_path, robot.warnings));
  for (const auto& arm : robot.arms) {
    if (arm.spec.base_link != arms.front().base_link) {
      throw InputError("all arms must share one base link ('" + arms.front().base_link + "' vs '" + arm.spec.base_link +
                       "')");
    }
  }

  std::vector<std::pair<urdf::LinkConstSharedPtr, Eigen::Isometry3d>> statics;
  rigid_set(model->getLink(arms.front().base_link), Eigen::Isometry3d::Identity(), statics);
  for (const auto& [link, pose] : statics) add_primitives(link, pose, robot.static_primitives, robot.warnings);
  if (robot.static_primitives.size() > static_cast<std::size_t>(kMaxStaticPrimitives)) {
    throw InputError(urdf_path + ": " + std::to_string(robot.static_primitives.size()) +
                     " static collision primitives; kMaxStaticPrimitives is " + std::to_string(kMaxStaticPrimitives));
  }
  return robot;
}

}  // namespace cfk::codegen
