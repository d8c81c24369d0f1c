#include "run/episode.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

#include "control/input_checks.hpp"
#include "generated/baxter_model.hpp"
#include "ik/pose_error.hpp"
#include "linux/record/cycle_log.hpp"
#include "linux/record/json_summary.hpp"
#include "run/exact_clearance.hpp"

namespace cfk::sim {
namespace {

using Clock = std::chrono::steady_clock;

/// Tracking error counts only once an arm has tracked unobstructed for this long (s): right after
/// an avoidance the arm is still catching up with its target.
constexpr double kSteadyTracking_s = 1.0;

}  // namespace

nlohmann::json EpisodeSummary::to_json() const {
  nlohmann::json arms_json = nlohmann::json::array();
  for (const ArmReport& r : arms) {
    nlohmann::json a{{"tasked", r.tasked},
                     {"goal_reached", r.goal_reached},
                     {"goal_error_m", r.goal_error_m},
                     {"tool_excursion_m", r.tool_excursion_m},
                     {"tool_offset_end_m", r.tool_offset_end_m},
                     {"refused_cycles", r.refused_cycles}};
    if (r.refused_cycles > 0) {
      a["first_refusal_s"] = r.first_refusal_s;
      a["first_refusal"] = control::to_string(r.first_refusal);
    }
    arms_json.push_back(a);
  }
  return nlohmann::json{{"scenario", scenario},
                        {"planner", planner},
                        {"cycles", cycles},
                        {"collisions", collisions},
                        {"exact_contact_cycles", exact_contact_cycles},
                        {"min_clearance_m", min_clearance_m},
                        {"max_tracking_error_m", max_tracking_error_m},
                        {"goal_reached", goal_reached},
                        {"cycle_us", {{"mean", cycle_mean_us}, {"p99", cycle_p99_us}, {"max", cycle_max_us}}},
                        {"arm_cycles", record::arm_status_counts(arm_cycles)},
                        {"motion", motion.json()},
                        {"arms", arms_json}};
}

std::vector<std::string> refusal_messages(const EpisodeSummary& s) {
  std::vector<std::string> out;
  for (std::size_t a = 0; a < s.arms.size(); ++a) {
    const ArmReport& r = s.arms[a];
    if (r.refused_cycles == 0) continue;
    char line[256];
    std::snprintf(line, sizeof line,
                  "arm %zu (%s): target refused from t = %.2f s, %d of %d cycles: %s; it held and yielded", a,
                  r.name.c_str(), r.first_refusal_s, r.refused_cycles, s.cycles, control::to_string(r.first_refusal));
    out.emplace_back(line);
  }
  return out;
}

EpisodeSummary run_episode(const Scenario& sc, const EpisodeFiles& files) {
  auto controller = make_controller(sc);
  const int arms = controller->num_arms();
  const double dt = sc.parameters.period_s;
  std::vector<ArmModel> models;
  std::vector<const ArmTask*> tasks;
  for (int a = 0; a < arms; ++a) {
    models.push_back(controller->arm_model(a));
    tasks.push_back(&arm_task(sc, a));
  }
  const ExactClearance exact(controller_setup(sc));

  auto inputs = std::make_unique<control::Inputs>();
  auto outputs = std::make_unique<control::Outputs>();
  std::vector<JointVector> q(static_cast<std::size_t>(arms)), qd(static_cast<std::size_t>(arms), JointVector::Zero());
  for (int a = 0; a < arms; ++a) q[static_cast<std::size_t>(a)] = tasks[static_cast<std::size_t>(a)]->initial_rad;

  // Motion quality of the arms with a task (of every arm when none has one).
  std::vector<int> measured;
  for (int a = 0; a < arms; ++a) {
    if (!tasks[static_cast<std::size_t>(a)]->waypoints.empty()) measured.push_back(a);
  }
  if (measured.empty()) {
    for (int a = 0; a < arms; ++a) measured.push_back(a);
  }
  std::vector<record::MotionMeter> meters(measured.size(), record::MotionMeter(dt));
  auto measure_motion = [&](double t) {
    for (std::size_t i = 0; i < measured.size(); ++i) {
      const auto a = static_cast<std::size_t>(measured[i]);
      const bool at_goal = !tasks[a]->waypoints.empty() && goal_error(*tasks[a], models[a], q[a]).reached();
      meters[i].add(t, q[a], qd[a], at_goal);
    }
  };
  measure_motion(0.0);
  if (files.joints != nullptr) files.joints->assign(1, q);

  // Each arm's tool, from where it started; its refused targets.
  std::vector<ArmReport> reports(static_cast<std::size_t>(arms));
  const CellLayout layout = cell_layout(sc);
  for (int a = 0; a < arms; ++a) {
    reports[static_cast<std::size_t>(a)].name =
        "robot " + std::to_string(layout.robot_of[static_cast<std::size_t>(a)]) + " " + arm_table(sc, a).name;
  }
  std::vector<Eigen::Vector3d> tool_start(static_cast<std::size_t>(arms));
  auto tool_of = [&](int a) {
    ArmData d;
    forward_kinematics(models[static_cast<std::size_t>(a)], d, q[static_cast<std::size_t>(a)]);
    return d.tool.p;
  };
  for (int a = 0; a < arms; ++a) tool_start[static_cast<std::size_t>(a)] = tool_of(a);

  record::CycleCsv csv(files.csv, arms, static_cast<int>(sc.obstacles.size()));
  record::GeometryCsv geometry(files.geometry);
  const int geometry_every = std::max(1, static_cast<int>(0.5 / dt + 0.5));

  const int steps = static_cast<int>(sc.duration_s / dt + 0.5);
  int sphere_collisions = 0, exact_contact_cycles = 0;
  double min_clearance = 1e9, max_tracking = 0.0;
  std::vector<double> cycle_us;
  control::ArmStatusCounts status_count{};
  std::vector<int> tracking_run(static_cast<std::size_t>(arms), 0);
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    set_task_inputs(sc, *controller, t, dt, *inputs);
    for (int a = 0; a < arms; ++a) {
      auto& in = inputs->arms[static_cast<std::size_t>(a)];
      in.q_rad = q[static_cast<std::size_t>(a)];
      in.qd_radps = qd[static_cast<std::size_t>(a)];
    }
    if (files.on_inputs) files.on_inputs(k, *inputs);
    const auto t0 = Clock::now();
    controller->step(*inputs, *outputs);
    cycle_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());

