#include "run/families.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <memory>

#include "kinematics/kinematics.hpp"

namespace cfk::sim {
namespace {

using Vec3 = Eigen::Vector3d;

constexpr double kDuration_s = 10.0;
/// An aimed object passes within this of the aimed sphere's centre (issue 19: "within 3 cm").
constexpr double kAimRadius_m = 0.03;
/// Paths keep this much from what no joint can move.
constexpr double kImmovableMargin_m = 0.05;
/// Draws of a path before an aim is given up for another.
constexpr int kPathTries = 60;

/// The tight sphere set's spheres of each arm body the families aim at (codegen/models/baxter.spheres:
/// body 3 is the elbow, 4 the forearm, 6 the hand).
enum class Part { kGripper, kForearm, kElbow };
constexpr int kPartBody[] = {6, 4, 3};
const char* part_name(Part p) { return p == Part::kGripper ? "gripper" : (p == Part::kForearm ? "forearm" : "elbow"); }

struct Sphere3 {
  Vec3 center;
  double radius;
};

/// The robot a family's episodes run on, at the origin: its type's model, what no joint of it
/// moves, and where crossing paths run (Baxter's were measured from its torso; a robot standing on
/// its base works higher up).
struct FamilyRobot {
  RobotType type = RobotType::kBaxter;
  const RobotTable* table = nullptr;
  std::vector<Sphere3> immovable;
  double crossing_x0_m = 0.45, crossing_z0_m = -0.2;

  [[nodiscard]] int arms() const { return table->num_arms; }
  [[nodiscard]] const char* side(int arm) const { return table->arms[static_cast<std::size_t>(arm)].name; }
  /// The arm's neutral posture (the model's).
  [[nodiscard]] JointVector neutral(int arm) const {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j)
      q(j) = table->arms[static_cast<std::size_t>(arm)].neutral_rad[static_cast<std::size_t>(j)];
    return q;
  }
  /// One of the arms from a uniform draw in [0, 1) (a one-arm robot: always its arm; the draw is
  /// taken either way, so a Baxter's episodes stay draw for draw as they were).
  [[nodiscard]] int pick(double unit) const { return (unit < 0.5 ? 0 : 1) % arms(); }
};

/// Spheres of the robot that no joint moves: the base-fixed ones and each shoulder's spheres on
/// the first joint's axis. An obstacle driven into them cannot be avoided by any planner, so no
/// family's path runs into them (world frame, robot at the origin).
std::vector<Sphere3> immovable_spheres(RobotType type) {
  std::vector<Sphere3> out;
  const RobotTable& robot = *robot_model(type).robot;
  const SphereSetTable& set = *robot_model(type).tight_spheres;
  for (int i = 0; i < set.num_static_spheres; ++i) {
    const SphereTable& t = set.static_spheres[static_cast<std::size_t>(i)];
    out.push_back({Vec3(t.center_m[0], t.center_m[1], t.center_m[2]), t.radius_m});
  }
  for (int a = 0; a < robot.num_arms; ++a) {
    ArmModel model;
    if (make_arm_model(robot.arms[static_cast<std::size_t>(a)], model) != ModelStatus::kOk) continue;
    ArmData data;
    forward_kinematics(model, data, JointVector::Zero());
    for (int i = 0; i < set.num_arm_spheres[static_cast<std::size_t>(a)]; ++i) {
      const SphereTable& t = set.arm_spheres[static_cast<std::size_t>(a)][static_cast<std::size_t>(i)];
      const Vec3 c(t.center_m[0], t.center_m[1], t.center_m[2]);
      if (t.body == 0 && model.axis[0].cross(c).norm() < 1e-12)
        out.push_back({transform_point(data.body[0], c), t.radius_m});
    }
  }
  return out;
}

/// The family robot of each type, built once.
const FamilyRobot& family_robot(RobotType type) {
  static const std::vector<FamilyRobot> robots = [] {
    std::vector<FamilyRobot> out;
    for (int t = 0; t < kNumRobotTypes; ++t) {
      FamilyRobot r;
      r.type = robot_type_at(t);
      r.table = robot_model(r.type).robot;
      r.immovable = immovable_spheres(r.type);
      if (r.type != RobotType::kBaxter) {  // on its base: the work 0.1-0.65 m up, 0.3-0.8 m out
        r.crossing_x0_m = 0.3;
        r.crossing_z0_m = 0.1;
      }
      out.push_back(r);
    }
    return out;
  }();
  return robots[static_cast<std::size_t>(type)];
}

/// Whether the obstacle's path over [0, duration], sampled every `step_s`, keeps kImmovableMargin_m
/// from every immovable sphere.
bool clear_of_robot(const FamilyRobot& fr, const ObstacleSpec& o, double duration_s, double step_s = 0.005) {
  for (double t = 0.0; t <= duration_s; t += step_s) {
    const Vec3 x = o.trajectory.position(t);
    for (const Sphere3& s : fr.immovable) {
      if ((x - s.center).norm() < s.radius + o.radius_m + kImmovableMargin_m) return false;
    }
  }
  return true;
}

/// The suite's robot: both arms from the neutral pose to a random configuration (neutral +- 0.4-0.6
/// rad per joint) at 3 +- 0.5 s and back by 7 s.
RobotSpec reaching_robot(std::mt19937_64& rng, const FamilyRobot& fr) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RobotSpec robot;
  robot.name = to_string(fr.type);
  robot.type = fr.type;
  const JointVector spread = (JointVector() << 0.6, 0.4, 0.6, 0.5, 0.6, 0.5, 0.6).finished();
  for (int a = 0; a < fr.arms(); ++a) {
    ArmTask& task = robot.arms[static_cast<std::size_t>(a)];
    task.initial_rad = fr.neutral(a);
    JointVector reach = fr.neutral(a);
    for (int j = 0; j < kNumJoints; ++j) reach(j) += spread(j) * u(rng);
    Waypoint go, back;
    go.t_s = 3.0 + 0.5 * u(rng);
    go.is_joints = true;
    go.q_rad = reach;
    back.t_s = 7.0;
    back.is_joints = true;
    back.q_rad = fr.neutral(a);
    task.waypoints = {go, back};
  }
  return robot;
}

