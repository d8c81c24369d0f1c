#include "faults/virtual_cell.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>

#include "hal/time.hpp"
#include "kinematics/kinematics.hpp"
#include "node/target_link.hpp"
#include "node/tracker_link.hpp"

namespace cfk::test {

/// One endpoint's view of the in-memory bus.
class VirtualCell::Port final : public hal::CanBus {
 public:
  Port(VirtualCell& cell, Sender self) : cell_(cell), self_(self) {}
  hal::BusStatus send(const hal::CanFrame& frame) noexcept override {
    if (cell_.refuse_send && cell_.refuse_send(cell_.tick_, self_, frame)) return hal::BusStatus::kNoBuffer;
    cell_.post(self_, frame);
    return hal::BusStatus::kOk;
  }
  hal::BusStatus receive(hal::CanFrame& frame) noexcept override {
    if (inbox.empty()) return hal::BusStatus::kEmpty;
    frame = inbox.front();
    inbox.pop_front();
    return hal::BusStatus::kOk;
  }
  std::deque<hal::CanFrame> inbox;  ///< timestamp_ns: when it arrived (cycle clock)

 private:
  VirtualCell& cell_;
  Sender self_;
};

VirtualCell::VirtualCell(const sim::Scenario& scenario, bool per_robot, std::uint64_t first_cycle)
    : sc_(scenario),
      dt_(scenario.parameters.period_s),
      period_ns_(hal::ns_of(dt_)),
      first_cycle_(first_cycle),
      follower_(first_cycle) {
  const int robots = static_cast<int>(sc_.robots.size());
  layout_ = sim::cell_layout(sc_);
  const int arms = layout_.num_arms;
  const int controllers = per_robot ? robots : 1;
  for (int i = 0; i < controllers; ++i) {
    node::NodeConfig config;
    config.robot = per_robot ? i : -1;
    config.lockstep = true;
    config.state_fresh_ns = 5 * period_ns_;  // the cycle clock: a state missing for 5 periods is stale
    nodes_.push_back(std::make_unique<node::ControllerNode>());
    if (nodes_.back()->configure(sim::controller_setup(sc_), config) != control::SetupStatus::kOk) {
      throw sim::ScenarioError(sc_.name + ": the controller refused the scenario");
    }
    ports_.push_back(std::make_unique<Port>(*this, Sender{true, i}));
    inputs_.push_back(std::make_unique<control::Inputs>());
    controller_alive.push_back(true);
    cycle_us_.emplace_back();
    schedules_.emplace_back();
    schedules_.back().configure(node::LockstepTiming{}, i == 0);  // controller 0 produces SYNC
  }
  outputs_ = std::make_unique<control::Outputs>();
  last_outputs_ = std::make_unique<control::Outputs>();
  drives_.resize(static_cast<std::size_t>(arms));
  target_sequence_.resize(static_cast<std::size_t>(arms), 0);
  sent_commands_.resize(static_cast<std::size_t>(arms));
  for (int a = 0; a < arms; ++a) {
    models_.push_back(sim::world_arm_model(sc_, a));
    q_.push_back(sim::arm_task(sc_, a).initial_rad);
    qd_.push_back(JointVector::Zero());
    drive::DriveConfig config;
    config.node = proto::node_of_arm(a);
    config.period_ns = period_ns_;
    drives_[static_cast<std::size_t>(a)].configure(config, models_.back());
    drives_[static_cast<std::size_t>(a)].boot(q_.back(), std::uint64_t{0});
    ports_.push_back(std::make_unique<Port>(*this, Sender{false, a}));
  }
}

VirtualCell::~VirtualCell() = default;

void VirtualCell::post(const Sender& from, const hal::CanFrame& f) {
  if (from.controller && hal::standard_id(f) >= proto::kCommandBase + 1 &&
      hal::standard_id(f) <= proto::kCommandBase + kMaxArms) {
    if (keep_history)
      sent_commands_[static_cast<std::size_t>(hal::standard_id(f) - proto::kCommandBase - 1)].push_back(f);
  }
  std::vector<Delivery> out;
  if (hook) {
    hook(tick_, from, f, out);
  } else {
    out.push_back(Delivery{f, 0});
  }
  for (const Delivery& d : out) {
    in_flight_.push_back(InFlight{d.injected ? Sender{false, -1} : from, d.frame,
                                  tick_ + static_cast<std::uint64_t>(std::max(0, d.delay_ticks))});
  }
}

void VirtualCell::deliver_due() {
  // In order of posting; a frame due now may post more (a drive's EMCY): loop until none is due.
  for (;;) {
    auto it = std::find_if(in_flight_.begin(), in_flight_.end(), [&](const InFlight& x) { return x.due <= tick_; });
    if (it == in_flight_.end()) return;
    const InFlight x = *it;
    in_flight_.erase(it);
    deliver(x.from, x.frame);
  }
}

void VirtualCell::deliver(const Sender& from, const hal::CanFrame& f) {
  ++frames_on_bus_;
  (void)follower_.on_frame(f);  // the sources' clock
  const std::uint64_t now_ns = static_cast<std::uint64_t>(tick_ % 2 == 0 ? cycle_ : cycle_ + 1) * period_ns_;
  for (std::size_t a = 0; a < drives_.size(); ++a) {
    if (!from.controller && from.index == static_cast<int>(a)) continue;
    drive::DriveNode& d = drives_[a];
    const std::uint32_t before = d.counters().commands_applied;
    (void)d.on_frame(f, now_ns);
    if (keep_history && d.counters().commands_applied != before) {
      applied_.push_back(Applied{cycle_, static_cast<int>(a), d.applied_sequence(), d.setpoint().q_to});
    }
    hal::CanFrame out;
    while (d.pop(out)) post(Sender{false, static_cast<int>(a)}, out);
  }
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (from.controller && from.index == static_cast<int>(i)) continue;
    hal::CanFrame stamped = f;
    stamped.timestamp_ns = cell_cycle() * period_ns_;
    ports_[i]->inbox.push_back(stamped);
  }
}

