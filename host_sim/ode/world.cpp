#include "ode/world.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>

#include <ode/ode.h>

#include "kinematics/kinematics.hpp"

namespace cfk::sim {
namespace {

constexpr double kGravity_mps2 = 9.81;

void to_ode(const Eigen::Matrix3d& R, dMatrix3 out) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out[4 * i + j] = R(i, j);
    out[4 * i + 3] = 0.0;
  }
}

Eigen::Matrix3d from_ode(const dReal* R) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = R[4 * i + j];
  }
  return m;
}

/// Who a geom belongs to.
struct Owner {
  enum class Kind { kArm, kStatic, kObstacle } kind;
  int arm;    ///< arm index (kArm)
  int body;   ///< arm body (kArm)
  int index;  ///< robot (kStatic), obstacle (kObstacle)
};

std::once_flag g_ode_init;

}  // namespace

struct OdeWorld::Impl {
  const Scenario& scenario;
  double dt;
  double gain;
  dWorldID world = nullptr;
  dSpaceID space = nullptr;
  int arms = 0;
  std::vector<int> robot_of;  ///< per arm: its robot
  std::vector<ArmModel> models;
  std::vector<std::array<dBodyID, kNumJoints>> bodies;
  std::vector<std::array<dJointID, kNumJoints>> joints;
  std::vector<std::array<dJointFeedback, kNumJoints>> feedback;
  std::vector<std::array<Eigen::Vector3d, kNumJoints>> com;  ///< centre of mass in the link frame
  std::vector<JointVector> q0;
  std::vector<drive::Setpoint> setpoints;
  std::vector<dGeomID> obstacle_geoms;
  std::vector<std::unique_ptr<Owner>> owners;
  ContactReport report;
  double now = 0.0;
  int step_contacts = 0;

  explicit Impl(const Scenario& sc) : scenario(sc) {}

  dGeomID make_geom(const PrimitiveTable& p) const {
    switch (p.kind) {
      case PrimitiveKind::kCylinder:
        return dCreateCylinder(space, p.size_m[0], p.size_m[1]);
      case PrimitiveKind::kSphere:
        return dCreateSphere(space, p.size_m[0]);
      case PrimitiveKind::kBox:
        return dCreateBox(space, p.size_m[0], p.size_m[1], p.size_m[2]);
    }
    return nullptr;
  }

  void own(dGeomID g, Owner o) {
    owners.push_back(std::make_unique<Owner>(o));
    dGeomSetData(g, owners.back().get());
  }

  void collide_pair(dGeomID a, dGeomID b) {
    const auto* oa = static_cast<const Owner*>(dGeomGetData(a));
    const auto* ob = static_cast<const Owner*>(dGeomGetData(b));
    if (oa->kind != Owner::Kind::kArm) std::swap(oa, ob), std::swap(a, b);
    if (oa->kind != Owner::Kind::kArm) return;  // static and obstacle parts do not concern the arms
    ContactKind kind = ContactKind::kArmArm;
    if (ob->kind == Owner::Kind::kArm) {
      if (ob->arm == oa->arm) return;  // an arm's own bodies touch at their joints
    } else if (ob->kind == Owner::Kind::kStatic) {
      // The shoulder is mounted on its own torso: body 0 against its own robot is not a pair.
      if (ob->index == robot_of[static_cast<std::size_t>(oa->arm)] && oa->body == 0) return;
      kind = ContactKind::kArmBody;
    } else {
      kind = ContactKind::kArmObstacle;
    }
    dContactGeom contact[4];
    const int n = dCollide(a, b, 4, contact, sizeof(dContactGeom));
    if (n <= 0) return;
    double depth = 0.0;
    for (int i = 0; i < n; ++i) depth = std::max(depth, static_cast<double>(contact[i].depth));
    ++step_contacts;
    ++report.pairs_by_kind[static_cast<std::size_t>(kind)];
    if (report.pairs_by_arm.size() <= static_cast<std::size_t>(oa->arm))
      report.pairs_by_arm.resize(static_cast<std::size_t>(oa->arm) + 1, 0);
    ++report.pairs_by_arm[static_cast<std::size_t>(oa->arm)];
    if (ob->kind == Owner::Kind::kArm) {
      if (report.pairs_by_arm.size() <= static_cast<std::size_t>(ob->arm))
        report.pairs_by_arm.resize(static_cast<std::size_t>(ob->arm) + 1, 0);
      ++report.pairs_by_arm[static_cast<std::size_t>(ob->arm)];
    }
    report.max_depth_m = std::max(report.max_depth_m, depth);
    if (report.first.size() < ContactReport::kMaxEvents) {
      ContactEvent e;
      e.t_s = now;
      e.kind = kind;
      e.arm = oa->arm;
      e.body = oa->body;
      e.other = ob->kind == Owner::Kind::kArm ? ob->arm : ob->index;
      e.other_body = ob->kind == Owner::Kind::kArm ? ob->body : -1;
      e.depth_m = depth;
      report.first.push_back(e);
    }
  }

  static void near_callback(void* data, dGeomID a, dGeomID b) { static_cast<Impl*>(data)->collide_pair(a, b); }

