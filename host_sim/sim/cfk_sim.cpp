// cfk-sim: the Baxter arms of a scenario on ODE, each arm a CAN node (cfk::drive::DriveNode) on a
// SocketCAN bus. Writes a JSON summary (contacts, goals, servo tracking, every frame counter).
//
//   cfk-sim SCENARIO [--iface vcan0] [--mode lockstep|realtime] [--duration S] [--timeout S]
//           [--sync-grace S] [--summary FILE] [--csv FILE] [--physics-dt S] [--start-timeout S] [--rate HZ]
//
// lockstep: one period of physics per SYNC (deterministic). When no SYNC comes for --sync-grace
//   seconds of wall time (default 2; the controller is gone), the drives' clocks run on by themselves, one
//   period per period of wall time, so their watchdogs can act.
// realtime: one period of physics per period of wall time; commands apply at the next SYNC.
// In both modes the world's clock (the scenario's time, which moves the obstacles) starts with the
// first SYNC, as the controller's does: a world that ran on while the controller started up would
// put every obstacle ahead of where the controller reads it from the scenario (measured: 68 contact
// steps at 100 Hz in realtime with the clock started at launch).
// The run ends when every node has been stopped by NMT, or at --duration of simulated time; it
// gives up when no SYNC comes within --start-timeout seconds (default 60) of starting.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "drive/drive_node.hpp"
#include "kinematics/kinematics.hpp"
#include "linux/cli.hpp"
#include "linux/clock.hpp"
#include "linux/record/json_summary.hpp"
#include "linux/record/motion.hpp"
#include "linux/socketcan.hpp"
#include "ode/world.hpp"
#include "run/exact_clearance.hpp"
#include "scenario/scenario.hpp"

namespace {

using namespace cfk;
using nlohmann::json;

constexpr const char* kProgram = "cfk-sim";
constexpr const char* kUsage =
    "usage: cfk-sim SCENARIO [--iface vcan0] [--mode lockstep|realtime] [--duration S] [--timeout S]\n"
    "               [--sync-grace S] [--summary FILE] [--csv FILE] [--physics-dt S] [--start-timeout S] [--rate HZ]\n"
    "               [--help] [--version]\n";

double wall_s() { return 1e-9 * static_cast<double>(hal::MonotonicClock().now_ns()); }

const char* drive_name(proto::DriveState s) {
  switch (s) {
    case proto::DriveState::kDisabled:
      return "disabled";
    case proto::DriveState::kReady:
      return "ready";
    case proto::DriveState::kEnabled:
      return "enabled";
    case proto::DriveState::kHold:
      return "hold";
    case proto::DriveState::kFault:
      return "fault";
  }
  return "?";
}

/// What the summary tells about one arm over the run.
struct ArmRecord {
  double servo_error_max_rad = 0.0;  ///< |measured - setpoint| at the end of a moving period
  double step_ratio_max = 0.0;       ///< max over periods and joints of |dq| / (v_max * period)
  double tool_error_max_m = 0.0;     ///< tool (measured joints) vs tool (setpoint), moving periods
  double last_command_s = -1.0;      ///< sim time of the last applied command
  double hold_entered_s = -1.0;      ///< sim time the drive first went to hold after commands
  JointVector hold_q = JointVector::Zero();
  double motion_after_hold_max_rad = 0.0;
  JointVector last_command_q = JointVector::Zero();  ///< measured joints when the last command was applied
  double motion_after_last_command_max_rad = 0.0;    ///< how far the arm went after it, whatever happened
  double speed_at_last_command_radps = 0.0;          ///< largest joint speed then (was it moving?)
  sim::MotionMeter motion{0.01};                     ///< the measured joints, one sample a period
  Eigen::Vector3d tool_start = Eigen::Vector3d::Zero();
  double tool_excursion_m = 0.0;  ///< largest distance of the tool from where it started
};

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  std::string scenario_path = argv[1], iface = "vcan0", mode = "lockstep", summary_path, csv_path;
  double duration = -1.0, timeout = 0.2, grace = 2.0, physics_dt = 0.001, start_timeout = 60.0, rate = 0.0;
  cli::Options options(argc, argv, 2, kProgram, kUsage);
  options.text("--iface", iface).text("--mode", mode).number("--duration", duration).number("--timeout", timeout);
  options.number("--sync-grace", grace).number("--physics-dt", physics_dt).number("--start-timeout", start_timeout);
  options.number("--rate", rate).text("--summary", summary_path).text("--csv", csv_path);
  if (const int rc = options.parse(); rc >= 0) return rc;
  if ((mode != "lockstep" && mode != "realtime") || !(timeout > 0.0) || !(grace > 0.0) || !(physics_dt > 0.0)) {
    return cli::usage_error(kProgram, kUsage,
                            "--mode must be lockstep or realtime, --timeout, --sync-grace and --physics-dt positive");
  }