bool VirtualCell::start() {
  for (int attempt = 0; attempt < 20; ++attempt) {
    bool ready = true;
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      Port& port = *ports_[i];
      hal::CanFrame f;
      while (port.receive(f) == hal::BusStatus::kOk) (void)nodes_[i]->on_frame(f, f.timestamp_ns);
      ready = ready && nodes_[i]->drives_ready();
    }
    if (ready) return true;
    for (std::size_t i = 0; i < nodes_.size(); ++i) (void)nodes_[i]->send_nmt(proto::NmtCommand::kStart, *ports_[i]);
    deliver_due();
    ++tick_;
    for (std::size_t a = 0; a < drives_.size(); ++a) {
      drives_[a].report(q_[a], qd_[a], JointVector::Zero(), std::uint64_t{0});
      hal::CanFrame out;
      while (drives_[a].pop(out)) post(Sender{false, static_cast<int>(a)}, out);
    }
    deliver_due();
    ++tick_;
  }
  return false;
}

void VirtualCell::drain() {
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (!controller_alive[i]) continue;
    hal::CanFrame f;
    while (ports_[i]->receive(f) == hal::BusStatus::kOk) (void)nodes_[i]->on_frame(f, f.timestamp_ns);
  }
}

void VirtualCell::reboot_drive(int arm) {
  drive::DriveNode& d = drives_[static_cast<std::size_t>(arm)];
  d.boot(q_[static_cast<std::size_t>(arm)], static_cast<std::uint64_t>(cycle_) * period_ns_);
  hal::CanFrame out;
  while (d.pop(out)) post(Sender{false, arm}, out);
}

