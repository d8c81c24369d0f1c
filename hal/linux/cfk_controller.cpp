// cfk-controller: the Linux controller. Reads its configuration (the cell's robots, the planner,
// the timings: hal/linux/config/controller_config.hpp), runs cfk::control::Controller at the
// configured rate, takes each arm's target (0x300 + n) and the tracker's obstacle list (0x2C0)
// from the bus, commands the arms over SocketCAN (firmware/DESIGN.md §4), reads their states and reports each
// arm's status (0x380 + n, 10 Hz); writes a JSON summary of the run (cycle times, period jitter,
// overruns, frames sent and rejected by reason, what the target and tracker links saw).
//
//   cfk-controller CONFIG [--iface vcan0] [--mode lockstep|realtime] [--rate HZ] [--duration S]
//                  [--planner cfk|paper|none] [--summary FILE] [--csv FILE] [--geometry FILE]
//                  [--start-timeout S] [--die-at-cycle N] [--robot K] [--first-cycle N] [--progress N]
//
// It knows no scenario: a scenario file given as CONFIG is refused (cfk-config SCENARIO writes the
// config of a scenario's cell). Without --duration it runs until SIGINT or SIGTERM, for months if
// left on: its memory is fixed after the first cycles (the timing figures are histograms, the loop
// allocates nothing: the summary counts the allocations after kWarmupCycles), its cycle counter is
// 64-bit, and every counter of the protocol wraps as firmware/DESIGN.md §4 says.
// --first-cycle N: the cell's clock starts at cycle N instead of 0 (the SYNC counter, the command
//   sequences and TIME's cycle follow it), so a test meets the counters' wraps without waiting
//   for them; the sources take the same N as --epoch-cycle.
// --progress N: every N cycles a line on stderr: the cycle, the resident memory (KiB), the loop's
//   allocations so far, the cycle time's p99 (a log a long run can be watched by; tools/bench soak
//   reads it).
// --csv and --geometry write what tools/plot reads (the same files as cfk-run's; the clearance
// column stays empty: the exact clearance is the simulator's to know; the obstacles are those the
// controller used: the tracker's, extrapolated or inflated).
//
// lockstep (node::LockstepSchedule, the same schedule the in-memory cell drives): after each SYNC,
//   wait for every arm's next state (the simulator runs one period per SYNC) and for the next
//   element of every live target stream (the task source sends one per SYNC; a source silent for
//   1 s of wall time after the SYNC — 5 s from the cycle's start on a controller that does not
//   produce SYNC — is no longer waited for until it sends again), so a run is as fast as the
//   machine allows and each cycle plans with the targets meant for it. The tracker's lists are not
//   waited for (it has its own rate): each is used from the cycle it arrives in, placed in time by
//   its stamp.
// --robot K (a cell of several controllers on one bus, firmware/DESIGN.md §4): plan and command robot K of the
//   config only, broadcast its spheres every cycle (0x280+K) and take the other robots' from
//   their broadcasts (node::ControllerNode). The controller of robot 0 produces SYNC and TIME; in
//   lockstep it sends SYNC only once every live peer's broadcast of the cycle is on the bus (a peer
//   that has not broadcast for 3 s of wall time — --start-timeout in the first cycle — is no
//   longer waited for, until it is heard again; 3 s rides out a stalled guest under User-Mode
//   Linux), so every controller's commands precede the SYNC.
// --die-at-cycle N (fault injection for the HIL tests): SIGKILL itself right after commanding
//   cycle --first-cycle + N, mid-motion, with no NMT stop and no summary; the drives must hold on their own.
// realtime: wake at absolute deadlines (clock_nanosleep, CLOCK_MONOTONIC), use the states that
//   arrived, command, SYNC; overruns and period jitter are recorded.
// A cell over DDS (the config's "cell": {"transport": "dds"}; README, "A cell over DDS"): --iface
//   is this robot's own bus, --robot K is required, the sphere broadcasts go over DDS
//   (dds::SphereExchange behind dds::CellBus: the node sees one bus), and every controller
//   produces its own bus's SYNC and TIME — in lockstep once every live peer's broadcast of the
//   cycle has come over DDS, as the SYNC producer of one bus waits for them on it.

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "control/controller.hpp"
#include "control/input_checks.hpp"
#include "hal/time.hpp"
#include "kinematics/kinematics.hpp"
#include "linux/cli.hpp"
#include "linux/clock.hpp"
#include "linux/config/controller_config.hpp"
#include "linux/dds/cell_bus.hpp"
#include "linux/dds/plant_port.hpp"
#include "linux/dds/sphere_exchange.hpp"
#include "linux/record/allocation_count.hpp"
#include "linux/record/cycle_log.hpp"
#include "linux/record/histogram.hpp"
#include "linux/record/json_summary.hpp"
#include "linux/record/memory.hpp"
#include "linux/record/motion.hpp"
#include "linux/socketcan.hpp"
#include "node/controller_node.hpp"
#include "node/lockstep.hpp"