  sim::Scenario sc;
  try {
    sc = sim::load_scenario(scenario_path);
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-sim: error: %s\n", e.what());
    return 1;
  }
  if (rate > 0.0) sc.parameters.period_s = 1.0 / rate;  // as cfk-controller --rate
  const double period = sc.parameters.period_s;
  if (duration <= 0.0) duration = sc.duration_s + 1.0;

  std::unique_ptr<sim::OdeWorld> world;
  std::vector<ArmModel> models;
  try {
    world = std::make_unique<sim::OdeWorld>(sc, physics_dt);
    for (int a = 0; a < world->num_arms(); ++a) models.push_back(sim::world_arm_model(sc, a));
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-sim: error: %s\n", e.what());
    return 1;
  }
  const int arms = world->num_arms();

  std::vector<hal::IdFilter> filters{{proto::kNmtId, 0x7FF}, {proto::kSyncId, 0x7FF}};
  for (int a = 0; a < arms; ++a)
    filters.push_back({proto::kCommandBase + static_cast<std::uint32_t>(proto::node_of_arm(a)), 0x7FF});
  std::string error;
  auto bus = hal::SocketCan::open(iface, filters, error);
  if (!bus) {
    std::fprintf(stderr, "cfk-sim: error: %s\n", error.c_str());
    return 1;
  }

  std::vector<drive::DriveNode> drives(static_cast<std::size_t>(arms));
  std::vector<ArmRecord> records(static_cast<std::size_t>(arms), ArmRecord{});
  for (int a = 0; a < arms; ++a) {
    ArmRecord& r = records[static_cast<std::size_t>(a)];
    r.motion = sim::MotionMeter(period);
    ArmData d0;
    forward_kinematics(models[static_cast<std::size_t>(a)], d0, world->q(a));
    r.tool_start = d0.tool.p;
    r.motion.add(0.0, world->q(a), JointVector::Zero(),
                 !sim::arm_task(sc, a).waypoints.empty() &&
                     sim::goal_error(sim::arm_task(sc, a), models[static_cast<std::size_t>(a)], world->q(a)).reached());
  }
  for (int a = 0; a < arms; ++a) {
    drive::DriveConfig cfg;
    cfg.node = proto::node_of_arm(a);
    cfg.period_s = period;
    cfg.command_timeout_s = timeout;
    drives[static_cast<std::size_t>(a)].configure(cfg, models[static_cast<std::size_t>(a)]);
    drives[static_cast<std::size_t>(a)].boot(world->q(a), 0.0);
  }
  std::array<Pose, kMaxRobots> bases{};
  for (std::size_t r = 0; r < sc.robots.size() && r < bases.size(); ++r) bases[r] = sc.robots[r].base;
  const sim::ExactClearance exact(static_cast<int>(sc.robots.size()), bases);
  double exact_min_m = 1e9;
  int exact_contact_periods = 0;
  std::FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
  if (csv) {
    std::fprintf(csv, "t");
    for (int a = 0; a < arms; ++a) {
      for (int j = 0; j < kNumJoints; ++j) std::fprintf(csv, ",a%d_q%d", a, j);
      for (int j = 0; j < kNumJoints; ++j) std::fprintf(csv, ",a%d_sp%d", a, j);
      std::fprintf(csv, ",a%d_drive", a);
    }
    std::fprintf(csv, ",contact_steps,min_clearance\n");
  }

  std::uint64_t send_failures = 0, frames_in = 0, error_frames = 0;
  auto flush = [&]() {
    for (auto& d : drives) {
      hal::CanFrame f;
      while (d.pop(f)) send_failures += bus->send(f) != hal::BusStatus::kOk;
    }
  };
  auto report_all = [&](double t) {
    for (int a = 0; a < arms; ++a)
      drives[static_cast<std::size_t>(a)].report(world->q(a), world->qd(a), world->effort(a), t);
  };
  flush();  // boot-up heartbeats

