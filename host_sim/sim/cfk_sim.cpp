// cfk-sim: the Baxter arms of a scenario on ODE, each arm a CAN node (cfk::drive::DriveNode) on a
// SocketCAN bus. Writes a JSON summary (contacts, goals, servo tracking, every frame counter).
//
//   cfk-sim SCENARIO [--iface vcan0] [--mode lockstep|realtime] [--duration S] [--timeout S]
//           [--sync-grace S] [--summary FILE] [--csv FILE] [--physics-dt S] [--start-timeout S] [--rate HZ]
//
// --iface vcan0,vcan1,...: one bus per robot, in the scenario's robot order (a cell beyond one
//   bus, whose controllers coordinate over DDS); each robot's drives are on its bus only, and in
//   lockstep a period runs once every bus has had its SYNC. A bus whose SYNC has not come 3 s of
//   wall time after another's (its controller is gone: its peers give up on it after as long) is
//   absent: the periods run without it, its drives' clocks running on by themselves, until its
//   SYNC comes again. One name: every drive on that bus.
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
#include "hal/time.hpp"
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

double wall_s() { return hal::seconds_of(hal::MonotonicClock().now_ns()); }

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
  record::MotionMeter motion{0.01};                  ///< the measured joints, one sample a period
  Eigen::Vector3d tool_start = Eigen::Vector3d::Zero();
  double tool_excursion_m = 0.0;  ///< largest distance of the tool from where it started

  /// One period ending at t: the joints went from `before` to `q` (measured speed `qd`) under the
  /// drive's setpoint `sp`; `goal` whether the arm is at its task's goal.
  void add_period(const ArmModel& model, const drive::DriveNode& d, double t, double period, const JointVector& before,
                  const JointVector& q, const JointVector& qd, bool goal) {
    const drive::Setpoint& sp = d.setpoint();
    for (int j = 0; j < kNumJoints; ++j) {
      step_ratio_max = std::max(step_ratio_max, std::fabs(q(j) - before(j)) / (model.velocity_limit_radps(j) * period));
    }
    if (sp.moving) {
      last_command_s = t - period;
      last_command_q = q;
      motion_after_last_command_max_rad = 0.0;
      speed_at_last_command_radps = qd.cwiseAbs().maxCoeff();
      servo_error_max_rad = std::max(servo_error_max_rad, (q - sp.q_to).cwiseAbs().maxCoeff());
      ArmData dm, ds;
      forward_kinematics(model, dm, q);
      forward_kinematics(model, ds, sp.q_to);
      tool_error_max_m = std::max(tool_error_max_m, (dm.tool.p - ds.tool.p).norm());
    }
    if (last_command_s >= 0.0) {
      motion_after_last_command_max_rad =
          std::max(motion_after_last_command_max_rad, (q - last_command_q).cwiseAbs().maxCoeff());
    }
    if (hold_entered_s < 0.0 && last_command_s >= 0.0 && d.state() == proto::DriveState::kHold) {
      hold_entered_s = t - period;  // the drive held from the start of this period
      hold_q = before;
    }
    if (hold_entered_s >= 0.0)
      motion_after_hold_max_rad = std::max(motion_after_hold_max_rad, (q - hold_q).cwiseAbs().maxCoeff());
    motion.add(t, q, (q - before) / period, goal);
    ArmData dq;
    forward_kinematics(model, dq, q);
    tool_excursion_m = std::max(tool_excursion_m, (dq.tool.p - tool_start).norm());
  }
};

struct Args {
  std::string scenario, iface = "vcan0", mode = "lockstep", summary, csv;
  double duration = -1.0, timeout = 0.2, grace = 2.0, physics_dt = 0.001, start_timeout = 60.0, rate = 0.0;
};

