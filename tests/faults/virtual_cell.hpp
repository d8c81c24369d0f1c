#pragma once

// A whole cell in one process, for fault injection: the scenario's controllers (firmware
// node::ControllerNode, one for every robot or one per robot) and drives (firmware
// drive::DriveNode on an ideal plant: the arm is where its setpoint says at the end of each
// period) on an in-memory CAN bus whose every frame passes a fault hook that may drop, delay,
// duplicate, reorder or corrupt it. Deterministic and in lockstep, like the HIL runs, with the
// same frames; what it replaces is only the wire and the physics (cfk-sim and vcan are the HIL
// tests' part). A task source and a tracker are on the bus too, as cfk-task and cfk-tracker are:
// the controllers take their targets and obstacles from the frames, never from the scenario.
//
// One cycle k is two bus ticks: tick 2k carries the controllers' commands and broadcasts (then
// the SYNC), tick 2k+1 the drives' states, heartbeats and EMCY, the task source's targets for
// cycle k+1 and (every tracker_every cycles) the tracker's list. A frame delayed by d ticks is
// delivered d ticks later, before that tick's new frames.
//
// Each controller runs the lockstep exchange as cfk-controller does (node::LockstepSchedule): the
// SYNC producer's exchange runs until the schedule says kSendSync (its peers' broadcasts in or
// given up), then it sends SYNC, and every controller ends the cycle's exchange when its states,
// targets and peers are in. The cell's wall clock is virtual and one for all: a wait for what will
// not come (a killed peer, a silent task source, dropped states) jumps it to the give-up, so the
// give-ups and time-outs are counted here as on a bus, without the seconds; one controller's jump
// also passes the others' time (on a bus they would wait side by side).

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "drive/drive_node.hpp"
#include "linux/record/histogram.hpp"
#include "node/controller_node.hpp"
#include "node/lockstep.hpp"
#include "scenario/scenario.hpp"
#include "sources/cycle_follower.hpp"

namespace cfk::test {

/// Who sent a frame: controller `index`, the drive of arm `index`, or a source (index -1).
struct Sender {
  bool controller = false;
  int index = 0;
  enum class Source : std::uint8_t { kNone, kTask, kTracker } source = Source::kNone;
};

/// What the hook makes of one frame: any number of deliveries (none: dropped), each with its own
/// bytes and delay in ticks.
struct Delivery {
  hal::CanFrame frame;
  int delay_ticks = 0;
  bool injected = false;  ///< from a third node (a flooder): reaches the sender of the original too
};
using FaultHook =
    std::function<void(std::uint64_t tick, const Sender& from, const hal::CanFrame& frame, std::vector<Delivery>& out)>;
/// Whether a send is refused with ENOBUFS (the frame never reaches the bus).
using SendRefusal = std::function<bool(std::uint64_t tick, const Sender& from, const hal::CanFrame& frame)>;

/// A setpoint a drive applied at a SYNC.
struct Applied {
  int cycle = 0;
  int arm = 0;
  std::uint8_t sequence = 0;
  JointVector q_rad = JointVector::Zero();
};

class VirtualCell {
 public:
  /// `per_robot`: one controller per robot (a cell); else one controller for every robot.
  /// `first_cycle`: the cell's clock (the controllers' cycle, the SYNC counter, the sequences,
  /// TIME) starts there, the scenario's time 0 (a soak starts near a wrap to cross it).
  VirtualCell(const sim::Scenario& scenario, bool per_robot, std::uint64_t first_cycle = 0);
  ~VirtualCell();
  VirtualCell(const VirtualCell&) = delete;
  VirtualCell& operator=(const VirtualCell&) = delete;

  FaultHook hook;                      ///< every frame on the bus passes here (default: delivered as it is)
  SendRefusal refuse_send;             ///< default: every send succeeds
  std::vector<bool> controller_alive;  ///< a dead controller does nothing (killed)
  bool sync_enabled = true;            ///< false: no SYNC at all (the drives' clocks run on)
  bool task_alive = true;              ///< the task source sends each tasked arm's target every cycle
  bool tracker_alive = true;           ///< the tracker sends its list every tracker_every cycles
  int tracker_every = 1;
  double tracker_latency_s = 0.0;               ///< its lists are measured this long before they are sent
  std::vector<control::Obstacle> false_tracks;  ///< reported as if they were there
  /// false: the applied setpoints and the commands sent are not kept (foreign_setpoints() then
  /// knows none), so a soak's memory stays flat.
  bool keep_history = true;

  /// Start-up: NMT start, until every drive is ready (bounded). False if they never were.
  bool start();
  void run_cycle();
  void run(int cycles) {
    for (int i = 0; i < cycles; ++i) run_cycle();
  }
  /// Every live controller reads what has arrived for it (as it would at its next cycle).
  void drain();
  /// Power-cycles the drive of `arm` (and its plant stays where it is): boot-up, pre-operational.
  void reboot_drive(int arm);