  double angle(int a, int j) const {
    return q0[static_cast<std::size_t>(a)](j) +
           dJointGetHingeAngle(joints[static_cast<std::size_t>(a)][static_cast<std::size_t>(j)]);
  }
};

OdeWorld::OdeWorld(const Scenario& sc, double physics_dt_s, double servo_gain) : impl_(std::make_unique<Impl>(sc)) {
  std::call_once(g_ode_init, [] { dInitODE2(0); });
  Impl& w = *impl_;
  w.dt = physics_dt_s;
  w.gain = servo_gain;
  w.world = dWorldCreate();
  dWorldSetGravity(w.world, 0, 0, -kGravity_mps2);
  w.space = dSimpleSpaceCreate(nullptr);
  const CellLayout layout = cell_layout(sc);
  w.arms = layout.num_arms;
  w.robot_of.assign(layout.robot_of.begin(), layout.robot_of.begin() + layout.num_arms);
  w.models.resize(static_cast<std::size_t>(w.arms));
  w.bodies.resize(static_cast<std::size_t>(w.arms));
  w.joints.resize(static_cast<std::size_t>(w.arms));
  w.feedback.resize(static_cast<std::size_t>(w.arms));
  w.com.resize(static_cast<std::size_t>(w.arms));
  w.q0.resize(static_cast<std::size_t>(w.arms));
  w.setpoints.resize(static_cast<std::size_t>(w.arms));

  for (int r = 0; r < static_cast<int>(sc.robots.size()); ++r) {
    const Pose& base = sc.robots[static_cast<std::size_t>(r)].base;
    const RobotTable& robot = *robot_model(sc.robots[static_cast<std::size_t>(r)].type).robot;
    for (int p = 0; p < robot.num_static_primitives; ++p) {
      const PrimitiveTable& prim = robot.static_primitives[static_cast<std::size_t>(p)];
      dGeomID g = w.make_geom(prim);
      const Pose world = base * pose_from_table(prim.pose);
      dMatrix3 R;
      to_ode(world.R, R);
      dGeomSetPosition(g, world.p.x(), world.p.y(), world.p.z());
      dGeomSetRotation(g, R);
      w.own(g, Owner{Owner::Kind::kStatic, -1, -1, r});
    }
    for (int side = 0; side < layout.arms_of(r); ++side) {
      const int a = layout.arm(r, side);
      const auto ua = static_cast<std::size_t>(a);
      const ArmTable& table = robot.arms[static_cast<std::size_t>(side)];
      if (make_arm_model(table, w.models[ua]) != ModelStatus::kOk)
        throw ScenarioError("the generated arm model is invalid");
      w.q0[ua] = sc.robots[static_cast<std::size_t>(r)].arms[static_cast<std::size_t>(side)].initial_rad;
      ArmData d;
      forward_kinematics(w.models[ua], d, w.q0[ua]);
      for (int k = 0; k < kNumJoints; ++k) {
        const auto uk = static_cast<std::size_t>(k);
        const BodyTable& bt = table.bodies[uk];
        const Pose link = base * d.body[uk];
        const Eigen::Vector3d c(bt.inertia.com_m[0], bt.inertia.com_m[1], bt.inertia.com_m[2]);
        w.com[ua][uk] = c;
        dBodyID b = dBodyCreate(w.world);
        const Eigen::Vector3d p = link.p + link.R * c;
        dBodySetPosition(b, p.x(), p.y(), p.z());
        dMatrix3 R;
        to_ode(link.R, R);
        dBodySetRotation(b, R);
        dMass m;
        const auto& I = bt.inertia.inertia_kgm2;  // ixx ixy ixz iyy iyz izz about the centre of mass
        dMassSetParameters(&m, bt.inertia.mass_kg, 0, 0, 0, I[0], I[3], I[5], I[1], I[2], I[4]);
        dBodySetMass(b, &m);
        w.bodies[ua][uk] = b;
        for (int pi = 0; pi < bt.num_primitives; ++pi) {
          const PrimitiveTable& prim = bt.primitives[static_cast<std::size_t>(pi)];
          dGeomID g = w.make_geom(prim);
          dGeomSetBody(g, b);
          const Pose gw = link * pose_from_table(prim.pose);
          dMatrix3 GR;
          to_ode(gw.R, GR);
          dGeomSetOffsetWorldPosition(g, gw.p.x(), gw.p.y(), gw.p.z());
          dGeomSetOffsetWorldRotation(g, GR);
          w.own(g, Owner{Owner::Kind::kArm, a, k, -1});
        }
        dJointID j = dJointCreateHinge(w.world, nullptr);
        dJointAttach(j, b, k == 0 ? nullptr : w.bodies[ua][uk - 1]);
        const Eigen::Vector3d axis = base.R * d.axis[uk];
        dJointSetHingeAnchor(j, link.p.x(), link.p.y(), link.p.z());
        dJointSetHingeAxis(j, axis.x(), axis.y(), axis.z());
        dJointSetHingeParam(j, dParamLoStop, w.models[ua].lower_rad(k) - w.q0[ua](k));
        dJointSetHingeParam(j, dParamHiStop, w.models[ua].upper_rad(k) - w.q0[ua](k));
        dJointSetHingeParam(j, dParamFMax, w.models[ua].effort_limit_nm(k));
        dJointSetHingeParam(j, dParamVel, 0.0);
        dJointSetFeedback(j, &w.feedback[ua][uk]);
        w.joints[ua][uk] = j;
      }
      w.setpoints[ua].q_from = w.q0[ua];
      w.setpoints[ua].q_to = w.q0[ua];
    }
  }
  for (std::size_t o = 0; o < sc.obstacles.size(); ++o) {
    dGeomID g = dCreateSphere(w.space, sc.obstacles[o].radius_m);
    const Eigen::Vector3d p = sc.obstacles[o].trajectory.position(0.0);
    dGeomSetPosition(g, p.x(), p.y(), p.z());
    w.own(g, Owner{Owner::Kind::kObstacle, -1, -1, static_cast<int>(o)});
    w.obstacle_geoms.push_back(g);
  }
}