Scenario one_robot(const std::string& name, const RobotSpec& robot) {
  Scenario s;
  s.name = name;
  s.duration_s = kDuration_s;
  s.robots.push_back(robot);
  return s;
}

/// The suite's episode (the family the cfk planner was tuned on): 1-3 spheres (r 5-10 cm) on
/// crossing paths at 0.15-0.35 m/s. Kept draw for draw as it was, so seed S is the suite's seed S.
Scenario crossing_episode(std::mt19937_64& rng, int index, const FamilyRobot& fr) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  Scenario s = one_robot("suite_" + std::to_string(index), reaching_robot(rng, fr));
  const int obstacles = 1 + static_cast<int>(unit(rng) * 3.0);
  for (int o = 0; o < obstacles; ++o) {
    ObstacleSpec spec;
    do {  // a crossing path through the arms' workspace that does not run into the robot's body
      spec.radius_m = 0.05 + 0.05 * unit(rng);
      const double side = unit(rng) < 0.5 ? -1.0 : 1.0;
      spec.trajectory.kind = Trajectory::Kind::kLinear;
      spec.trajectory.start_m =
          Vec3(fr.crossing_x0_m + 0.5 * unit(rng), 1.5 * side, fr.crossing_z0_m + 0.55 * unit(rng));
      spec.trajectory.velocity_mps = Vec3(0.05 * u(rng), -side * (0.15 + 0.2 * unit(rng)), 0.03 * u(rng));
      spec.trajectory.t0_s = 2.0 * unit(rng);
    } while (!clear_of_robot(fr, spec, s.duration_s, 0.05));  // 0.05 s: the suite's own sampling, at <= 0.35 m/s
    s.obstacles.push_back(spec);
  }
  return s;
}