/// -1 when main should go on, otherwise its exit code.
int parse_args(int argc, char** argv, Args& a) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  a.scenario = argv[1];
  cli::Options options(argc, argv, 2, kProgram, kUsage);
  options.text("--iface", a.iface).text("--mode", a.mode).number("--duration", a.duration);
  options.number("--timeout", a.timeout).number("--sync-grace", a.grace).number("--physics-dt", a.physics_dt);
  options.number("--start-timeout", a.start_timeout).number("--rate", a.rate).text("--summary", a.summary);
  options.text("--csv", a.csv);
  if (const int rc = options.parse(); rc >= 0) return rc;
  if ((a.mode != "lockstep" && a.mode != "realtime") || !(a.timeout > 0.0) || !(a.grace > 0.0) ||
      !(a.physics_dt > 0.0)) {
    return cli::usage_error(kProgram, kUsage,
                            "--mode must be lockstep or realtime, --timeout, --sync-grace and --physics-dt positive");
  }
  return -1;
}

/// The world of one run and its drives on the bus: the loop of passes (read the bus; at a SYNC,
/// or when the controller is gone, one period of physics), the per-period record, the summary.
class Sim {
 public:
  Sim(const Args& args, const sim::Scenario& sc, std::unique_ptr<sim::OdeWorld> world, std::vector<ArmModel> models,
      hal::Buses buses, std::vector<std::size_t> bus_of_arm)
      : args_(args),
        sc_(sc),
        world_(std::move(world)),
        models_(std::move(models)),
        buses_(std::move(buses)),
        bus_of_arm_(std::move(bus_of_arm)),
        synced_(buses_.size(), false),
        absent_(buses_.size(), false),
        lockstep_(args.mode == "lockstep"),
        period_(sc.parameters.period_s),
        period_ns_(hal::ns_of(period_)),
        arms_(world_->num_arms()),
        drives_(static_cast<std::size_t>(arms_)),
        records_(static_cast<std::size_t>(arms_)),
        before_(static_cast<std::size_t>(arms_)),
        q_now_(static_cast<std::size_t>(arms_)),
        obstacles_now_(sc.obstacles.size()),
        exact_(sim::controller_setup(sc)) {}

  /// Boots the drives at the world's start; false (said on stderr) when the CSV cannot be written.
  bool start();
  /// Runs to the end; false (said on stderr) when no SYNC came within the start timeout.
  bool run();
  /// The drives' clock: whole periods in integer nanoseconds, so that their watchdog and heartbeat
  /// compare without an epsilon (t_, summed in double, drifts by rounding).
  [[nodiscard]] std::uint64_t now_ns() const { return periods_ * period_ns_; }
  [[nodiscard]] json summary() const;
  ~Sim() {
    if (csv_) std::fclose(csv_);
  }
  Sim(const Sim&) = delete;
  Sim& operator=(const Sim&) = delete;

 private:
  [[nodiscard]] bool at_goal(int a, const JointVector& q) const {
    const sim::ArmTask& task = sim::arm_task(sc_, a);
    return !task.waypoints.empty() && sim::goal_error(task, models_[static_cast<std::size_t>(a)], q).reached();
  }
  void flush();
  void report_all();
  /// Reads what the bus holds (in lockstep up to the SYNC); whether a SYNC or an NMT came.
  void receive(bool& sync, bool& nmt);
  /// One period of physics from t, the drives' states at its end, the record.
  void advance();
  void record_csv(const sim::ClearanceReport& clearance);