void VirtualCell::run_cycle() {
  const int k = cycle_;
  const std::uint64_t cell_k = cell_cycle();
  tick_ = 2 * static_cast<std::uint64_t>(k) + 100;  // after the start-up ticks
  const std::uint64_t now_ns = cell_k * period_ns_;
  wall_ns_ += period_ns_;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (!controller_alive[i]) {
      ports_[i]->inbox.clear();
      continue;
    }
    node::ControllerNode& n = *nodes_[i];
    hal::CanFrame f;
    while (ports_[i]->receive(f) == hal::BusStatus::kOk) (void)n.on_frame(f, f.timestamp_ns);
    control::Inputs& in = *inputs_[i];  // targets and obstacles: the node takes them from the bus
    const auto t0 = std::chrono::steady_clock::now();
    n.cycle(cell_k, now_ns, in, *outputs_, *ports_[i]);
    for (int a = 0; a < n.num_arms(); ++a) {
      if (n.commands_arm(a))
        last_outputs_->arms[static_cast<std::size_t>(a)] = outputs_->arms[static_cast<std::size_t>(a)];
    }
    cycle_us_[i].add(
        1e-3 *
        static_cast<double>(
            std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count()));
    schedules_[i].begin(cell_k, k == 0, wall_ns_);
  }
  deliver_due();
  std::vector<std::uint32_t> syncs(drives_.size());
  for (std::size_t a = 0; a < drives_.size(); ++a) syncs[a] = drives_[a].counters().syncs;
  if (sync_enabled && controller_alive[0]) {
    exchange(0);
    (void)nodes_[0]->send_sync(cell_k, now_ns, *ports_[0]);
    schedules_[0].sync_sent(wall_ns_);
    deliver_due();
  }
  // The plant: an ideal servo ends each period on its setpoint.
  for (std::size_t a = 0; a < drives_.size(); ++a) {
    drive::DriveNode& d = drives_[a];
    if (d.counters().syncs == syncs[a]) d.idle(static_cast<std::uint64_t>(k + 1) * period_ns_);
    const JointVector q_new = d.setpoint().q_to;
    const ArmModel& model = models_[a];
    for (int j = 0; j < kNumJoints; ++j) {
      step_ratio_max_ =
          std::max(step_ratio_max_, std::abs(q_new(j) - q_[a](j)) / (model.velocity_limit_radps(j) * dt_));
    }
    qd_[a] = (q_new - q_[a]) / dt_;
    q_[a] = q_new;
  }
  tick_ += 1;
  for (std::size_t a = 0; a < drives_.size(); ++a) {
    drives_[a].report(q_[a], qd_[a], JointVector::Zero(), static_cast<std::uint64_t>(k + 1) * period_ns_);
    hal::CanFrame out;
    while (drives_[a].pop(out)) post(Sender{false, static_cast<int>(a)}, out);
  }
  send_sources();
  deliver_due();
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    if (controller_alive[i]) exchange(i);
  }
  measure();
  ++cycle_;
}

void VirtualCell::exchange(std::size_t i) {
  node::ControllerNode& n = *nodes_[i];
  node::LockstepSchedule& s = schedules_[i];
  hal::CanFrame f;
  // Nothing more arrives within the exchange (the ticks are the cell's), so each wait ends in a
  // give-up or a time-out: a few steps decide.
  for (int step = 0; step < 8; ++step) {
    while (ports_[i]->receive(f) == hal::BusStatus::kOk) (void)n.on_frame(f, f.timestamp_ns);
    switch (s.next(n, wall_ns_)) {
      case node::LockstepStep::kWait:
        wall_ns_ = std::max(wall_ns_, s.wake_ns());
        break;
      case node::LockstepStep::kSendSync:  // (at the end of a cycle: the SYNC is off, sync_enabled)
      case node::LockstepStep::kDone:
      case node::LockstepStep::kStatesTimedOut:
        return;
    }
  }
}