/// Where an arm's spheres are without avoidance, from the baseline's joints.
class Baseline {
 public:
  explicit Baseline(const Scenario& s)
      : controller_(make_controller(s)), joints_(baseline_joints(s)), dt_(s.parameters.period_s) {}
  [[nodiscard]] Vec3 sphere(int arm, int index, double t_s) const {
    control::ArmSpheres spheres;
    (void)controller_->arm_spheres(arm, joints(arm, t_s), spheres);
    return spheres[index].center_m;
  }
  [[nodiscard]] Vec3 tool(int arm, double t_s) const {
    ArmData d;
    forward_kinematics(controller_->arm_model(arm), d, joints(arm, t_s));
    return d.tool.p;
  }
  [[nodiscard]] const control::Controller& controller() const { return *controller_; }

 private:
  [[nodiscard]] const JointVector& joints(int arm, double t_s) const {
    auto k = static_cast<std::size_t>(std::lround(t_s / dt_));
    if (k >= joints_.size()) k = joints_.size() - 1;
    return joints_[k][static_cast<std::size_t>(arm)];
  }
  std::unique_ptr<control::Controller> controller_;
  std::vector<std::vector<JointVector>> joints_;
  double dt_;
};

/// The sphere indices of `part` on an arm (tight set).
std::vector<int> part_spheres(const control::Controller& c, int arm, Part part) {
  std::vector<int> out;
  for (int m = 0; m < c.model().num_arm_spheres(arm); ++m) {
    if (c.model().arm_sphere(arm, m).body == kPartBody[static_cast<int>(part)]) out.push_back(m);
  }
  return out;
}

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Vec3 v;
  do {
    v = Vec3(g(rng), g(rng), g(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

/// A point uniformly in the ball of radius r.
Vec3 in_ball(std::mt19937_64& rng, double r) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  return random_unit(rng) * (r * std::cbrt(unit(rng)));
}

/// A direction of travel for an object coming from in front, from a side or from above (not from
/// behind the robot, not up from the floor); `level` keeps it nearly horizontal (a person walking).
Vec3 incoming_direction(std::mt19937_64& rng, bool level) {
  for (;;) {
    Vec3 d = random_unit(rng);
    if (level) d = Vec3(d.x(), d.y(), 0.15 * d.z()).normalized();
    const Vec3 from = -d;  // where it comes from
    if (from.x() > -0.2 && from.z() > -0.3) return d;
  }
}

/// A sphere of radius r on the line through p at t, moving at `velocity` (m/s) the whole episode.
ObstacleSpec through(const Vec3& p, double t_s, const Vec3& velocity, double r) {
  ObstacleSpec o;
  o.radius_m = r;
  o.trajectory.kind = Trajectory::Kind::kLinear;
  o.trajectory.start_m = p - velocity * t_s;
  o.trajectory.velocity_mps = velocity;
  o.trajectory.t0_s = 0.0;
  return o;
}

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char line[256];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(line, sizeof line, fmt, args);
  va_end(args);
  return line;
}

/// An object of radius r at speed v from a random incoming direction through a random sphere of
/// `part` of `arm` at t_hit (within kAimRadius_m). False when no clear path was found.
bool aimed(std::mt19937_64& rng, const FamilyRobot& fr, const Baseline& b, int arm, Part part, double t_hit, double v,
           double r, bool level, ObstacleSpec& out) {
  const std::vector<int> spheres = part_spheres(b.controller(), arm, part);
  std::uniform_int_distribution<std::size_t> pick(0, spheres.size() - 1);
  const Vec3 p = b.sphere(arm, spheres[pick(rng)], t_hit) + in_ball(rng, kAimRadius_m);
  for (int i = 0; i < kPathTries; ++i) {
    out = through(p, t_hit, incoming_direction(rng, level) * v, r);
    if (clear_of_robot(fr, out, kDuration_s)) return true;
  }
  return false;
}

Scenario thrown_episode(std::mt19937_64& rng, int index, const FamilyRobot& fr, std::string& what) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (;;) {
    Scenario s = one_robot("thrown_" + std::to_string(index), reaching_robot(rng, fr));
    const Baseline b(s);
    const int arm = fr.pick(unit(rng));
    const auto part = static_cast<Part>(static_cast<int>(unit(rng) * 3.0) % 3);
    const double t_hit = 1.5 + 7.0 * unit(rng), v = 1.5 + 1.0 * unit(rng), r = 0.04 + 0.02 * unit(rng);
    ObstacleSpec o;
    if (!aimed(rng, fr, b, arm, part, t_hit, v, r, false, o)) continue;
    s.obstacles.push_back(o);
    what = format("r %.3f m at %.2f m/s, thrown at the %s %s at %.2f s", r, v, fr.side(arm), part_name(part), t_hit);
    return s;
  }
}