  const Args& args_;
  const sim::Scenario& sc_;
  std::unique_ptr<sim::OdeWorld> world_;
  std::vector<ArmModel> models_;
  hal::Buses buses_;                     ///< one per robot, or one for all
  std::vector<std::size_t> bus_of_arm_;  ///< each arm's drive is on this bus
  std::vector<bool> synced_;             ///< lockstep: the bus's SYNC of this period has come
  std::vector<bool> absent_;             ///< lockstep: the bus's controller is gone (no SYNC for kBusGrace_s)
  double first_sync_wall_ = 0.0;         ///< lockstep: when the period's first bus had its SYNC
  std::uint64_t absent_bus_periods_ = 0;
  static constexpr double kBusGrace_s = 3.0;
  const bool lockstep_;
  const double period_;
  const std::uint64_t period_ns_;  // the drives' clock: periods_ x period_ns_, exact (t_ is the physics')
  const int arms_;
  std::vector<drive::DriveNode> drives_;
  std::vector<ArmRecord> records_;
  // The period's buffers, sized once: the loop itself allocates nothing (ODE's stepping and FCL's
  // distance queries allocate inside their libraries).
  std::vector<JointVector> before_, q_now_;
  std::vector<control::Obstacle> obstacles_now_;
  const sim::ExactClearance exact_;
  std::FILE* csv_ = nullptr;
  double t_ = 0.0;
  // 64-bit, as the controller's cycle counter: the drives' clock counts in periods_.
  std::uint64_t periods_ = 0, sync_periods_ = 0, free_run_periods_ = 0, exact_contact_periods_ = 0;
  sim::ClearanceReport exact_nearest_;  ///< the period of the smallest clearance: its pair, and when
  std::array<double, 3> exact_min_by_pair_m_{1e9, 1e9, 1e9};
  double exact_nearest_t_s_ = 0.0;
  bool stopped_ = false;
  std::uint64_t send_failures_ = 0, frames_in_ = 0, error_frames_ = 0;
};

void Sim::flush() {
  for (std::size_t a = 0; a < drives_.size(); ++a) {
    hal::CanFrame f;
    while (drives_[a].pop(f)) send_failures_ += buses_[bus_of_arm_[a]]->send(f) != hal::BusStatus::kOk;
  }
}

void Sim::report_all() {
  for (int a = 0; a < arms_; ++a)
    drives_[static_cast<std::size_t>(a)].report(world_->q(a), world_->qd(a), world_->effort(a), now_ns());
}

bool Sim::start() {
  for (int a = 0; a < arms_; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    ArmRecord& r = records_[ua];
    r.motion = record::MotionMeter(period_);
    ArmData d0;
    forward_kinematics(models_[ua], d0, world_->q(a));
    r.tool_start = d0.tool.p;
    r.motion.add(0.0, world_->q(a), JointVector::Zero(), at_goal(a, world_->q(a)));
    drive::DriveConfig cfg;
    cfg.node = proto::node_of_arm(a);
    cfg.period_ns = period_ns_;
    cfg.command_timeout_ns = hal::ns_of(args_.timeout);
    drives_[ua].configure(cfg, models_[ua]);
    drives_[ua].boot(world_->q(a), std::uint64_t{0});
  }
  if (!args_.csv.empty()) {
    csv_ = std::fopen(args_.csv.c_str(), "w");
    if (!csv_) {
      std::fprintf(stderr, "cfk-sim: error: cannot write %s\n", args_.csv.c_str());
      return false;
    }
    std::fprintf(csv_, "t");
    for (int a = 0; a < arms_; ++a) {
      for (int j = 0; j < kNumJoints; ++j) std::fprintf(csv_, ",a%d_q%d", a, j);
      for (int j = 0; j < kNumJoints; ++j) std::fprintf(csv_, ",a%d_sp%d", a, j);
      std::fprintf(csv_, ",a%d_drive,a%d_tool_x,a%d_tool_y,a%d_tool_z,a%d_tool_axis_x,a%d_tool_axis_y,a%d_tool_axis_z",
                   a, a, a, a, a, a, a);
    }
    std::fprintf(
        csv_, ",contact_steps,min_clearance,min_clearance_arm_arm,min_clearance_arm_obstacle,min_clearance_arm_body\n");
  }
  flush();  // boot-up heartbeats
  return true;
}