void VirtualCell::send_sources() {
  // After SYNC k, as cfk-task and cfk-tracker: the targets for cycle k + 1 (its step ends at
  // (k + 2) dt), the obstacles as measured at (k + 1) dt - latency.
  const int k = cycle_;
  // The time as cfk-task and cfk-tracker hear it (TIME and SYNC): the cell's, once known.
  if (follower_.known() && follower_.cycle() != cell_cycle()) ++clock_disagreements_;
  if (task_alive) {
    for (int a = 0; a < num_arms(); ++a) {
      if (sim::arm_task(sc_, a).waypoints.empty()) continue;
      const auto ua = static_cast<std::size_t>(a);
      const proto::TargetFrame t =
          node::target_frame_of(sim::task_target_at(sc_, models_[ua], a, (k + 2) * dt_), target_sequence_[ua]++);
      hal::CanFrame f;
      if (proto::encode_target(proto::node_of_arm(a), t, f) == proto::EncodeStatus::kOk)
        post(Sender{false, -1, Sender::Source::kTask}, f);
    }
  }
  if (!tracker_alive || (k + 1) % std::max(1, tracker_every) != 0) return;
  const double measured_s = (k + 1) * dt_ - tracker_latency_s;
  std::vector<control::Obstacle> seen;
  for (const sim::ObstacleSpec& o : sc_.obstacles)
    seen.push_back(sim::measured_obstacle(o, std::max(0.0, measured_s), std::max(1, tracker_every) * dt_));
  seen.insert(seen.end(), false_tracks.begin(), false_tracks.end());
  std::vector<std::uint8_t> tracks(seen.size());
  for (std::size_t i = 0; i < tracks.size(); ++i) tracks[i] = static_cast<std::uint8_t>(i);  // as cfk-tracker
  std::array<hal::CanFrame, proto::kMaxObstacleFragments> frames;
  const int n =
      node::encode_obstacle_list(seen.data(), static_cast<int>(seen.size()), list_sequence_++,
                                 proto::sync_counter_of(cell_cycle()), measured_s - k * dt_, frames, tracks.data());
  for (int i = 0; i < n; ++i) post(Sender{false, -1, Sender::Source::kTracker}, frames[static_cast<std::size_t>(i)]);
}

void VirtualCell::measure() {
  const control::Controller& c = nodes_[0]->controller();
  std::vector<control::ArmSpheres> s(drives_.size());
  std::vector<int> n(drives_.size());
  for (std::size_t a = 0; a < drives_.size(); ++a) n[a] = c.arm_spheres(static_cast<int>(a), q_[a], s[a]);
  for (const sim::ObstacleSpec& o : sc_.obstacles) {
    const Eigen::Vector3d p = o.trajectory.position((cycle_ + 1) * dt_);
    for (std::size_t a = 0; a < drives_.size(); ++a) {
      for (int i = 0; i < n[a]; ++i) {
        const auto& x = s[a][static_cast<std::size_t>(i)];
        min_obstacle_gap_ = std::min(min_obstacle_gap_, (x.center_m - p).norm() - x.radius_m - o.radius_m);
      }
    }
  }
  for (std::size_t a = 0; a < drives_.size(); ++a) {
    for (std::size_t b = a + 1; b < drives_.size(); ++b) {
      if (robot_of(static_cast<int>(a)) == robot_of(static_cast<int>(b))) continue;
      for (int i = 0; i < n[a]; ++i) {
        for (int j = 0; j < n[b]; ++j) {
          const auto& x = s[a][static_cast<std::size_t>(i)];
          const auto& y = s[b][static_cast<std::size_t>(j)];
          min_robot_gap_ = std::min(min_robot_gap_, (x.center_m - y.center_m).norm() - x.radius_m - y.radius_m);
        }
      }
    }
  }
}

int VirtualCell::foreign_setpoints() const {
  int foreign = 0;
  for (const Applied& ap : applied_) {
    const ArmModel& model = models_[static_cast<std::size_t>(ap.arm)];
    const proto::JointCounts limits = proto::joint_counts(model, 0.0, 1.0);
    bool found = false;
    for (const hal::CanFrame& f : sent_commands_[static_cast<std::size_t>(ap.arm)]) {
      proto::ArmCommand c;
      if (proto::decode_command(f, proto::node_of_arm(ap.arm), limits, proto::SequenceRule{}, c) !=
          proto::DecodeStatus::kOk)
        continue;
      if (c.sequence == ap.sequence &&
          (c.position_rad.cwiseMax(model.lower_rad).cwiseMin(model.upper_rad) - ap.q_rad).cwiseAbs().maxCoeff() ==
              0.0) {
        found = true;
        break;
      }
    }
    foreign += found ? 0 : 1;
  }
  return foreign;
}

bool VirtualCell::goal_reached(int arm) const {
  const sim::ArmTask& task = sim::arm_task(sc_, arm);
  return task.waypoints.empty() ||
         sim::goal_error(task, models_[static_cast<std::size_t>(arm)], q_[static_cast<std::size_t>(arm)]).reached();
}

}  // namespace cfk::test