/// Along an arm's tool path against its motion: the tool goes straight from its neutral pose to the
/// reach (0 .. go) and back (go .. 7 s); the sphere comes the other way along the same line and
/// meets the tool 30-70 % of the way.
Scenario head_on_episode(std::mt19937_64& rng, int index, const FamilyRobot& fr, std::string& what) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (;;) {
    Scenario s = one_robot("head_on_" + std::to_string(index), reaching_robot(rng, fr));
    const Baseline b(s);
    const int arm = fr.pick(unit(rng));
    const ArmTask& task = s.robots[0].arms[static_cast<std::size_t>(arm)];
    const bool outward = unit(rng) < 0.5;
    const double t_from = outward ? 0.0 : task.waypoints[0].t_s, t_to = outward ? task.waypoints[0].t_s : 7.0;
    const Vec3 from = b.tool(arm, t_from), to = b.tool(arm, t_to);
    if ((to - from).norm() < 0.15) continue;  // too short a path to say which way it runs
    const Vec3 u = (to - from).normalized();
    const double t_meet = t_from + (0.3 + 0.4 * unit(rng)) * (t_to - t_from);
    const double v = 0.3 + 0.9 * unit(rng), r = 0.05 + 0.07 * unit(rng);
    Vec3 offset = in_ball(rng, kAimRadius_m);
    offset -= offset.dot(u) * u;
    const ObstacleSpec o = through(b.tool(arm, t_meet) + offset, t_meet, -u * v, r);
    if (!clear_of_robot(fr, o, s.duration_s)) continue;
    s.obstacles.push_back(o);
    what = format("r %.3f m at %.2f m/s, head-on along the %s tool's path %s, meeting it at %.2f s", r, v, fr.side(arm),
                  outward ? "out" : "back", t_meet);
    return s;
  }
}

/// Through one arm, then on to the other: the line through a sphere of arm A at t1 and a sphere of
/// arm B where it is when the object gets there. One episode in three, arm B holds (no task).
Scenario pass_on_episode(std::mt19937_64& rng, int index, const FamilyRobot& fr, std::string& what) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (;;) {
    RobotSpec robot = reaching_robot(rng, fr);
    const int first = unit(rng) < 0.5 ? 0 : 1, second = 1 - first;
    const bool held = unit(rng) < 1.0 / 3.0;
    if (held) robot.arms[static_cast<std::size_t>(second)].waypoints.clear();
    Scenario s = one_robot("pass_on_" + std::to_string(index), robot);
    const Baseline b(s);
    const auto part1 = static_cast<Part>(static_cast<int>(unit(rng) * 3.0) % 3);
    const auto part2 = static_cast<Part>(static_cast<int>(unit(rng) * 3.0) % 3);
    const std::vector<int> s1 = part_spheres(b.controller(), first, part1);
    const std::vector<int> s2 = part_spheres(b.controller(), second, part2);
    const int m1 = s1[static_cast<std::size_t>(unit(rng) * static_cast<double>(s1.size())) % s1.size()];
    const int m2 = s2[static_cast<std::size_t>(unit(rng) * static_cast<double>(s2.size())) % s2.size()];
    const double t1 = 1.5 + 6.5 * unit(rng), v = 0.5 + 1.5 * unit(rng), r = 0.04 + 0.06 * unit(rng);
    const Vec3 p1 = b.sphere(first, m1, t1) + in_ball(rng, kAimRadius_m);
    double t2 = t1 + (b.sphere(second, m2, t1) - p1).norm() / v;
    for (int i = 0; i < 3; ++i) t2 = t1 + (b.sphere(second, m2, t2) - p1).norm() / v;
    const Vec3 p2 = b.sphere(second, m2, t2);
    if ((p2 - p1).norm() < 0.2 || t2 > kDuration_s - 0.5) continue;
    const Vec3 velocity = (p2 - p1) / (t2 - t1);
    const ObstacleSpec o = through(p1, t1, velocity, r);
    if (!clear_of_robot(fr, o, s.duration_s)) continue;
    s.obstacles.push_back(o);
    what = format("r %.3f m at %.2f m/s through the %s %s at %.2f s, on to the %s%s %s at %.2f s", r, velocity.norm(),
                  fr.side(first), part_name(part1), t1, held ? "held " : "", fr.side(second), part_name(part2), t2);
    return s;
  }
}