OdeWorld::~OdeWorld() {
  dSpaceDestroy(impl_->space);  // destroys its geoms
  dWorldDestroy(impl_->world);
}

int OdeWorld::num_arms() const { return impl_->arms; }

void OdeWorld::set_setpoint(int arm, const drive::Setpoint& s) { impl_->setpoints[static_cast<std::size_t>(arm)] = s; }

void OdeWorld::advance(double t_s, double period_s) {
  Impl& w = *impl_;
  const int steps = std::max(1, static_cast<int>(std::lround(period_s / w.dt)));
  const double h = period_s / steps;
  for (int s = 0; s < steps; ++s) {
    const double alpha = static_cast<double>(s + 1) / steps;
    for (int a = 0; a < w.arms; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      const drive::Setpoint& sp = w.setpoints[ua];
      const ArmModel& m = w.models[ua];
      for (int j = 0; j < kNumJoints; ++j) {
        const auto uj = static_cast<std::size_t>(j);
        // Position servo: the interpolated setpoint's slope as feed-forward plus a proportional
        // correction, within the joint's velocity limit; the motor's torque is effort-limited.
        const double ref = sp.q_from(j) + alpha * (sp.q_to(j) - sp.q_from(j));
        const double slope = sp.moving ? (sp.q_to(j) - sp.q_from(j)) / period_s : 0.0;
        const double v =
            std::clamp(slope + w.gain * (ref - w.angle(a, j)), -m.velocity_limit_radps(j), m.velocity_limit_radps(j));
        dJointSetHingeParam(w.joints[ua][uj], dParamVel, v);
      }
      for (int k = 0; k < kNumJoints; ++k) {
        dBodyID b = w.bodies[ua][static_cast<std::size_t>(k)];
        dMass mass;
        dBodyGetMass(b, &mass);
        dBodyAddForce(b, 0, 0, mass.mass * kGravity_mps2);  // gravity compensation
      }
    }
    w.now = t_s + (s + 1) * h;
    dWorldStep(w.world, h);
    for (std::size_t o = 0; o < w.obstacle_geoms.size(); ++o) {
      const Eigen::Vector3d p = w.scenario.obstacles[o].trajectory.position(w.now);
      dGeomSetPosition(w.obstacle_geoms[o], p.x(), p.y(), p.z());
    }
    w.step_contacts = 0;
    dSpaceCollide(w.space, &w, &Impl::near_callback);
    if (w.step_contacts > 0) ++w.report.contact_steps;
  }
}

JointVector OdeWorld::q(int arm) const {
  JointVector q;
  for (int j = 0; j < kNumJoints; ++j) q(j) = impl_->angle(arm, j);
  return q;
}

JointVector OdeWorld::qd(int arm) const {
  JointVector v;
  for (int j = 0; j < kNumJoints; ++j)
    v(j) = dJointGetHingeAngleRate(impl_->joints[static_cast<std::size_t>(arm)][static_cast<std::size_t>(j)]);
  return v;
}

JointVector OdeWorld::effort(int arm) const {
  const auto ua = static_cast<std::size_t>(arm);
  JointVector e;
  for (int j = 0; j < kNumJoints; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    dVector3 axis;
    dJointGetHingeAxis(impl_->joints[ua][uj], axis);
    const dJointFeedback& f = impl_->feedback[ua][uj];
    e(j) = f.t1[0] * axis[0] + f.t1[1] * axis[1] + f.t1[2] * axis[2];
  }
  return e;
}

Pose OdeWorld::body_pose(int arm, int body) const {
  dBodyID b = impl_->bodies[static_cast<std::size_t>(arm)][static_cast<std::size_t>(body)];
  const dReal* p = dBodyGetPosition(b);
  Pose out;
  out.R = from_ode(dBodyGetRotation(b));
  out.p = Eigen::Vector3d(p[0], p[1], p[2]) -
          out.R * impl_->com[static_cast<std::size_t>(arm)][static_cast<std::size_t>(body)];
  return out;
}

const ContactReport& OdeWorld::contacts() const { return impl_->report; }

}  // namespace cfk::sim