    for (int a = 0; a < arms; ++a) {
      const auto& out = outputs->arms[static_cast<std::size_t>(a)];
      q[static_cast<std::size_t>(a)] = out.q_cmd_rad;
      qd[static_cast<std::size_t>(a)] = out.qd_cmd_radps;
      ++status_count[static_cast<std::size_t>(out.status)];
      int& run = tracking_run[static_cast<std::size_t>(a)];
      run = out.status == control::ArmStatus::kTracking ? run + 1 : 0;
      if (run * dt >= kSteadyTracking_s && inputs->arms[static_cast<std::size_t>(a)].has_target) {
        ArmData d;
        forward_kinematics(models[static_cast<std::size_t>(a)], d, q[static_cast<std::size_t>(a)]);
        const auto& tgt = inputs->arms[static_cast<std::size_t>(a)].target;
        max_tracking = std::max(max_tracking, (d.tool.p - tgt.position_m).norm());
      }
    }
    // The world after the step: obstacles at t + dt.
    std::vector<control::Obstacle> truth;
    for (std::size_t o = 0; o < sc.obstacles.size(); ++o) {
      truth.push_back(control::Obstacle{sc.obstacles[o].trajectory.position(t + dt), sc.obstacles[o].radius_m,
                                        Eigen::Vector3d::Zero()});
    }
    // Sphere-model collisions: arm spheres against obstacles and other arms' spheres.
    bool overlap = false;
    std::vector<std::vector<control::WorldSphere>> spheres(static_cast<std::size_t>(arms));
    for (int a = 0; a < arms; ++a) {
      control::ArmSpheres at_q;
      const int n = controller->arm_spheres(a, q[static_cast<std::size_t>(a)], at_q);
      spheres[static_cast<std::size_t>(a)].assign(at_q.begin(), at_q.begin() + n);
    }
    for (int a = 0; a < arms && !overlap; ++a) {
      for (const auto& s : spheres[static_cast<std::size_t>(a)]) {
        for (const auto& o : truth) overlap = overlap || (s.center_m - o.center_m).norm() < s.radius_m + o.radius_m;
        for (int b = a + 1; b < arms; ++b) {
          for (const auto& s2 : spheres[static_cast<std::size_t>(b)]) {
            overlap = overlap || (s.center_m - s2.center_m).norm() < s.radius_m + s2.radius_m;
          }
        }
      }
    }
    sphere_collisions += overlap;
    const ClearanceReport report = exact.measure(models, q, truth);
    min_clearance = std::min(min_clearance, report.min_distance_m);
    exact_contact_cycles += report.contacts > 0;