void Sim::receive(bool& sync, bool& nmt) {
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    hal::CanFrame f;
    hal::BusStatus s;
    bool bus_sync = false;
    // In lockstep a bus whose SYNC has come is not read until the period has run: its frames
    // after the SYNC belong to the next. At most 512 frames per pass: a flood cannot hold the
    // loop (the next pass reads on).
    for (int batch = 0;
         batch < 512 && !(lockstep_ && synced_[b]) && (s = buses_[b]->receive(f)) != hal::BusStatus::kEmpty; ++batch) {
      if (s == hal::BusStatus::kErrorFrame) {
        ++error_frames_;
        continue;
      }
      if (s != hal::BusStatus::kOk) break;
      ++frames_in_;
      for (std::size_t a = 0; a < drives_.size(); ++a) {
        if (bus_of_arm_[a] != b) continue;
        const drive::FrameUse use = drives_[a].on_frame(f, now_ns());
        if (use == drive::FrameUse::kAccepted && hal::standard_id(f) == proto::kSyncId) bus_sync = true;
        if (use == drive::FrameUse::kAccepted && hal::standard_id(f) == proto::kNmtId) nmt = true;
      }
      if (bus_sync && lockstep_) {
        if (std::none_of(synced_.begin(), synced_.end(), [](bool x) { return x; })) first_sync_wall_ = wall_s();
        synced_[b] = true;
        absent_[b] = false;  // back (or never gone)
      }
      if (bus_sync && !lockstep_) sync = true;
    }
  }
  if (!lockstep_) return;
  // Every bus present has had its SYNC; one still missing after kBusGrace_s is counted absent.
  bool any = false, all = true;
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    any = any || synced_[b];
    all = all && (synced_[b] || absent_[b]);
  }
  if (any && !all && wall_s() - first_sync_wall_ >= kBusGrace_s) {
    for (std::size_t b = 0; b < buses_.size(); ++b) absent_[b] = !synced_[b];
    all = true;
  }
  if (any && all) {
    sync = true;
    std::fill(synced_.begin(), synced_.end(), false);
  }
}

void Sim::advance() {
  std::vector<JointVector>& before = before_;
  // The drives of an absent bus heard no SYNC: their clocks run on by themselves (watchdog, heartbeat).
  bool absent_bus = false;
  for (std::size_t a = 0; a < drives_.size(); ++a) {
    if (!absent_[bus_of_arm_[a]]) continue;
    drives_[a].idle(now_ns());
    absent_bus = true;
  }
  absent_bus_periods_ += absent_bus;
  for (int a = 0; a < arms_; ++a) {
    before[static_cast<std::size_t>(a)] = world_->q(a);
    world_->set_setpoint(a, drives_[static_cast<std::size_t>(a)].setpoint());
  }
  world_->advance(t_, period_);
  t_ += period_;
  ++periods_;
  // A 100 Hz state carries the period's mean velocity (what a drive's filtered estimate gives;
  // ODE's instantaneous hinge rate spikes when a joint meets its stop) and the motor's torque,
  // which cannot exceed its effort limit (the stop's reaction is not the motor's).
  for (int a = 0; a < arms_; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const JointVector effort =
        world_->effort(a).cwiseMax(-models_[ua].effort_limit_nm).cwiseMin(models_[ua].effort_limit_nm);
    drives_[ua].report(world_->q(a), (world_->q(a) - before[ua]) / period_, effort, now_ns());
  }
  for (int a = 0; a < arms_; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    records_[ua].add_period(models_[ua], drives_[ua], t_, period_, before[ua], world_->q(a), world_->qd(a),
                            at_goal(a, world_->q(a)));
  }
  flush();
  // The exact clearance (FCL, URDF geometry) at the measured joints and the obstacles' true
  // positions: what ODE's contacts cannot say (how near the run came), per period.
  for (int a = 0; a < arms_; ++a) q_now_[static_cast<std::size_t>(a)] = world_->q(a);
  for (std::size_t o = 0; o < sc_.obstacles.size(); ++o) {
    const sim::ObstacleSpec& spec = sc_.obstacles[o];
    obstacles_now_[o] = control::Obstacle{spec.trajectory.position(t_), spec.radius_m, Eigen::Vector3d::Zero()};
  }
  const sim::ClearanceReport clearance = exact_.measure(models_, q_now_, obstacles_now_);
  for (std::size_t k = 0; k < exact_min_by_pair_m_.size(); ++k) {
    exact_min_by_pair_m_[k] = std::min(exact_min_by_pair_m_[k], clearance.min_by_pair_m[k]);
  }
  if (clearance.min_distance_m < exact_nearest_.min_distance_m) {
    exact_nearest_ = clearance;
    exact_nearest_t_s_ = t_;
  }
  exact_contact_periods_ += clearance.contacts > 0;
  record_csv(clearance);
  stopped_ = std::all_of(drives_.begin(), drives_.end(),
                         [](const drive::DriveNode& d) { return d.nmt() == proto::NmtState::kStopped; });
}