namespace {

using namespace cfk;
using nlohmann::json;

constexpr const char* kProgram = "cfk-controller";
constexpr const char* kUsage =
    "usage: cfk-controller CONFIG [--iface vcan0] [--mode lockstep|realtime] [--rate HZ] [--duration S]\n"
    "                    [--planner cfk|paper|none] [--summary FILE] [--csv FILE] [--geometry FILE]\n"
    "                    [--start-timeout S] [--die-at-cycle N] [--robot K] [--first-cycle N] [--progress N]\n"
    "                    [--help] [--version]\n";

/// Start-up: how often NMT start is repeated until every drive reports ready.
constexpr std::uint64_t kNmtRepeatNs = 200'000'000ULL;
/// At most this many frames per drain, so a flood on our identifiers cannot hold the loop (the
/// lockstep wait drains again; realtime reads the rest next cycle).
constexpr int kDrainBatch = 512;
/// The cycles after which the loop's allocations are counted (the C library's first writes to
/// the logs and the first frames allocate; nothing after them may).
constexpr std::uint64_t kWarmupCycles = 10;

/// Locks every page the process has and will have (mlockall), as a real-time task must: no page
/// fault in the loop, and its resident memory is what it maps from the start (a path first run
/// months in does not page its code in then). Only with the privilege to lock without a bound (root,
/// or RLIMIT_MEMLOCK unlimited): under a finite limit MCL_FUTURE would make a later allocation fail
/// once the limit is reached, so it says so and runs on unlocked; under ASan, whose shadow memory is
/// terabytes of reserve, it is not tried.
bool lock_memory() {
#if defined(__SANITIZE_ADDRESS__)
  return false;
#else
  rlimit limit{};
  if (geteuid() != 0 && (getrlimit(RLIMIT_MEMLOCK, &limit) != 0 || limit.rlim_cur != RLIM_INFINITY)) {
    std::fprintf(
        stderr,
        "cfk-controller: warning: not locking its memory (RLIMIT_MEMLOCK is not unlimited and it is not root): "
        "page faults may delay cycles\n");
    return false;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return true;
  std::fprintf(stderr, "cfk-controller: warning: cannot lock its memory (mlockall: %s): page faults may delay cycles\n",
               std::strerror(errno));
  return false;
#endif
}

/// A cell over DDS: until every peer's writer and reader have matched ours (discovery; a
/// best-effort set sent before it is lost, and a lockstep producer would wait in vain for it), at
/// most the start timeout — a peer that is not there by then is judged as any absent peer is.
void wait_for_dds_peers(const dds::SphereExchange& exchange, double timeout_s) {
  const hal::MonotonicClock clock;
  const std::uint64_t until = clock.now_ns() + hal::ns_of(timeout_s);
  while (!exchange.peers_matched()) {
    if (clock.now_ns() > until) {
      std::fprintf(stderr, "cfk-controller: warning: not every peer found on DDS within %.1f s; going on without\n",
                   timeout_s);
      return;
    }
    const timespec pause{0, 10'000'000};
    nanosleep(&pause, nullptr);
  }
}

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Args {
  std::string config, iface = "vcan0", mode = "lockstep", planner, summary, csv, geometry;
  double rate = 0.0, duration = -1.0, start_timeout = 10.0;
  long die_at_cycle = -1, robot = -1, first_cycle = 0, progress = 0;
};

/// -1 when main should go on, otherwise its exit code.
int parse_args(int argc, char** argv, Args& a) {
  if (const int rc = cli::standard_options(argc, argv, kProgram, kUsage, 1); rc >= 0) return rc;
  a.config = argv[1];
  cli::Options options(argc, argv, 2, kProgram, kUsage);
  options.text("--iface", a.iface).text("--mode", a.mode).number("--rate", a.rate).number("--duration", a.duration);
  options.text("--planner", a.planner).text("--summary", a.summary).text("--csv", a.csv);
  options.text("--geometry", a.geometry).number("--start-timeout", a.start_timeout);
  options.integer("--die-at-cycle", a.die_at_cycle).integer("--robot", a.robot);
  options.integer("--first-cycle", a.first_cycle).integer("--progress", a.progress);
  if (const int rc = options.parse(); rc >= 0) return rc;
  if (a.first_cycle < 0) return cli::usage_error(kProgram, kUsage, "--first-cycle must be 0 or more");
  if (a.progress < 0) return cli::usage_error(kProgram, kUsage, "--progress must be 0 (none) or more");
  if (!(a.start_timeout > 0.0 && a.start_timeout <= 3600.0))
    return cli::usage_error(kProgram, kUsage, "--start-timeout must be more than 0 s and at most 3600 s");
  if (a.mode != "lockstep" && a.mode != "realtime")
    return cli::usage_error(kProgram, kUsage, "--mode must be lockstep or realtime");
  return -1;
}

/// The config with the command line's planner and rate; false (said on stderr) when it cannot be
/// read or the options do not fit it.
bool load(Args& a, config::ControllerConfig& c) {
  try {
    c = config::load_controller_config(a.config);
  } catch (const config::FieldError& e) {
    std::fprintf(stderr, "cfk-controller: error: %s\n", e.what());
    return false;
  }
  if (!a.planner.empty()) {
    c.planner_name = a.planner;
    if (!config::apply_planner(a.planner, c.parameters)) {
      std::fprintf(stderr, "cfk-controller: error: --planner must be cfk, paper or none\n");
      return false;
    }
  }
  if (a.rate > 0.0) {
    c.parameters.period_s = 1.0 / a.rate;
    try {  // the config's timings must still hold at this rate (the reader's checks, once more)
      (void)config::parse_controller_config(config::config_json(c).dump(), a.config + " at --rate");
    } catch (const config::FieldError& e) {
      std::fprintf(stderr, "cfk-controller: error: %s\n", e.what());
      return false;
    }
  }
  if (a.robot < -1 || a.robot >= static_cast<long>(c.robots.size())) {
    std::fprintf(stderr, "cfk-controller: error: --robot %ld: the config has robots 0..%zu\n", a.robot,
                 c.robots.size() - 1);
    return false;
  }
  return true;
}

/// The identifiers this node reads: its drives' states, EMCY and heartbeats, its arms' targets, the
/// tracker's list, the SYNC when another controller produces it (lockstep: this cycle's SYNC, then
/// the states), the peers' broadcasts when they share the bus (over DDS they come from there only:
/// a frame on the bus does not speak for a peer).
std::vector<hal::IdFilter> bus_filters(const node::ControllerNode& cn, bool sync_producer, bool peers_on_bus) {
  std::vector<hal::IdFilter> filters;
  for (int a = 0; a < cn.num_arms(); ++a) {
    if (!cn.commands_arm(a)) continue;
    const auto n = static_cast<std::uint32_t>(proto::node_of_arm(a));
    filters.push_back({proto::kStateBase + n, hal::kStandardIdMask});
    filters.push_back({proto::kEmcyBase + n, hal::kStandardIdMask});
    filters.push_back({proto::kHeartbeatBase + n, hal::kStandardIdMask});
    filters.push_back({proto::kTargetBase + n, hal::kStandardIdMask});
  }
  filters.push_back({proto::kObstacleId, hal::kStandardIdMask});
  if (!sync_producer) filters.push_back({proto::kSyncId, hal::kStandardIdMask});
  for (int i = 0; i < cn.num_peers() && peers_on_bus; ++i) {
    filters.push_back({proto::kSphereBase + static_cast<std::uint32_t>(cn.peer(i).robot()), hal::kStandardIdMask});
  }
  return filters;
}

/// One run of the node on the bus: start-up, the cycles at the configured rate, the summary.
/// Lockstep runs on the cycle's clock (k periods), realtime on the kernel's receive stamps.
class Run {
 public:
  Run(const Args& args, const config::ControllerConfig& cfg, node::ControllerNode& cn, dds::CellBus& bus)
      : args_(args),
        cfg_(cfg),
        cn_(cn),
        bus_(bus),
        lockstep_(args.mode == "lockstep"),
        sync_producer_(args.robot <= 0 || cfg.cell.dds),
        dt_(cfg.parameters.period_s),
        period_ns_(hal::ns_of(dt_)),
        arms_(cn.num_arms()),
        first_cycle_(static_cast<std::uint64_t>(args.first_cycle)),
        k_(first_cycle_),
        motion_(static_cast<std::size_t>(arms_), record::MotionMeter(dt_)),
        refused_cycles_(static_cast<std::size_t>(arms_), 0),
        targeted_(static_cast<std::size_t>(arms_), false) {}

  /// NMT start until every drive reports itself ready (the simulator may start later); false
  /// (said on stderr) after the start timeout.
  bool start_drives();
  /// The CSV and geometry files; false (said on stderr) when one cannot be written.
  bool open_logs();
  void cycles();
  [[nodiscard]] json summary() const;
  bool memory_locked = false;  ///< mlockall succeeded (the summary says)
  [[nodiscard]] bool refused_a_target() const {
    return std::any_of(refused_cycles_.begin(), refused_cycles_.end(), [](int n) { return n > 0; });
  }
  ~Run() {
    if (csv_file_) std::fclose(csv_file_);
    if (geometry_file_) std::fclose(geometry_file_);
  }
  Run(const Run&) = delete;
  Run& operator=(const Run&) = delete;

 private:
  void drain();
  /// Realtime: sleep to the period's deadline, note the wake-up's lateness, read what arrived.
  void wait_for_period();
  /// Lockstep: the SYNC once every live peer has broadcast this cycle, then this cycle's states.
  void lockstep_exchange();
  /// Realtime: count an overrun and skip the lost periods, keeping the phase.
  void keep_phase();
  void say_refused_targets(double t);
  void say_progress() const {
    std::fprintf(stderr,
                 "cfk-controller: progress: cycle %llu, %llu cycles run, resident %ld KiB, %lld loop allocations, "
                 "cycle p99 %.0f us\n",
                 static_cast<unsigned long long>(k_), static_cast<unsigned long long>(k_ + 1 - first_cycle_),
                 record::resident_memory().total_kib,
                 counting_ ? static_cast<long long>(record::allocations_counted()) : 0LL, cycle_us_.quantile(0.99));
  }
  [[nodiscard]] bool dies_now() const {
    return args_.die_at_cycle >= 0 && k_ == first_cycle_ + static_cast<std::uint64_t>(args_.die_at_cycle);
  }
  void record(double t);

  const Args& args_;
  const config::ControllerConfig& cfg_;
  node::ControllerNode& cn_;
  dds::CellBus& bus_;
  const hal::MonotonicClock clock_{};
  const hal::ThreadCpuClock cpu_clock_{};
  const bool lockstep_, sync_producer_;
  const double dt_;
  const std::uint64_t period_ns_;
  const int arms_;
  const std::uint64_t first_cycle_;

  std::uint64_t k_;  ///< the cycle (the cell's time k dt; the SYNC counter and command sequence follow it)
  control::Inputs inputs_{};
  control::Outputs outputs_{};
  std::FILE* csv_file_ = nullptr;
  std::FILE* geometry_file_ = nullptr;
  std::unique_ptr<record::CycleCsv> csv_;
  std::unique_ptr<record::GeometryCsv> geometry_;
  // Motion quality of the measured joints (the drives' states) of the arms this node commands.
  std::vector<record::MotionMeter> motion_;
  std::vector<int> refused_cycles_;
  std::vector<bool> targeted_;  ///< the arm has followed a target from the bus
  record::Histogram cycle_us_, cycle_cpu_us_, period_error_us_, wake_latency_us_;
  double last_cycle_us_ = 0.0;
  std::optional<record::CountingScope> counting_;  ///< the loop's allocations, from kWarmupCycles on
  std::uint64_t deadline_ns_ = 0, last_wake_ns_ = 0;
  std::uint64_t error_frames_ = 0, overruns_ = 0, skipped_periods_ = 0;
  node::LockstepSchedule schedule_{};
  static constexpr std::size_t kGiveUpCyclesKept = 16;
  long long loop_allocations_ = -1;  ///< allocations in the loop after kWarmupCycles (-1: it ended before)
  long long library_allocations_ = -1, other_thread_allocations_ = -1;  ///< Cyclone's, in its calls and threads
  std::vector<std::uint64_t> give_up_cycles_;  // the first few cycles that went on without a peer's broadcast
};

void Run::drain() {
  hal::CanFrame f;
  hal::BusStatus s;
  for (int n = 0; n < kDrainBatch && (s = bus_.receive(f)) != hal::BusStatus::kEmpty; ++n) {
    if (s == hal::BusStatus::kErrorFrame) {
      ++error_frames_;
      continue;
    }
    if (s != hal::BusStatus::kOk) break;
    (void)cn_.on_frame(f, lockstep_ ? k_ * period_ns_ : f.timestamp_ns);
  }
}

bool Run::start_drives() {
  const std::uint64_t deadline = clock_.now_ns() + hal::ns_of(args_.start_timeout);
  std::uint64_t next_nmt = 0;
  for (;;) {
    drain();
    if (cn_.drives_ready()) return true;
    if (clock_.now_ns() > deadline || g_stop) {
      std::fprintf(stderr,
                   "cfk-controller: error: the drives did not report ready within %.1f s (is cfk-sim running on %s?)\n",
                   args_.start_timeout, args_.iface.c_str());
      return false;
    }
    if (clock_.now_ns() >= next_nmt) {
      (void)cn_.send_nmt(proto::NmtCommand::kStart, bus_);
      next_nmt = clock_.now_ns() + kNmtRepeatNs;
    }
    bus_.wait(20'000'000);
  }
}

bool Run::open_logs() {
  csv_file_ = args_.csv.empty() ? nullptr : std::fopen(args_.csv.c_str(), "w");
  geometry_file_ = args_.geometry.empty() ? nullptr : std::fopen(args_.geometry.c_str(), "w");
  if ((!args_.csv.empty() && !csv_file_) || (!args_.geometry.empty() && !geometry_file_)) {
    std::fprintf(stderr, "cfk-controller: error: cannot write %s\n",
                 !csv_file_ ? args_.csv.c_str() : args_.geometry.c_str());
    return false;
  }
  csv_ = std::make_unique<record::CycleCsv>(csv_file_, arms_, kMaxObstacles);
  geometry_ = std::make_unique<record::GeometryCsv>(geometry_file_);
  return true;
}

void Run::wait_for_period() {
  hal::sleep_until(deadline_ns_, g_stop);
  const std::uint64_t wake = clock_.now_ns();
  wake_latency_us_.add(1e-3 * static_cast<double>(wake - deadline_ns_));
  if (last_wake_ns_ != 0)
    period_error_us_.add(1e-3 * (static_cast<double>(wake - last_wake_ns_) - static_cast<double>(period_ns_)));
  last_wake_ns_ = wake;
  drain();
}

void Run::lockstep_exchange() {
  schedule_.begin(k_, k_ == first_cycle_, clock_.now_ns());
  for (;;) {
    drain();
    const std::uint64_t given_up = schedule_.counters().peer_waits_given_up;
    const node::LockstepStep step = schedule_.next(cn_, clock_.now_ns());
    if (schedule_.counters().peer_waits_given_up != given_up && give_up_cycles_.size() < kGiveUpCyclesKept)
      give_up_cycles_.push_back(k_);
    if (step == node::LockstepStep::kDone || step == node::LockstepStep::kStatesTimedOut) return;
    if (step == node::LockstepStep::kSendSync) {
      (void)cn_.send_sync(k_, k_ * period_ns_, bus_);
      if (dies_now()) std::raise(SIGKILL);
      schedule_.sync_sent(clock_.now_ns());
      continue;
    }
    if (g_stop) return;
    const std::uint64_t n = clock_.now_ns(), wake = schedule_.wake_ns();
    bus_.wait(static_cast<std::int64_t>(wake > n ? wake - n : 0));
  }
}

void Run::keep_phase() {
  const std::uint64_t done = clock_.now_ns();
  deadline_ns_ += period_ns_;
  if (done <= deadline_ns_) return;
  ++overruns_;
  // The cycle number (scenario time, SYNC counter, sequence) counts the lost periods, so
  // controller and drives agree on the time.
  while (deadline_ns_ < done) {
    deadline_ns_ += period_ns_;
    ++k_;
    ++skipped_periods_;
  }
}

void Run::say_refused_targets(double t) {
  // A refused target is said at once (which arm, when, why); the run goes on, the arm holds.
  for (int a = 0; a < arms_; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    const control::InputFault fault = outputs_.arms[ua].diagnostics.input_fault;
    if (cn_.commands_arm(a) && control::is_target_fault(fault) && refused_cycles_[ua]++ == 0) {
      std::fprintf(
          stderr,
          "cfk-controller: arm %d (node %d): target refused at t = %.2f s: %s; the arm holds and still yields\n", a,
          proto::node_of_arm(a), t, control::to_string(fault));
    }
  }
}

void Run::record(double t) {
  const control::Controller& controller = cn_.controller();
  std::array<JointVector, kMaxArms> measured, measured_qd;
  for (int a = 0; a < arms_; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    measured[ua] = inputs_.arms[ua].q_rad;
    measured_qd[ua] = inputs_.arms[ua].qd_radps;
    if (!cn_.commands_arm(a) || !measured[ua].allFinite() || !measured_qd[ua].allFinite()) continue;
    // "At the goal": within the goal criterion (1 cm, 0.05 rad) of the target it follows now.
    const control::ArmInput& in = inputs_.arms[ua];
    bool at_target = false;
    if (in.has_target) {
      targeted_[ua] = true;
      ArmData d;
      forward_kinematics(controller.arm_model(a), d, measured[ua]);
      at_target = control::at_goal((d.tool.p - in.target.position_m).norm(),
                                   Eigen::Quaterniond(d.tool.R).angularDistance(in.target.orientation));
    }
    motion_[ua].add(t, measured[ua], measured_qd[ua], at_target);
  }
  const record::View<JointVector> q(measured.data(), static_cast<std::size_t>(arms_)),
      qd(measured_qd.data(), static_cast<std::size_t>(arms_));
  csv_->row(t, controller, inputs_, outputs_, q, qd, inputs_.obstacles, std::nan(""), last_cycle_us_);
  const auto geometry_every = static_cast<std::uint64_t>(std::max(1L, std::lround(0.5 / dt_)));
  if (geometry_file_ && (k_ - first_cycle_) % geometry_every == 0)
    geometry_->snapshot(t, controller, q, inputs_.obstacles);
}

void Run::cycles() {
  // Without --duration: until stopped (2^64 cycles are 5.8e9 years at 100 Hz).
  const std::uint64_t last = args_.duration > 0.0
                                 ? first_cycle_ + static_cast<std::uint64_t>(std::llround(args_.duration / dt_))
                                 : std::numeric_limits<std::uint64_t>::max();
  give_up_cycles_.reserve(kGiveUpCyclesKept);
  node::LockstepTiming timing;
  timing.first_peers_ns = hal::ns_of(args_.start_timeout);
  schedule_.configure(timing, sync_producer_);
  deadline_ns_ = clock_.now_ns() + period_ns_;
  for (; k_ < last && !g_stop; ++k_) {
    if (k_ == first_cycle_ + kWarmupCycles) counting_.emplace();
    const double t = static_cast<double>(k_ - first_cycle_) * dt_;
    if (!lockstep_) wait_for_period();
    const std::uint64_t c0 = clock_.now_ns(), cpu0 = cpu_clock_.now_ns();
    cn_.cycle(k_, lockstep_ ? k_ * period_ns_ : c0, inputs_, outputs_, bus_);
    last_cycle_us_ = 1e-3 * static_cast<double>(clock_.now_ns() - c0);
    cycle_us_.add(last_cycle_us_);
    cycle_cpu_us_.add(1e-3 * static_cast<double>(cpu_clock_.now_ns() - cpu0));
    say_refused_targets(t);
    if (lockstep_) {
      lockstep_exchange();
    } else if (sync_producer_) {
      (void)cn_.send_sync(k_, clock_.now_ns(), bus_);
    }
    if (dies_now()) std::raise(SIGKILL);
    record(t);
    if (!lockstep_) keep_phase();
    if (args_.progress > 0 && (k_ + 1 - first_cycle_) % static_cast<std::uint64_t>(args_.progress) == 0) say_progress();
  }
  loop_allocations_ = counting_ ? static_cast<long long>(record::allocations_counted()) : -1;
  library_allocations_ = counting_ ? static_cast<long long>(record::allocations_in_libraries()) : -1;
  other_thread_allocations_ = counting_ ? static_cast<long long>(record::allocations_on_other_threads()) : -1;
  counting_.reset();
  (void)cn_.send_nmt(proto::NmtCommand::kStop, bus_);
}

/// The plant's topics and what went through them (the summary's cell.plant).
json plant_json(const dds::PlantPort& port) {
  const dds::PlantCounters c = port.counters();
  json arms = json::array();
  for (const dds::PlantArm& a : port.arms()) arms.push_back({{"name", a.name}, {"node", a.cell_arm + 1}});
  return {{"targets", port.targets_from_dds() ? "dds" : "can"},
          {"arms", arms},
          {"targets_received", c.targets_received},
          {"targets_refused", c.targets_refused},
          {"queue_full", c.queue_full},
          {"can_targets_ignored", c.can_targets_ignored},
          {"status_published", c.status_published},
          {"joint_states_published", c.joint_states_published},
          {"publish_failures", c.publish_failures}};
}

json Run::summary() const {
  const node::NodeCounters& nc = cn_.counters();
  json out;
  out["config"] = cfg_.name;
  out["planner"] = cfg_.planner_name;
  out["mode"] = args_.mode;
  out["robot"] = args_.robot;
  out["sync_producer"] = sync_producer_;
  out["rate_hz"] = 1.0 / dt_;
  out["first_cycle"] = first_cycle_;
  out["cycles"] = k_ - first_cycle_;
  out["last_cycle"] = k_;
  out["interrupted"] = g_stop != 0;
  out["memory_locked"] = memory_locked;
  out["loop_allocations"] = loop_allocations_;
  if (const dds::SphereExchange* x = bus_.exchange()) {
    const dds::ExchangeCounters c = x->counters();
    out["cell"] = {{"transport", "dds"},
                   {"topic", dds::sphere_topic(cfg_.cell.settings.ros_namespace, static_cast<int>(args_.robot))},
                   {"sets_published", c.sets_published},
                   {"publish_failures", c.publish_failures},
                   {"sets_received", c.sets_received},
                   {"sets_refused", c.sets_refused},
                   {"security", cfg_.cell.settings.security.empty() ? "none" : "DDS Security"},
                   {"peer_writers_matched", x->peer_writers_matched()},
                   {"participants_refused", x->participants_refused()},
                   {"peer_participants", x->peer_participants()},
                   {"queue_full", c.queue_full},
                   {"sets_late", c.sets_late},  // older than peer_stale on arrival (by the sender's stamp)
                   {"deadline_missed", c.deadline_missed},
                   {"liveliness_lost", c.liveliness_lost},
                   {"latency_us", x->latency_us().json()},  // a peer's stamp to this controller's receipt
                   {"publish_us", x->publish_us().json()},  // dds_write in the cycle
                   // Cyclone allocates inside dds_write and on its own threads (counted apart from the loop's).
                   {"dds_write_allocations", library_allocations_},
                   {"other_thread_allocations", other_thread_allocations_}};
    if (const dds::PlantPort* port = bus_.port()) out["cell"]["plant"] = plant_json(*port);
  } else {
    out["cell"] = {{"transport", "can"}};
  }
  out["resident_kib_at_end"] = record::resident_memory().total_kib;
  out["allocations_counted"] = record::counts_malloc() ? "new and malloc" : "new";  // ASan owns malloc
  out["cycle_us"] = cycle_us_.json();          // wall time of a cycle (includes being preempted)
  out["cycle_cpu_us"] = cycle_cpu_us_.json();  // the thread's CPU time in a cycle
  if (!lockstep_) {
    out["period_error_us"] = period_error_us_.json();
    out["wake_latency_us"] = wake_latency_us_.json();
    out["overruns"] = overruns_;
    out["skipped_periods"] = skipped_periods_;
  }
  out["commands_sent"] = nc.commands_sent;
  out["no_buffer"] = nc.no_buffer;
  out["encode_failures"] = nc.encode_failures;
  out["stale_state_cycles"] = nc.stale_cycles;
  out["fault_cycles"] = nc.fault_cycles;
  out["lockstep_timeouts"] = schedule_.counters().states_timeouts;
  if (lockstep_) out["target_waits_given_up"] = schedule_.counters().target_waits_given_up;
  out["frames_in"] = nc.frames_in;
  out["error_frames"] = error_frames_;
  out["other_frames"] = nc.other_frames;
  out["rx_overflow"] = bus_.counters().rx_overflow;
  out["arm_cycles"] = record::arm_status_counts(nc.arm_status);
  json arms_json = json::array();
  std::uint64_t rejected = 0;
  std::vector<record::MotionSummary> tasked_motion, all_motion;
  for (int a = 0; a < arms_; ++a) {
    if (!cn_.commands_arm(a)) continue;
    const node::ArmLink& l = cn_.link(a);
    rejected += l.counters().total_rejected();
    arms_json.push_back({{"node", l.node()},
                         {"states", l.counters().states},
                         {"emcy", l.counters().emcy},
                         {"heartbeats", l.counters().heartbeats},
                         {"rejected", record::status_counts(l.counters().rejected)}});
    const node::TargetLink& tl = cn_.target_link(a);
    rejected += tl.counters().total_rejected();
    const control::ArmInput& in = inputs_.arms[static_cast<std::size_t>(a)];
    if (in.has_target && in.q_rad.allFinite()) {
      ArmData d;
      forward_kinematics(cn_.controller().arm_model(a), d, in.q_rad);
      arms_json.back()["target_error_at_end"] = {
          {"position_m", (d.tool.p - in.target.position_m).norm()},
          {"orientation_rad", Eigen::Quaterniond(d.tool.R).angularDistance(in.target.orientation)}};
    }
    arms_json.back()["targets"] = {{"accepted", tl.counters().accepted},
                                   {"expired", tl.counters().expired},
                                   {"state_at_end", node::to_string(cn_.target_state(a))},
                                   {"rejected", record::status_counts(tl.counters().rejected)}};
    all_motion.push_back(motion_[static_cast<std::size_t>(a)].summary());
    if (targeted_[static_cast<std::size_t>(a)]) tasked_motion.push_back(all_motion.back());
  }
  out["arms"] = arms_json;
  const node::TrackerLink& tr = cn_.tracker();
  rejected += tr.counters().total_rejected();
  out["tracker"] = {{"lists", tr.counters().lists},
                    {"empty_lists", tr.counters().empty_lists},
                    {"fragments", tr.counters().fragments},
                    {"incomplete_lists", tr.counters().incomplete_lists},
                    {"too_long", tr.counters().too_long},
                    {"unplaced", tr.counters().unplaced},
                    {"status_at_end", node::to_string(cn_.tracker_status())},
                    {"stale_cycles", nc.tracker_stale_cycles},
                    {"stop_cycles", nc.tracker_stop_cycles},
                    {"rejected", record::status_counts(tr.counters().rejected)}};
  out["untargeted_arm_cycles"] = nc.untargeted_cycles;
  out["status_frames"] = nc.status_frames;
  out["motion"] = record::MotionMeter::combine(tasked_motion.empty() ? all_motion : tasked_motion).json();
  if (args_.robot >= 0) {
    json peers_json = json::array();
    for (int i = 0; i < cn_.num_peers(); ++i) {
      const node::PeerLink& p = cn_.peer(i);
      rejected += p.counters().total_rejected();
      peers_json.push_back({{"robot", p.robot()},
                            {"sets", p.counters().sets},
                            {"fragments", p.counters().fragments},
                            {"incomplete_sets", p.counters().incomplete_sets},
                            {"status_at_end", node::to_string(cn_.peer_status(i))},
                            {"rejected", record::status_counts(p.counters().rejected)}});
    }
    out["peers"] = peers_json;
    out["broadcast_frames"] = nc.broadcast_frames;
    out["broadcast_failures"] = nc.broadcast_failures;
    out["peer_stop_cycles"] = nc.peer_stop_cycles;
    out["stale_peer_cycles"] = nc.stale_peer_cycles;
    out["peer_waits_given_up"] = schedule_.counters().peer_waits_given_up;
    out["peer_waits_given_up_at_cycles"] = give_up_cycles_;
  }
  if (!sync_producer_) {
    out["syncs_seen"] = nc.syncs_seen;
    out["sync_rejected"] = nc.sync_rejected;
    rejected += nc.sync_rejected;
  }
  out["frames_rejected"] = rejected;
  out["refused_target_cycles"] = refused_cycles_;
  return out;
}

/// The plant's view of this controller's arms: their names and joints from the robot's model.
std::vector<dds::PlantArm> plant_arms(const config::ControllerConfig& cfg, int robot) {
  const CellLayout layout = config::cell_layout(cfg);
  const RobotTable& table = *robot_model(cfg.robots[static_cast<std::size_t>(robot)].type).robot;
  std::vector<dds::PlantArm> arms;
  for (int side = 0; side < layout.arms_of(robot); ++side) {
    const ArmTable& arm = table.arms[static_cast<unsigned>(side)];
    dds::PlantArm a;
    a.cell_arm = layout.arm(robot, side);
    a.name = arm.name;
    for (int j = 0; j < kNumJoints; ++j) a.joints[static_cast<unsigned>(j)] = arm.joints[static_cast<unsigned>(j)].name;
    arms.push_back(a);
  }
  return arms;
}

/// The sphere exchange and the plant's topics of a DDS cell (both null on one CAN bus); false
/// when Cyclone refused (said on stderr).
bool open_dds(const config::ControllerConfig& cfg, const node::NodeConfig& config, const node::ControllerNode& cn,
              std::unique_ptr<dds::SphereExchange>& exchange, std::unique_ptr<dds::PlantPort>& port) {
  if (!cfg.cell.dds) return true;
  std::string error;
  exchange = dds::SphereExchange::open(cfg.cell.settings, config.robot, static_cast<int>(cfg.robots.size()),
                                       config.lockstep ? nullptr : &cfg.node.peers, error);
  if (exchange)
    port = dds::PlantPort::open(cfg.cell.settings, exchange->participant(), config.robot, plant_arms(cfg, config.robot),
                                cn, error);
  if (!port) std::fprintf(stderr, "cfk-controller: error: %s\n", error.c_str());
  return port != nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (const int rc = parse_args(argc, argv, args); rc >= 0) return rc;
  config::ControllerConfig cfg;
  if (!load(args, cfg)) return cli::kExitInputError;
  if (cfg.cell.dds && args.robot < 0) {
    std::fprintf(stderr, "cfk-controller: error: %s: a cell over DDS has one controller per robot: give --robot K\n",
                 args.config.c_str());
    return cli::kExitInputError;
  }

  // Lockstep waits for every state, so a state is never stale there; realtime allows two periods
  // at least (the config's timeouts.state otherwise).
  const std::uint64_t period_ns = hal::ns_of(cfg.parameters.period_s);
  node::NodeConfig config = cfg.node;
  config.robot = static_cast<int>(args.robot);
  config.lockstep = args.mode == "lockstep";
  config.state_fresh_ns = config.lockstep ? std::numeric_limits<std::uint64_t>::max() / 2
                                          : std::max<std::uint64_t>(2 * period_ns, cfg.node.state_fresh_ns);
  auto cn = std::make_unique<node::ControllerNode>();
  // The config's reader names every parameter and base it refuses; what is left here is said by kind.
  if (const control::SetupStatus s = cn->configure(config::controller_setup(cfg), config);
      s != control::SetupStatus::kOk) {
    std::fprintf(stderr, "cfk-controller: error: %s: the controller refused the set-up: %s\n", args.config.c_str(),
                 control::to_string(s));
    return cli::kExitInputError;
  }
  std::string error;
  auto bus = hal::SocketCan::open(args.iface, bus_filters(*cn, args.robot <= 0 || cfg.cell.dds, !cfg.cell.dds), error);
  if (!bus) {
    std::fprintf(stderr, "cfk-controller: error: %s\n", error.c_str());
    return cli::kExitInputError;
  }
  std::unique_ptr<dds::SphereExchange> exchange;
  std::unique_ptr<dds::PlantPort> port;
  if (!open_dds(cfg, config, *cn, exchange, port)) return cli::kExitInputError;
  dds::CellBus cell_bus(*bus, exchange.get());
  cell_bus.attach(port.get());
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  auto run = std::make_unique<Run>(args, cfg, *cn, cell_bus);  // large (the inputs): on the heap
  run->memory_locked = lock_memory();
  if (!run->start_drives() || !run->open_logs()) return cli::kExitInputError;
  if (exchange) wait_for_dds_peers(*exchange, args.start_timeout);
  run->cycles();
  record::write_summary(run->summary(), args.summary);
  // A refused target is a task the run could not do: exit 1 (after the summary).
  return run->refused_a_target() ? cli::kExitInputError : cli::kExitOk;
}