    if (files.geometry && (k + 1) % geometry_every == 0) geometry.snapshot(t + dt, *controller, q, truth);
    csv.row(t + dt, *controller, *inputs, *outputs, q, qd, truth, report.min_distance_m, cycle_us.back());
    measure_motion(t + dt);
    if (files.joints != nullptr) files.joints->push_back(q);
    for (int a = 0; a < arms; ++a) {
      ArmReport& r = reports[static_cast<std::size_t>(a)];
      const control::InputFault fault = outputs->arms[static_cast<std::size_t>(a)].diagnostics.input_fault;
      if (control::is_target_fault(fault)) {
        if (r.refused_cycles++ == 0) {
          r.first_refusal_s = t;
          r.first_refusal = fault;
        }
      }
      r.tool_excursion_m = std::max(r.tool_excursion_m, (tool_of(a) - tool_start[static_cast<std::size_t>(a)]).norm());
    }
  }

  // Goal: every arm with a task ends within 1 cm and 0.05 rad of its final target.
  bool goal = true;
  for (int a = 0; a < arms; ++a) {
    const auto& task = *tasks[static_cast<std::size_t>(a)];
    if (!task.waypoints.empty())
      goal = goal && goal_error(task, models[static_cast<std::size_t>(a)], q[static_cast<std::size_t>(a)]).reached();
  }
  std::vector<double> sorted = cycle_us;
  std::sort(sorted.begin(), sorted.end());
  double mean = 0.0;
  for (double v : cycle_us) mean += v;
  mean /= static_cast<double>(cycle_us.size());
  EpisodeSummary out;
  out.scenario = sc.name;
  out.planner = sc.planner_name;
  out.cycles = steps;
  out.collisions = sphere_collisions;
  out.exact_contact_cycles = exact_contact_cycles;
  out.min_clearance_m = min_clearance;
  out.max_tracking_error_m = max_tracking;
  out.goal_reached = goal;
  out.cycle_mean_us = mean;
  out.cycle_p99_us = sorted[static_cast<std::size_t>(0.99 * static_cast<double>(sorted.size() - 1))];
  out.cycle_max_us = sorted.back();
  out.arm_cycles = status_count;
  for (int a = 0; a < arms; ++a) {
    ArmReport& r = reports[static_cast<std::size_t>(a)];
    const ArmTask& task = *tasks[static_cast<std::size_t>(a)];
    r.tasked = !task.waypoints.empty();
    if (r.tasked) {
      const GoalError g = goal_error(task, models[static_cast<std::size_t>(a)], q[static_cast<std::size_t>(a)]);
      r.goal_reached = g.reached();
      r.goal_error_m = g.position_m;
    }
    r.tool_offset_end_m = (tool_of(a) - tool_start[static_cast<std::size_t>(a)]).norm();
  }
  out.arms = reports;
  std::vector<record::MotionSummary> per_arm;
  for (const record::MotionMeter& m : meters) per_arm.push_back(m.summary());
  out.motion = record::MotionMeter::combine(per_arm);
  return out;
}

}  // namespace cfk::sim