void Sim::record_csv(const sim::ClearanceReport& clearance) {
  if (!csv_) return;
  std::fprintf(csv_, "%.4f", t_);
  for (int a = 0; a < arms_; ++a) {
    const JointVector q = world_->q(a);
    for (int j = 0; j < kNumJoints; ++j) std::fprintf(csv_, ",%.6f", q(j));
    for (int j = 0; j < kNumJoints; ++j)
      std::fprintf(csv_, ",%.6f", drives_[static_cast<std::size_t>(a)].setpoint().q_to(j));
    std::fprintf(csv_, ",%s", drive_name(drives_[static_cast<std::size_t>(a)].state()));
    // The tool at the measured joints (world frame): its point and its axis (the tool frame's z).
    ArmData d;
    forward_kinematics(models_[static_cast<std::size_t>(a)], d, q);
    std::fprintf(csv_, ",%.6f,%.6f,%.6f,%.6f,%.6f,%.6f", d.tool.p.x(), d.tool.p.y(), d.tool.p.z(), d.tool.R(0, 2),
                 d.tool.R(1, 2), d.tool.R(2, 2));
  }
  const auto& k = clearance.min_by_pair_m;
  std::fprintf(csv_, ",%d,%.5f,%.5f,%.5f,%.5f\n", world_->contacts().contact_steps, clearance.min_distance_m, k[0],
               k[1], k[2]);
}

bool Sim::run() {
  double duration = args_.duration;
  if (duration <= 0.0) duration = sc_.duration_s + 1.0;
  const double started_wall = wall_s();
  double last_progress_wall = started_wall, next_tick_wall = started_wall + period_;
  while (t_ < duration - 1e-9 && !stopped_) {
    // Before the first SYNC nothing runs: wait for frames (at most 0.1 s, to check the time-out).
    double deadline = sync_periods_ == 0 ? wall_s() + 0.1
                      : lockstep_        ? last_progress_wall + args_.grace
                                         : next_tick_wall;
    // Lockstep, some buses' SYNC in: wake for the others' grace too; the buses already in are not
    // read (their frames are the next period's), so not waited on.
    if (lockstep_ && std::any_of(synced_.begin(), synced_.end(), [](bool x) { return x; }))
      deadline = std::min(deadline, first_sync_wall_ + kBusGrace_s);
    const double wait = deadline - wall_s();
    if (wait > 0.0) hal::wait_any(buses_, static_cast<std::int64_t>(wait * 1e9), lockstep_ ? &synced_ : nullptr);
    bool sync = false, nmt = false;
    receive(sync, nmt);
    if (nmt) report_all();  // a state frame on every NMT change, so the controller sees the drives at once
    const double now = wall_s();
    if (sync_periods_ == 0 && !sync && now - started_wall > args_.start_timeout) {
      std::fprintf(stderr, "cfk-sim: error: no SYNC within %.0f s of starting (is cfk-controller running on %s?)\n",
                   args_.start_timeout, args_.iface.c_str());
      return false;
    }
    // Lockstep time starts with the first SYNC; only then do the drives' clocks run on alone.
    const bool free_run =
        sync_periods_ > 0 && !sync && (lockstep_ ? now >= last_progress_wall + args_.grace : now >= next_tick_wall);
    if (!sync && !free_run) {
      flush();
      continue;
    }
    if (lockstep_ && !sync) {
      for (auto& d : drives_) d.idle(now_ns());
      ++free_run_periods_;
      last_progress_wall = now - args_.grace + period_;  // from now on one period per period of wall time
    } else if (lockstep_) {
      last_progress_wall = now;
    }
    if (!lockstep_) {
      if (sync_periods_ == 0) next_tick_wall = now;  // the first SYNC starts the world's clock
      if (!sync)
        for (auto& d : drives_) d.idle(now_ns());
      next_tick_wall += period_;
    }
    sync_periods_ += sync;
    advance();
  }
  flush();
  return true;
}