/// Distance from point p to the surface of the nearest base-fixed sphere.
double to_torso(const FamilyRobot& fr, const Vec3& p) {
  double best = 1e9;
  for (const Sphere3& s : fr.immovable) best = std::min(best, (p - s.center).norm() - s.radius);
  return best;
}

/// One arm works close to the torso (its tool 8-25 cm from a base-fixed body, every sphere of it
/// 3 cm clear) from 2-3 s for 3 s; meanwhile something arrives at it at 0.5-2 m/s.
Scenario near_torso_episode(std::mt19937_64& rng, int index, const FamilyRobot& fr, std::string& what) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  for (;;) {
    RobotSpec robot = reaching_robot(rng, fr);
    const int arm = fr.pick(unit(rng));
    // A configuration with the tool near the body: drawn wide around neutral until one fits.
    Scenario probe = one_robot("probe", robot);
    const auto controller = make_controller(probe);
    JointVector q_near;
    bool found = false;
    const JointVector spread = (JointVector() << 1.0, 0.6, 1.2, 0.9, 1.2, 0.8, 1.2).finished();
    for (int i = 0; i < 400 && !found; ++i) {
      q_near = fr.neutral(arm);
      for (int j = 0; j < kNumJoints; ++j) q_near(j) += spread(j) * u(rng);
      const ArmModel& m = controller->arm_model(arm);
      q_near = q_near.cwiseMax(m.lower_rad).cwiseMin(m.upper_rad);
      ArmData d;
      forward_kinematics(m, d, q_near);
      const double gap = to_torso(fr, d.tool.p);
      if (gap < 0.08 || gap > 0.25) continue;
      control::ArmSpheres spheres;
      const int n = controller->arm_spheres(arm, q_near, spheres);
      const control::StaticSpheres& statics = controller->static_spheres();
      bool clear = true;
      for (int k = 0; k < n && clear; ++k) {
        for (int st = 0; st < statics.size() && clear; ++st) {
          if (controller->model().masked(arm, k, st)) continue;
          clear =
              (spheres[k].center_m - statics[st].center_m).norm() > spheres[k].radius_m + statics[st].radius_m + 0.03;
        }
      }
      found = clear;
    }
    if (!found) continue;
    ArmTask& task = robot.arms[static_cast<std::size_t>(arm)];
    const double t1 = 2.0 + unit(rng);
    Waypoint go, stay, back;
    go.t_s = t1;
    go.is_joints = stay.is_joints = back.is_joints = true;
    go.q_rad = stay.q_rad = q_near;
    stay.t_s = t1 + 3.0;
    back.t_s = t1 + 5.0;
    back.q_rad = fr.neutral(arm);
    task.waypoints = {go, stay, back};
    Scenario s = one_robot("near_torso_" + std::to_string(index), robot);
    const Baseline b(s);
    const auto part = static_cast<Part>(static_cast<int>(unit(rng) * 3.0) % 3);
    const double t_hit = t1 + 0.5 + 2.0 * unit(rng), v = 0.5 + 1.5 * unit(rng), r = 0.05 + 0.05 * unit(rng);
    ObstacleSpec o;
    if (!aimed(rng, fr, b, arm, part, t_hit, v, r, false, o)) continue;
    s.obstacles.push_back(o);
    what = format("r %.3f m at %.2f m/s at the %s %s at %.2f s, the arm working near the torso", r, v, fr.side(arm),
                  part_name(part), t_hit);
    return s;
  }
}

