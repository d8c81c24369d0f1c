#include "linux/record/cycle_log.hpp"

#include <cmath>

#include "kinematics/kinematics.hpp"

namespace cfk::record {
namespace {

/// The nearest neighbour's kind, as a prefix of its index ("obstacle0", "arm3").
const char* source_name(control::SphereSource s) {
  switch (s) {
    case control::SphereSource::kObstacle:
      return "obstacle";
    case control::SphereSource::kPeer:
      return "peer";
    case control::SphereSource::kStatic:
      return "static";
    case control::SphereSource::kArm:
      return "arm";
  }
  return "?";
}

}  // namespace

CycleCsv::CycleCsv(std::FILE* file, int arms, int obstacles) : file_(file), arms_(arms), obstacles_(obstacles) {
  if (!file_) return;
  std::fprintf(file_, "t");
  for (int a = 0; a < arms; ++a) {
    for (int j = 0; j < kNumJoints; ++j) std::fprintf(file_, ",a%d_q%d", a, j);
    for (int j = 0; j < kNumJoints; ++j) std::fprintf(file_, ",a%d_qd%d", a, j);
    std::fprintf(file_,
                 ",a%d_active_rows,a%d_violation,a%d_clearance,a%d_nearest,a%d_qp_iterations,a%d_escaping,a%d_evasion",
                 a, a, a, a, a, a, a);
    std::fprintf(file_,
                 ",a%d_target_x,a%d_target_y,a%d_target_z,a%d_tool_x,a%d_tool_y,a%d_tool_z,a%d_status,a%d_psi_min,a%d_"
                 "pso_iterations",
                 a, a, a, a, a, a, a, a, a);
    for (int k = 0; k <= kMaxPsoIterations; ++k) std::fprintf(file_, ",a%d_psi_sum%d", a, k);
  }
  for (int o = 0; o < obstacles; ++o) std::fprintf(file_, ",o%d_x,o%d_y,o%d_z,o%d_r", o, o, o, o);
  std::fprintf(file_, ",min_clearance,cycle_us\n");
}

void CycleCsv::row(double t_s, const control::Controller& controller, const control::Inputs& inputs,
                   const control::Outputs& outputs, View<JointVector> q, View<JointVector> qd,
                   View<control::Obstacle> obstacles, double min_clearance_m, double cycle_us) {
  if (!file_) return;
  std::fprintf(file_, "%.4f", t_s);
  for (int a = 0; a < arms_; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const auto& out = outputs.arms[ua];
    for (int j = 0; j < kNumJoints; ++j) std::fprintf(file_, ",%.6f", q[ua](j));
    for (int j = 0; j < kNumJoints; ++j) std::fprintf(file_, ",%.6f", qd[ua](j));
    const auto& diag = out.diagnostics;
    if (diag.nearest_index >= 0) {
      std::fprintf(file_, ",%d,%.6f,%.5f,%s%d,%d,%d", diag.active_rows, diag.violation_mps, diag.clearance_m,
                   source_name(diag.nearest_source), diag.nearest_index, diag.qp_iterations, diag.escaping ? 1 : 0);
    } else {
      std::fprintf(file_, ",%d,%.6f,,,%d,%d", diag.active_rows, diag.violation_mps, diag.qp_iterations,
                   diag.escaping ? 1 : 0);
    }
    // The evasive manoeuvre that replaced the QP's step (empty: none).
    std::fprintf(file_, ",%s", diag.evading ? control::to_string(static_cast<control::Manoeuvre>(diag.manoeuvre)) : "");
    ArmData d;
    forward_kinematics(controller.arm_model(a), d, q[ua]);
    const auto& tgt = inputs.arms[ua].target.position_m;
    std::fprintf(file_, ",%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%s", tgt.x(), tgt.y(), tgt.z(), d.tool.p.x(), d.tool.p.y(),
                 d.tool.p.z(), control::to_string(out.status));
    // psi_min over no pair is empty: there is nothing to be near.
    if (out.diagnostics.pairs > 0)
      std::fprintf(file_, ",%.5g", out.diagnostics.psi_min_mps);
    else
      std::fprintf(file_, ",");
    std::fprintf(file_, ",%d", out.diagnostics.pso_iterations);
    for (int i = 0; i <= kMaxPsoIterations; ++i) {
      if (i <= out.diagnostics.pso_iterations) {
        std::fprintf(file_, ",%.5g", out.diagnostics.psi_sum[static_cast<std::size_t>(i)]);
      } else {
        std::fprintf(file_, ",");
      }
    }
  }
  for (int i = 0; i < obstacles_; ++i) {
    if (i >= static_cast<int>(obstacles.size())) {
      std::fprintf(file_, ",,,,");  // fewer than the columns this run: what the tracker did not report
      continue;
    }
    const control::Obstacle& o = obstacles[static_cast<std::size_t>(i)];
    std::fprintf(file_, ",%.5f,%.5f,%.5f,%.4f", o.center_m.x(), o.center_m.y(), o.center_m.z(), o.radius_m);
  }
  if (std::isfinite(min_clearance_m)) {
    std::fprintf(file_, ",%.5f,%.2f\n", min_clearance_m, cycle_us);
  } else {
    std::fprintf(file_, ",,%.2f\n", cycle_us);
  }
}

GeometryCsv::GeometryCsv(std::FILE* file) : file_(file) {
  if (file_) std::fprintf(file_, "t,kind,arm,x1,y1,z1,x2,y2,z2,r\n");
}

void GeometryCsv::snapshot(double t_s, const control::Controller& controller, View<JointVector> q,
                           View<control::Obstacle> obstacles) {
  if (!file_) return;
  for (int a = 0; a < controller.num_arms(); ++a) {
    const auto ua = static_cast<std::size_t>(a);
    ArmData d;
    forward_kinematics(controller.arm_model(a), d, q[ua]);
    const ArmTable& table = controller.model().arm_table(a);
    for (int b = 0; b < kNumJoints; ++b) {
      const BodyTable& body = table.bodies[static_cast<std::size_t>(b)];
      for (int p = 0; p < body.num_primitives; ++p) {
        const PrimitiveTable& prim = body.primitives[static_cast<std::size_t>(p)];
        if (prim.kind != PrimitiveKind::kCylinder) continue;
        const Pose w = d.body[static_cast<std::size_t>(b)] * pose_from_table(prim.pose);
        const Eigen::Vector3d e1 = w.p - 0.5 * prim.size_m[1] * w.R.col(2),
                              e2 = w.p + 0.5 * prim.size_m[1] * w.R.col(2);
        std::fprintf(file_, "%.3f,cylinder,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", t_s, a, e1.x(), e1.y(), e1.z(),
                     e2.x(), e2.y(), e2.z(), prim.size_m[0]);
      }
    }
    control::ArmSpheres spheres;
    const int n = controller.arm_spheres(a, q[ua], spheres);
    for (int i = 0; i < n; ++i) {
      const auto& sp = spheres[i];
      std::fprintf(file_, "%.3f,sphere,%d,%.4f,%.4f,%.4f,,,,%.4f\n", t_s, a, sp.center_m.x(), sp.center_m.y(),
                   sp.center_m.z(), sp.radius_m);
    }
  }
  for (const auto& o : obstacles) {
    std::fprintf(file_, "%.3f,obstacle,-1,%.4f,%.4f,%.4f,,,,%.4f\n", t_s, o.center_m.x(), o.center_m.y(),
                 o.center_m.z(), o.radius_m);
  }
}

}  // namespace cfk::record