  [[nodiscard]] int cycle() const { return cycle_; }
  [[nodiscard]] int num_arms() const { return static_cast<int>(q_.size()); }
  [[nodiscard]] int num_robots() const { return layout_.num_robots; }
  /// The robot of cell arm `a`.
  [[nodiscard]] int robot_of(int a) const { return layout_.robot_of[static_cast<std::size_t>(a)]; }
  [[nodiscard]] int num_controllers() const { return static_cast<int>(nodes_.size()); }
  [[nodiscard]] node::ControllerNode& node(int i) { return *nodes_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] drive::DriveNode& drive(int arm) { return drives_[static_cast<std::size_t>(arm)]; }
  [[nodiscard]] const JointVector& q(int arm) const { return q_[static_cast<std::size_t>(arm)]; }
  [[nodiscard]] const std::vector<Applied>& applied() const { return applied_; }
  /// The last cycle's controller outputs, each arm's from the controller that commands it.
  [[nodiscard]] const control::Outputs& outputs() const { return *last_outputs_; }
  /// Every command a controller sent (as sent, before any fault), per arm.
  [[nodiscard]] const std::vector<std::vector<hal::CanFrame>>& commands_sent() const { return sent_commands_; }
  /// Setpoints applied that no controller sent (decoded from the sent frames): must stay 0.
  [[nodiscard]] int foreign_setpoints() const;
  /// Largest per-period motion of any joint over one period's travel at the velocity limit.
  [[nodiscard]] double step_ratio_max() const { return step_ratio_max_; }
  /// Starts the extremes below (step ratio, gaps) and the cycle times afresh: a soak's figures per window.
  void reset_extremes() {
    step_ratio_max_ = 0.0;
    min_obstacle_gap_ = min_robot_gap_ = 1e9;
    for (record::Histogram& h : cycle_us_) h = record::Histogram{};
  }
  /// Smallest distance between spheres of different robots' arms over the run (m).
  [[nodiscard]] double min_robot_gap() const { return min_robot_gap_; }
  /// Smallest distance between any arm's spheres and the scenario's true obstacles over the run (m).
  [[nodiscard]] double min_obstacle_gap() const { return min_obstacle_gap_; }
  /// Controller i's inputs of the last cycle (the targets and obstacles it took from the bus).
  [[nodiscard]] const control::Inputs& inputs(int i) const { return *inputs_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] bool goal_reached(int arm) const;
  [[nodiscard]] const sim::Scenario& scenario() const { return sc_; }
  [[nodiscard]] std::uint64_t frames_on_bus() const { return frames_on_bus_; }
  /// The cell's cycle of the next run_cycle() (first_cycle + cycle()).
  [[nodiscard]] std::uint64_t cell_cycle() const { return first_cycle_ + static_cast<std::uint64_t>(cycle_); }
  /// The sources follow the cell's time from TIME and SYNC as cfk-task and cfk-tracker do: the
  /// cycles at which that time was not the cell's (must stay 0, across every wrap).
  [[nodiscard]] std::uint64_t clock_disagreements() const { return clock_disagreements_; }
  /// Controller i's lockstep exchange: what it gave up waiting for.
  [[nodiscard]] const node::LockstepCounters& lockstep(int i) const {
    return schedules_[static_cast<std::size_t>(i)].counters();
  }
  /// The virtual wall clock (ns): a period a cycle, plus every wait for a give-up.
  [[nodiscard]] std::uint64_t wall_ns() const { return wall_ns_; }
  /// Wall time (steady clock, us) of controller i's cycles (node::ControllerNode::cycle).
  [[nodiscard]] const record::Histogram& cycle_us(int i) const { return cycle_us_[static_cast<std::size_t>(i)]; }

 private:
  class Port;
  void post(const Sender& from, const hal::CanFrame& f);
  void deliver_due();
  void deliver(const Sender& from, const hal::CanFrame& f);
  void measure();
  void send_sources();
  /// Controller i's lockstep exchange, on the virtual clock, until its schedule says SYNC (the
  /// producer, before it sends) or the cycle is done.
  void exchange(std::size_t i);

  sim::Scenario sc_;
  CellLayout layout_;
  double dt_;
  std::uint64_t period_ns_;
  std::uint64_t first_cycle_;
  int cycle_ = 0;  ///< the scenario's cycle (time cycle_ x dt)
  sim::CycleFollower follower_;
  std::uint64_t clock_disagreements_ = 0;
  std::uint64_t tick_ = 0;
  std::vector<std::unique_ptr<node::ControllerNode>> nodes_;
  std::vector<std::unique_ptr<Port>> ports_;
  std::vector<std::unique_ptr<control::Inputs>> inputs_;
  std::unique_ptr<control::Outputs> outputs_;
  std::unique_ptr<control::Outputs> last_outputs_;
  std::vector<std::vector<hal::CanFrame>> inbox_;  ///< per controller
  std::vector<drive::DriveNode> drives_;
  std::vector<ArmModel> models_;
  std::vector<JointVector> q_, qd_;
  std::vector<std::uint8_t> target_sequence_;
  std::uint8_t list_sequence_ = 0;
  struct InFlight {
    Sender from;
    hal::CanFrame frame;
    std::uint64_t due;
  };
  std::vector<InFlight> in_flight_;
  std::vector<Applied> applied_;
  std::vector<std::vector<hal::CanFrame>> sent_commands_;
  double step_ratio_max_ = 0.0;
  double min_obstacle_gap_ = 1e9;
  double min_robot_gap_ = 1e9;
  std::uint64_t frames_on_bus_ = 0;
  std::vector<record::Histogram> cycle_us_;
  std::vector<node::LockstepSchedule> schedules_;
  std::uint64_t wall_ns_ = 0;
};

}  // namespace cfk::test