/// A person-sized body (r 0.15-0.25 m) walking in at 1.6 m/s (ISO 13855's walking speed), nearly
/// level, at where an arm is: half of them walk on through, half slow down to stop there (at 2 m/s^2:
/// a person does not stop or start at once), stand for 1-2 s and walk back out the way they came.
Scenario person_episode(std::mt19937_64& rng, int index, const FamilyRobot& fr, std::string& what) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  constexpr double kWalk_mps = 1.6, kStart_mps2 = 2.0, kSample_s = 0.05;
  for (;;) {
    Scenario s = one_robot("person_" + std::to_string(index), reaching_robot(rng, fr));
    const Baseline b(s);
    const int arm = fr.pick(unit(rng));
    const auto part = static_cast<Part>(static_cast<int>(unit(rng) * 3.0) % 3);
    const double t_hit = 1.5 + 6.0 * unit(rng), r = 0.15 + 0.10 * unit(rng);
    const bool stops = unit(rng) < 0.5;
    ObstacleSpec o;
    if (!aimed(rng, fr, b, arm, part, t_hit, kWalk_mps, r, true, o)) continue;
    if (stops) {
      // Along the line of approach, s = 0 where the aimed sphere is: in at walking speed, slowing to
      // a stop there at t_hit, standing, then back out the same way; sampled every kSample_s.
      const Vec3 d = o.trajectory.velocity_mps.normalized(), p = o.trajectory.position(t_hit);
      const double stay = 1.0 + unit(rng), ramp = kWalk_mps / kStart_mps2, ramp_length = 0.5 * kWalk_mps * ramp;
      const double t_slow = t_hit - ramp, t_leave = t_hit + stay;
      auto along = [&](double t) {
        if (t <= t_slow) return -ramp_length - kWalk_mps * (t_slow - t);
        if (t <= t_hit) return -0.5 * kStart_mps2 * (t_hit - t) * (t_hit - t);
        if (t <= t_leave) return 0.0;
        if (t <= t_leave + ramp) return -0.5 * kStart_mps2 * (t - t_leave) * (t - t_leave);
        return -ramp_length - kWalk_mps * (t - t_leave - ramp);
      };
      ObstacleSpec w;
      w.radius_m = r;
      w.trajectory.kind = Trajectory::Kind::kWaypoints;
      for (double t = 0.0; t <= s.duration_s + 1e-9; t += kSample_s)
        w.trajectory.points.emplace_back(t, p + along(t) * d);
      if (!clear_of_robot(fr, w, s.duration_s)) continue;
      o = w;
    }
    s.obstacles.push_back(o);
    what = format("r %.3f m walking in at %.1f m/s at the %s %s at %.2f s%s", r, kWalk_mps, fr.side(arm),
                  part_name(part), t_hit, stops ? ", stopping there" : "");
    return s;
  }
}

}  // namespace

const char* to_string(Family f) {
  switch (f) {
    case Family::kCrossing:
      return "crossing";
    case Family::kThrown:
      return "thrown";
    case Family::kHeadOn:
      return "head_on";
    case Family::kPassOn:
      return "pass_on";
    case Family::kNearTorso:
      return "near_torso";
    case Family::kPerson:
      return "person";
  }
  return "?";
}

bool parse_family(const std::string& name, Family& out) {
  for (int i = 0; i < kNumFamilies; ++i) {
    if (name == to_string(static_cast<Family>(i))) {
      out = static_cast<Family>(i);
      return true;
    }
  }
  return false;
}