  double t = 0.0;
  int periods = 0, sync_periods = 0, free_run_periods = 0;
  const double started_wall = wall_s();
  double last_progress_wall = started_wall, next_tick_wall = started_wall + period;
  bool stopped = false;
  while (t < duration - 1e-9 && !stopped) {
    bool sync = false;
    // Before the first SYNC nothing runs: wait for frames (at most 0.1 s, to check the time-out).
    const double deadline = sync_periods == 0    ? wall_s() + 0.1
                            : mode == "lockstep" ? last_progress_wall + grace
                                                 : next_tick_wall;
    const double wait = deadline - wall_s();
    if (wait > 0.0) bus->wait(static_cast<std::int64_t>(wait * 1e9));
    hal::CanFrame f;
    hal::BusStatus s;
    bool nmt = false;
    // At most 512 frames per pass: a flood cannot hold the loop (the next pass reads on).
    for (int batch = 0; batch < 512 && (s = bus->receive(f)) != hal::BusStatus::kEmpty; ++batch) {
      if (s == hal::BusStatus::kErrorFrame) {
        ++error_frames;
        continue;
      }
      if (s != hal::BusStatus::kOk) break;
      ++frames_in;
      for (auto& d : drives) {
        const drive::FrameUse use = d.on_frame(f, t);
        if (use == drive::FrameUse::kAccepted && (f.id & 0x7FFU) == proto::kSyncId) sync = true;
        if (use == drive::FrameUse::kAccepted && (f.id & 0x7FFU) == proto::kNmtId) nmt = true;
      }
      // In lockstep the period is run at the SYNC itself: frames after it belong to the next.
      if (sync && mode == "lockstep") break;
    }
    if (nmt) report_all(t);  // a state frame on every NMT change, so the controller sees the drives at once
    const double now = wall_s();
    if (sync_periods == 0 && !sync && now - started_wall > start_timeout) {
      std::fprintf(stderr, "cfk-sim: error: no SYNC within %.0f s of starting (is cfk-controller running on %s?)\n",
                   start_timeout, iface.c_str());
      return 1;
    }
    // Lockstep time starts with the first SYNC; only then do the drives' clocks run on alone.
    const bool free_run =
        sync_periods > 0 && !sync && (mode == "lockstep" ? now >= last_progress_wall + grace : now >= next_tick_wall);
    if (!sync && !free_run) {
      flush();
      continue;
    }
    if (mode == "lockstep" && !sync) {
      for (auto& d : drives) d.idle(t);
      ++free_run_periods;
      last_progress_wall = now - grace + period;  // from now on one period per period of wall time
    } else if (mode == "lockstep") {
      last_progress_wall = now;
    }
    if (mode == "realtime") {
      if (sync_periods == 0) next_tick_wall = now;  // the first SYNC starts the world's clock
      if (!sync)
        for (auto& d : drives) d.idle(t);
      next_tick_wall += period;
    }
    sync_periods += sync;
    std::vector<JointVector> before(static_cast<std::size_t>(arms));
    for (int a = 0; a < arms; ++a) {
      before[static_cast<std::size_t>(a)] = world->q(a);
      world->set_setpoint(a, drives[static_cast<std::size_t>(a)].setpoint());
    }
    world->advance(t, period);
    t += period;
    ++periods;
    // A 100 Hz state carries the period's mean velocity (what a drive's filtered estimate gives;
    // ODE's instantaneous hinge rate spikes when a joint meets its stop) and the motor's torque,
    // which cannot exceed its effort limit (the stop's reaction is not the motor's).
    for (int a = 0; a < arms; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      const JointVector effort =
          world->effort(a).cwiseMax(-models[ua].effort_limit_nm).cwiseMin(models[ua].effort_limit_nm);
      drives[ua].report(world->q(a), (world->q(a) - before[ua]) / period, effort, t);
    }
    for (int a = 0; a < arms; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      const drive::DriveNode& d = drives[ua];
      ArmRecord& r = records[ua];
      const JointVector q = world->q(a);
      const drive::Setpoint& sp = d.setpoint();
      for (int j = 0; j < kNumJoints; ++j) {
        r.step_ratio_max =
            std::max(r.step_ratio_max, std::fabs(q(j) - before[ua](j)) / (models[ua].velocity_limit_radps(j) * period));
      }
      if (sp.moving) {
        r.last_command_s = t - period;
        r.last_command_q = q;
        r.motion_after_last_command_max_rad = 0.0;
        r.speed_at_last_command_radps = world->qd(a).cwiseAbs().maxCoeff();
        r.servo_error_max_rad = std::max(r.servo_error_max_rad, (q - sp.q_to).cwiseAbs().maxCoeff());
        ArmData dm, ds;
        forward_kinematics(models[ua], dm, q);
        forward_kinematics(models[ua], ds, sp.q_to);
        r.tool_error_max_m = std::max(r.tool_error_max_m, (dm.tool.p - ds.tool.p).norm());
      }
      if (r.last_command_s >= 0.0) {
        r.motion_after_last_command_max_rad =
            std::max(r.motion_after_last_command_max_rad, (q - r.last_command_q).cwiseAbs().maxCoeff());
      }
      if (r.hold_entered_s < 0.0 && r.last_command_s >= 0.0 && d.state() == proto::DriveState::kHold) {
        r.hold_entered_s = t - period;  // the drive held from the start of this period
        r.hold_q = before[ua];
      }
      if (r.hold_entered_s >= 0.0)
        r.motion_after_hold_max_rad = std::max(r.motion_after_hold_max_rad, (q - r.hold_q).cwiseAbs().maxCoeff());
      const sim::ArmTask& task = sim::arm_task(sc, a);
      r.motion.add(t, q, (q - before[ua]) / period,
                   !task.waypoints.empty() && sim::goal_error(task, models[ua], q).reached());
      ArmData dq;
      forward_kinematics(models[ua], dq, q);
      r.tool_excursion_m = std::max(r.tool_excursion_m, (dq.tool.p - r.tool_start).norm());
    }
    flush();
    // The exact clearance (FCL, URDF geometry) at the measured joints and the obstacles' true
    // positions: what ODE's contacts cannot say (how near the run came), per period.
    std::vector<JointVector> q_now(static_cast<std::size_t>(arms));
    for (int a = 0; a < arms; ++a) q_now[static_cast<std::size_t>(a)] = world->q(a);
    std::vector<control::Obstacle> obstacles_now;
    for (const sim::ObstacleSpec& o : sc.obstacles) {
      obstacles_now.push_back(control::Obstacle{o.trajectory.position(t), o.radius_m, Eigen::Vector3d::Zero()});
    }
    const sim::ClearanceReport clearance = exact.measure(models, q_now, obstacles_now);
    exact_min_m = std::min(exact_min_m, clearance.min_distance_m);
    exact_contact_periods += clearance.contacts > 0;
    if (csv) {
      std::fprintf(csv, "%.4f", t);
      for (int a = 0; a < arms; ++a) {
        const JointVector q = world->q(a);
        for (int j = 0; j < kNumJoints; ++j) std::fprintf(csv, ",%.6f", q(j));
        for (int j = 0; j < kNumJoints; ++j)
          std::fprintf(csv, ",%.6f", drives[static_cast<std::size_t>(a)].setpoint().q_to(j));
        std::fprintf(csv, ",%s", drive_name(drives[static_cast<std::size_t>(a)].state()));
      }
      std::fprintf(csv, ",%d,%.5f\n", world->contacts().contact_steps, clearance.min_distance_m);
    }
    stopped = std::all_of(drives.begin(), drives.end(),
                          [](const drive::DriveNode& d) { return d.nmt() == proto::NmtState::kStopped; });
  }
  flush();
  if (csv) std::fclose(csv);