json Sim::summary() const {
  const sim::ContactReport& contacts = world_->contacts();
  json out;
  out["scenario"] = sc_.name;
  out["mode"] = args_.mode;
  out["sim_time_s"] = t_;
  out["periods"] = periods_;
  out["sync_periods"] = sync_periods_;
  out["free_run_periods"] = free_run_periods_;
  out["absent_bus_periods"] = absent_bus_periods_;  // periods run without a bus whose controller was gone
  out["stopped_by_nmt"] = stopped_;
  out["frames_in"] = frames_in_;
  out["error_frames"] = error_frames_;
  out["send_failures"] = send_failures_;
  std::uint64_t rx_overflow = 0;
  for (const auto& b : buses_) rx_overflow += b->counters().rx_overflow;
  out["rx_overflow"] = rx_overflow;
  out["buses"] = buses_.size();
  // ODE's contact kinds and the exact clearance's pairs, in one order (sim::ContactKind, sim::ClearancePair).
  static const char* kinds[] = {"arm_arm", "arm_obstacle", "arm_body"};
  out["contacts"] = {{"contact_steps", contacts.contact_steps},
                     {kinds[0], contacts.pairs_by_kind[0]},
                     {kinds[1], contacts.pairs_by_kind[1]},
                     {kinds[2], contacts.pairs_by_kind[2]},
                     {"max_depth_m", contacts.max_depth_m}};
  json events = json::array();
  for (const auto& e : contacts.first) {
    events.push_back({{"t", e.t_s},
                      {"kind", kinds[static_cast<int>(e.kind)]},
                      {"arm", e.arm},
                      {"body", e.body},
                      {"other", e.other},
                      {"other_body", e.other_body},
                      {"depth_m", e.depth_m}});
  }
  out["contacts"]["first"] = events;
  const sim::ClearanceReport& n = exact_nearest_;
  out["exact_clearance"] = {{"min_m", n.min_distance_m},
                            {"contact_periods", exact_contact_periods_},
                            {"nearest",
                             {{"t", exact_nearest_t_s_},
                              {"kind", kinds[static_cast<int>(n.nearest)]},
                              {"arm", n.arm},
                              {"body", n.body},
                              {"other", n.other},
                              {"other_body", n.other_body}}},
                            {"min_by_pair_m",
                             {{kinds[0], exact_min_by_pair_m_[0]},
                              {kinds[1], exact_min_by_pair_m_[1]},
                              {kinds[2], exact_min_by_pair_m_[2]}}}};
  bool goals = true;
  json arms_json = json::array();
  std::vector<record::MotionSummary> tasked_motion, all_motion;
  for (int a = 0; a < arms_; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const drive::DriveCounters& c = drives_[ua].counters();
    const ArmRecord& r = records_[ua];
    const sim::ArmTask& task = sim::arm_task(sc_, a);
    const sim::GoalError g = sim::goal_error(task, models_[ua], world_->q(a));
    const bool tasked = !task.waypoints.empty();
    goals = goals && (!tasked || g.reached());
    const record::MotionSummary m = r.motion.summary();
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
    forward_kinematics(models_[ua], d_end, world_->q(a));
    arms_json.push_back({{"node", proto::node_of_arm(a)},
                         {"contact_pairs", contact_pairs},
                         {"tool_excursion_m", r.tool_excursion_m},
                         {"tool_offset_end_m", (d_end.tool.p - r.tool_start).norm()},
                         {"drive", drive_name(drives_[ua].state())},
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
                         {"final_speed_radps", world_->qd(a).cwiseAbs().maxCoeff()},
                         {"one_period_travel_max_rad", (models_[ua].velocity_limit_radps * period_).maxCoeff()},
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
                         {"command_rejected", record::status_counts(c.command_rejected)},
                         {"command_refused", refused},
                         {"nmt_rejected", record::status_counts(c.nmt_rejected)},
                         {"sync_rejected", record::status_counts(c.sync_rejected)},
                         {"motion", m.json()}});
  }
  out["arms"] = arms_json;
  out["goal_reached"] = goals;
  // Motion quality of the measured joints, of the arms with a task (every arm when none has one).
  out["motion"] = record::MotionMeter::combine(tasked_motion.empty() ? all_motion : tasked_motion).json();
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (const int rc = parse_args(argc, argv, args); rc >= 0) return rc;
  sim::Scenario sc;
  std::unique_ptr<sim::OdeWorld> world;
  std::vector<ArmModel> models;
  try {
    sc = sim::load_scenario(args.scenario);
    if (args.rate > 0.0) sc.parameters.period_s = 1.0 / args.rate;  // as cfk-controller --rate
    world = std::make_unique<sim::OdeWorld>(sc, args.physics_dt);
    for (int a = 0; a < world->num_arms(); ++a) models.push_back(sim::world_arm_model(sc, a));
  } catch (const sim::ScenarioError& e) {
    std::fprintf(stderr, "cfk-sim: error: %s\n", e.what());
    return cli::kExitInputError;
  }
  const std::vector<std::string> ifaces = hal::interface_list(args.iface);
  if (ifaces.size() != 1 && ifaces.size() != sc.robots.size()) {
    std::fprintf(stderr, "cfk-sim: error: --iface %s: one bus, or one per robot (%zu)\n", args.iface.c_str(),
                 sc.robots.size());
    return cli::kExitInputError;
  }
  const CellLayout layout = sim::cell_layout(sc);
  std::vector<std::size_t> bus_of_arm(static_cast<std::size_t>(world->num_arms()), 0);
  hal::Buses buses;
  for (std::size_t b = 0; b < ifaces.size(); ++b) {
    // Each bus: NMT, SYNC and the commands of its robots' arms.
    std::vector<hal::IdFilter> filters{{proto::kNmtId, hal::kStandardIdMask}, {proto::kSyncId, hal::kStandardIdMask}};
    for (int a = 0; a < world->num_arms(); ++a) {
      if (ifaces.size() > 1 && static_cast<std::size_t>(layout.robot_of[static_cast<std::size_t>(a)]) != b) continue;
      bus_of_arm[static_cast<std::size_t>(a)] = b;
      filters.push_back(
          {proto::kCommandBase + static_cast<std::uint32_t>(proto::node_of_arm(a)), hal::kStandardIdMask});
    }
    std::string error;
    hal::Buses one;
    if (!hal::open_buses({ifaces[b]}, filters, one, error)) {
      std::fprintf(stderr, "cfk-sim: error: %s\n", error.c_str());
      return cli::kExitInputError;
    }
    buses.push_back(std::move(one.front()));
  }
  Sim s(args, sc, std::move(world), std::move(models), std::move(buses), std::move(bus_of_arm));
  if (!s.start() || !s.run()) return cli::kExitInputError;
  record::write_summary(s.summary(), args.summary);
  return cli::kExitOk;
}