bool family_applies(Family family, RobotType type) {
  return family != Family::kPassOn || robot_model(type).robot->num_arms >= 2;
}

FamilySource::FamilySource(Family family, std::uint64_t seed, RobotType type)
    // Each family draws from its own stream; crossing's is the suite's own (seed S is the suite's S).
    : family_(family), type_(type), rng_(seed ^ (0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(family))) {}

Scenario FamilySource::next(std::string* what) {
  std::string line;
  Scenario s;
  const int index = index_++;
  const FamilyRobot& fr = family_robot(type_);
  if (!family_applies(family_, type_)) {
    throw ScenarioError(std::string(to_string(family_)) + " needs a robot with two arms; a " + to_string(type_) +
                        " has one");
  }
  switch (family_) {
    case Family::kCrossing:
      s = crossing_episode(rng_, index, fr);
      line = std::to_string(s.obstacles.size()) + " crossing sphere(s) at 0.15-0.35 m/s";
      break;
    case Family::kThrown:
      s = thrown_episode(rng_, index, fr, line);
      break;
    case Family::kHeadOn:
      s = head_on_episode(rng_, index, fr, line);
      break;
    case Family::kPassOn:
      s = pass_on_episode(rng_, index, fr, line);
      break;
    case Family::kNearTorso:
      s = near_torso_episode(rng_, index, fr, line);
      break;
    case Family::kPerson:
      s = person_episode(rng_, index, fr, line);
      break;
  }
  s.description = std::string(to_string(family_)) + " episode " + std::to_string(index) + ": " + line;
  if (what != nullptr) *what = line;
  return s;
}

bool goal_blocked(const Scenario& s) {
  const auto controller = make_controller(s);
  for (int a = 0; a < controller->num_arms(); ++a) {
    const ArmTask& task = arm_task(s, a);
    if (task.waypoints.empty() || !task.waypoints.back().is_joints) continue;
    control::ArmSpheres spheres;
    const int n = controller->arm_spheres(a, task.waypoints.back().q_rad, spheres);
    for (const ObstacleSpec& o : s.obstacles) {
      const Vec3 c = o.trajectory.position(s.duration_s);
      for (int m = 0; m < n; ++m) {
        if ((spheres[m].center_m - c).norm() < spheres[m].radius_m + o.radius_m) return true;
      }
    }
  }
  return false;
}

std::vector<std::vector<JointVector>> baseline_joints(const Scenario& scenario) {
  Scenario s = scenario;
  s.obstacles.clear();
  s.planner_name = "none";
  (void)apply_planner("none", s.parameters);
  const auto controller = make_controller(s);
  const int arms = controller->num_arms();
  const double dt = s.parameters.period_s;
  auto inputs = std::make_unique<control::Inputs>();
  auto outputs = std::make_unique<control::Outputs>();
  std::vector<JointVector> q(static_cast<std::size_t>(arms)), qd(static_cast<std::size_t>(arms), JointVector::Zero());
  for (int a = 0; a < arms; ++a) q[static_cast<std::size_t>(a)] = arm_task(s, a).initial_rad;
  std::vector<std::vector<JointVector>> out{q};
  const int steps = static_cast<int>(s.duration_s / dt + 0.5);
  for (int k = 0; k < steps; ++k) {
    set_task_inputs(s, *controller, k * dt, dt, *inputs);
    for (int a = 0; a < arms; ++a) {
      inputs->arms[static_cast<std::size_t>(a)].q_rad = q[static_cast<std::size_t>(a)];
      inputs->arms[static_cast<std::size_t>(a)].qd_radps = qd[static_cast<std::size_t>(a)];
    }
    controller->step(*inputs, *outputs);
    for (int a = 0; a < arms; ++a) {
      q[static_cast<std::size_t>(a)] = outputs->arms[static_cast<std::size_t>(a)].q_cmd_rad;
      qd[static_cast<std::size_t>(a)] = outputs->arms[static_cast<std::size_t>(a)].qd_cmd_radps;
    }
    out.push_back(q);
  }
  return out;
}

}  // namespace cfk::sim