  const sim::ContactReport& contacts = world->contacts();
  json out;
  out["scenario"] = sc.name;
  out["mode"] = mode;
  out["sim_time_s"] = t;
  out["periods"] = periods;
  out["sync_periods"] = sync_periods;
  out["free_run_periods"] = free_run_periods;
  out["stopped_by_nmt"] = stopped;
  out["frames_in"] = frames_in;
  out["error_frames"] = error_frames;
  out["send_failures"] = send_failures;
  out["rx_overflow"] = bus->counters().rx_overflow;
  out["contacts"] = {{"contact_steps", contacts.contact_steps},
                     {"arm_arm", contacts.pairs_by_kind[0]},
                     {"arm_obstacle", contacts.pairs_by_kind[1]},
                     {"arm_body", contacts.pairs_by_kind[2]},
                     {"max_depth_m", contacts.max_depth_m}};
  json events = json::array();
  for (const auto& e : contacts.first) {
    static const char* kinds[] = {"arm_arm", "arm_obstacle", "arm_body"};
    events.push_back({{"t", e.t_s},
                      {"kind", kinds[static_cast<int>(e.kind)]},
                      {"arm", e.arm},
                      {"body", e.body},
                      {"other", e.other},
                      {"other_body", e.other_body},
                      {"depth_m", e.depth_m}});
  }
  out["contacts"]["first"] = events;
  out["exact_clearance"] = {{"min_m", exact_min_m}, {"contact_periods", exact_contact_periods}};
  bool goals = true;
  json arms_json = json::array();
  std::vector<sim::MotionSummary> tasked_motion, all_motion;
  for (int a = 0; a < arms; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const drive::DriveCounters& c = drives[ua].counters();
    const ArmRecord& r = records[ua];
    const sim::ArmTask& task = sim::arm_task(sc, a);
    const sim::GoalError g = sim::goal_error(task, models[ua], world->q(a));
    const bool tasked = !task.waypoints.empty();
    goals = goals && (!tasked || g.reached());
    const sim::MotionSummary m = r.motion.summary();
    all_motion.push_back(m);
    if (tasked) tasked_motion.push_back(m);
    json refused = json::object();
    static const char* refusals[] = {"not_operational", "faulted", "step_too_large", "fault_persists",
                                     "reset_while_enabled"};
    for (int i = 0; i < drive::kNumCommandRefusals; ++i) {
      if (c.command_refused[static_cast<std::size_t>(i)] != 0)
        refused[refusals[i]] = c.command_refused[static_cast<std::size_t>(i)];
    }
    const int contact_pairs = ua < contacts.pairs_by_arm.size() ? contacts.pairs_by_arm[ua] : 0;
    ArmData d_end;
    forward_kinematics(models[ua], d_end, world->q(a));
    arms_json.push_back({{"node", proto::node_of_arm(a)},
                         {"contact_pairs", contact_pairs},
                         {"tool_excursion_m", r.tool_excursion_m},
                         {"tool_offset_end_m", (d_end.tool.p - r.tool_start).norm()},
                         {"drive", drive_name(drives[ua].state())},
                         {"tasked", tasked},
                         {"goal_reached", !tasked || g.reached()},
                         {"goal_position_error_m", g.position_m},
                         {"goal_orientation_error_rad", g.orientation_rad},
                         {"servo_error_max_rad", r.servo_error_max_rad},
                         {"tool_error_max_m", r.tool_error_max_m},
                         {"step_ratio_max", r.step_ratio_max},
                         {"last_command_s", r.last_command_s},
                         {"hold_entered_s", r.hold_entered_s},
                         {"motion_after_hold_max_rad", r.motion_after_hold_max_rad},
                         {"motion_after_last_command_max_rad", r.motion_after_last_command_max_rad},
                         {"speed_at_last_command_radps", r.speed_at_last_command_radps},
                         {"final_speed_radps", world->qd(a).cwiseAbs().maxCoeff()},
                         {"one_period_travel_max_rad", (models[ua].velocity_limit_radps * period).maxCoeff()},
                         {"commands_accepted", c.commands_accepted},
                         {"commands_applied", c.commands_applied},
                         {"commands_superseded", c.commands_superseded},
                         {"syncs", c.syncs},
                         {"syncs_without_command", c.syncs_without_command},
                         {"timeouts", c.timeouts},
                         {"faults", c.faults},
                         {"emcy_sent", c.emcy_sent},
                         {"states_unsent", c.states_unsent},
                         {"rejected_total", c.rejected()},
                         {"command_rejected", sim::status_counts(c.command_rejected)},
                         {"command_refused", refused},
                         {"nmt_rejected", sim::status_counts(c.nmt_rejected)},
                         {"sync_rejected", sim::status_counts(c.sync_rejected)},
                         {"motion", m.json()}});
  }
  out["arms"] = arms_json;
  out["goal_reached"] = goals;
  // Motion quality of the measured joints, of the arms with a task (every arm when none has one).
  out["motion"] = sim::MotionMeter::combine(tasked_motion.empty() ? all_motion : tasked_motion).json();
  sim::write_summary(out, summary_path);
  return 0;
}
