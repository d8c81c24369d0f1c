#include "support/kdl_oracle.hpp"

#include <vector>

#include <urdf_parser/urdf_parser.h>
#include <kdl/frames.hpp>

namespace cfk::test {
namespace {

KDL::Frame to_kdl(const urdf::Pose& pose) {
  return KDL::Frame(KDL::Rotation::Quaternion(pose.rotation.x, pose.rotation.y, pose.rotation.z, pose.rotation.w),
                    KDL::Vector(pose.position.x, pose.position.y, pose.position.z));
}

}  // namespace

bool kdl_chain_from_urdf(const std::string& path, const std::string& base, const std::string& tip, KDL::Chain& chain) {
  chain = KDL::Chain();
  const auto model = urdf::parseURDFFile(path);
  if (!model || !model->getLink(base) || !model->getLink(tip)) return false;
  std::vector<urdf::JointConstSharedPtr> joints;
  for (auto link = model->getLink(tip); link->name != base; link = link->getParent()) {
    if (!link->parent_joint) return false;
    joints.insert(joints.begin(), link->parent_joint);
  }
  for (const auto& j : joints) {
    const KDL::Frame origin = to_kdl(j->parent_to_joint_origin_transform);
    KDL::Joint joint(j->name, KDL::Joint::None);
    if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
      const KDL::Vector axis = origin.M * KDL::Vector(j->axis.x, j->axis.y, j->axis.z);
      joint = KDL::Joint(j->name, origin.p, axis, KDL::Joint::RotAxis);
    } else if (j->type != urdf::Joint::FIXED) {
      return false;
    }
    chain.addSegment(KDL::Segment(j->child_link_name, joint, origin));
  }
  return true;
}

}  // namespace cfk::test
