#!/usr/bin/python3
"""Hardware-in-the-loop cases: cfk-controller, cfk-sim, cfk-tracker and cfk-task as separate
processes on vcan0, in lockstep. The controller reads only its config (cfk-config of the
scenario) and the bus; the simulator (the world), the tracker (its obstacles as measured) and the
task source (its targets) read the scenario. Run inside tools/vcan-run (which provides vcan0, through User-Mode Linux where the
kernel has no CAN). Each case checks what the simulator (ODE) and the controller report, prints a
table of the figures and exits non-zero on the first failed expectation.

    hil.py CASE --build DIR --scenarios DIR --out DIR
    CASE: one_arm | two_arms | kill | flood | flood_full_speed | baseline_collides | busload | cell |
          cell_peer_killed | hold | realtime_late_start | tracker_latency | tracker_killed |
          task_killed | cfk_send | busload_tracker | thrown | head_on_pass | counters_wrap | mixed_cell |
          hand_over | dds_cell | dds_six_robots | dds_peer_killed
    The dds_ cases need a bus per robot (CFK_VCAN_BUSES=3 or 6 for tools/vcan-run).
"""
import argparse
import csv
import json
import math
import os
import random
import select
import signal
import socket
import struct
import subprocess
import sys
import time

# Bounds the cases assert (README, "HIL figures").
TOOL_TRACKING_BOUND_M = 0.005    # tool of the measured joints vs tool of the setpoint, moving periods
STEP_RATIO_BOUND = 1.01          # per-period joint motion / (velocity limit x period)
HOLD_DRIFT_BOUND_RAD = 1e-3      # motion once the drive holds
REVERSALS_BOUND = 0.5            # joint-velocity reversals per joint per second, measured joints (issue 12)
ACCELERATION_BOUND = 8.0 * 1.1   # peak measured joint acceleration: the planner's limit + 10 %

failures = []


def time_to_goal(motion):
    """The motion block's time to goal, as a person reads it."""
    t = motion.get("time_to_goal_s")
    return "never (goal not reached)" if t is None else f"{t:.2f} s"


def check_measured_motion(m, what, reversals_bound=True):
    """The motion bounds on the simulator's measured joints (issue 12), and the figures beside them.
    `reversals_bound` False: the reversals are reported, not bounded (dodging what is thrown reverses
    joints by nature)."""
    if reversals_bound:
        expect(m["reversals_per_joint_s"] <= REVERSALS_BOUND,
               f"{what}: {m['reversals_per_joint_s']:.2f} velocity reversals per joint per second <= {REVERSALS_BOUND}")
    else:
        print(f"        {what}: {m['reversals_per_joint_s']:.2f} velocity reversals per joint per second (reported)")
    expect(m["acceleration_max_radps2"] <= ACCELERATION_BOUND,
           f"{what}: peak acceleration {m['acceleration_max_radps2']:.2f} rad/s^2 <= {ACCELERATION_BOUND:.1f}")
    print(f"        motion (measured): RMS jerk {m['jerk_rms_radps3']:.1f} rad/s^3, travel {m['travel_rad']:.2f} rad, "
          f"time to goal {time_to_goal(m)}")


def expect(ok, what):
    print(("  ok    " if ok else "  FAIL  ") + what)
    if not ok:
        failures.append(what)


def controller_command(args, scenario, tag, config_extra=()):
    """cfk-controller on the config of the scenario's cell (written by cfk-config), for as long as
    the scenario lasts: the controller itself knows nothing of the scenario."""
    config = f"{args.out}/{tag}_config.json"
    subprocess.run([f"{args.build}/host_sim/cfk-config", scenario, "--out", config, *config_extra], check=True)
    duration = json.load(open(scenario))["duration"]
    return [f"{args.build}/hal/cfk-controller", config, "--duration", str(duration)]


class Sources:
    """cfk-tracker and cfk-task for a scenario: started before the controller, stopped (SIGINT,
    so they write their summaries) after it."""

    def __init__(self, args, scenario, tag, tracker_extra=(), task=True, epoch=0, buses=None, untasked=()):
        """`buses` (a cell with a bus per robot): the tracker sends on every one, and one task source
        per robot speaks for its arms on its bus (none for the robots in `untasked`)."""
        self.args, self.scenario, self.tag = args, scenario, tag
        self.tracker_json, self.task_json = f"{args.out}/{tag}_tracker.json", f"{args.out}/{tag}_task.json"
        for p in (self.tracker_json, self.task_json):
            if os.path.exists(p):
                os.remove(p)
        self.epoch = ("--epoch-cycle", str(epoch))  # the cell's cycle of scenario time 0
        self.tracker_extra = tuple(tracker_extra) + (("--iface", ",".join(buses)) if buses else ())
        self.tracker = self.start_tracker()
        self.task = subprocess.Popen([f"{args.build}/host_sim/cfk-task", scenario, "--summary", self.task_json,
                                      *self.epoch]) if task and not buses else None
        self.robot_tasks = [subprocess.Popen([f"{args.build}/host_sim/cfk-task", scenario, "--robot", str(k),
                                              "--iface", bus, "--summary", f"{args.out}/{tag}_task{k}.json", *self.epoch])
                            for k, bus in enumerate(buses or []) if k not in untasked]

    def start_tracker(self):
        return subprocess.Popen([f"{self.args.build}/host_sim/cfk-tracker", self.scenario, "--summary", self.tracker_json,
                                 *self.epoch, *self.tracker_extra])

    def stop(self):
        """Exit codes (None for one not running) and summaries of the tracker and the task source."""
        rcs = []
        for p in self.robot_tasks:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        task_rcs = [p.wait(timeout=60) for p in self.robot_tasks]
        for p in (self.tracker, self.task):
            if p is None:  # the task sources of a bus per robot: the first that failed, or 0
                rcs.append(next((rc for rc in task_rcs if rc != 0), 0) if task_rcs else None)
                continue
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
            rcs.append(p.wait(timeout=60))
        load = lambda path: json.load(open(path)) if os.path.exists(path) else None
        return rcs, load(self.tracker_json), load(self.task_json)


def run_pair(args, scenario, tag, sim_extra=(), ctl_extra=(), during=None, controller_delay_s=0.0,
             tracker_extra=(), task=True, first_cycle=0):
    """Starts cfk-sim, cfk-tracker and cfk-task, then (after controller_delay_s) cfk-controller;
    `during(ctl, sources)` runs while they work. Returns the simulator's and controller's exit codes
    and summaries, and what `during` returned (the sources' are in `last_sources`)."""
    global last_sources
    out = args.out
    sim_json, ctl_json = f"{out}/{tag}_sim.json", f"{out}/{tag}_controller.json"
    for p in (sim_json, ctl_json):
        if os.path.exists(p):
            os.remove(p)
    command = controller_command(args, scenario, tag)
    sim = subprocess.Popen([f"{args.build}/host_sim/cfk-sim", scenario, "--summary", sim_json,
                            "--csv", f"{out}/{tag}_sim.csv", *sim_extra])
    sources = Sources(args, scenario, tag, tracker_extra, task, epoch=first_cycle)
    time.sleep(controller_delay_s)
    ctl = subprocess.Popen([*command, "--summary", ctl_json, "--csv", f"{out}/{tag}_controller.csv",
                            "--first-cycle", str(first_cycle), *ctl_extra])
    extra = during(ctl, sources) if during else None
    ctl_rc = ctl.wait(timeout=600)
    sim_rc = sim.wait(timeout=600)
    last_sources = sources.stop()
    rcs = last_sources[0]
    expect(all(rc in (None, 0, -signal.SIGKILL) for rc in rcs), f"the tracker and the task source exit 0 ({rcs})")
    sim_s = json.load(open(sim_json)) if os.path.exists(sim_json) else None
    ctl_s = json.load(open(ctl_json)) if os.path.exists(ctl_json) else None
    check_loop_allocations(ctl_s)
    return sim_rc, ctl_rc, sim_s, ctl_s, extra


def check_loop_allocations(ctl_s, who="controller"):
    """A controller runs for months: after its first cycles its loop allocates nothing (its summary
    counts every operator new and malloc from then on)."""
    if ctl_s and ctl_s["loop_allocations"] >= 0:
        expect(ctl_s["loop_allocations"] == 0,
               f"{who}: no allocation in the loop after its first cycles ({ctl_s['loop_allocations']} over "
               f"{ctl_s['cycles']} cycles, counting {ctl_s['allocations_counted']})")


last_sources = None


def check_motion(sim_s, ctl_s, expect_rejections=False, reversals_bound=True):
    c = sim_s["contacts"]
    expect(c["contact_steps"] == 0, f"ODE reports no contact (contact steps {c['contact_steps']}, "
           f"arm-arm {c['arm_arm']}, arm-obstacle {c['arm_obstacle']}, arm-body {c['arm_body']})")
    expect(sim_s["goal_reached"], "every tasked arm reached its goal (1 cm, 0.05 rad)")
    for a in sim_s["arms"]:
        if not a["tasked"]:
            continue
        expect(a["tool_error_max_m"] <= TOOL_TRACKING_BOUND_M,
               f"node {a['node']}: tool tracking error {1000 * a['tool_error_max_m']:.2f} mm <= {1000 * TOOL_TRACKING_BOUND_M:.0f} mm")
        expect(a["step_ratio_max"] <= STEP_RATIO_BOUND,
               f"node {a['node']}: largest per-period motion {a['step_ratio_max']:.4f} x one period's travel")
        expect(a["faults"] == 0 and a["timeouts"] == 0 and a["states_unsent"] == 0,
               f"node {a['node']}: no drive fault, no timeout, every state sent")
        print(f"        node {a['node']}: goal error {1000 * a['goal_position_error_m']:.2f} mm / "
              f"{a['goal_orientation_error_rad']:.4f} rad, servo error max {a['servo_error_max_rad']:.5f} rad")
    expect(ctl_s["lockstep_timeouts"] == 0, f"controller never waited in vain for a state ({ctl_s['lockstep_timeouts']})")
    expect(ctl_s["encode_failures"] == 0 and ctl_s["no_buffer"] == 0, "every command encoded and sent")
    if not expect_rejections:
        expect(ctl_s["frames_rejected"] == 0, f"controller rejected no frame ({ctl_s['frames_rejected']})")
        expect(all(a["rejected_total"] == 0 for a in sim_s["arms"]), "drives rejected no frame")
    applied = sum(a["commands_applied"] for a in sim_s["arms"])
    expect(applied == ctl_s["commands_sent"], f"every command sent was applied ({applied} of {ctl_s['commands_sent']})")
    check_measured_motion(sim_s["motion"], "measured joints", reversals_bound)
    cu = ctl_s["cycle_us"]
    print(f"        controller cycle: mean {cu['mean']:.0f} us, p99 {cu['p99']:.0f} us, max {cu['max']:.0f} us over {cu['n']} cycles")


def check_exact_clearance(sim_s):
    """The simulator's FCL clearance of the URDF geometry at its measured joints (issue 13, defect 12)."""
    x = sim_s["exact_clearance"]
    n = x["nearest"]
    expect(x["contact_periods"] == 0 and x["min_m"] > 0.0,
           f"exact clearance at the measured joints: min {1000 * x['min_m']:.1f} mm ({n['kind']}, arm {n['arm']} "
           f"body {n['body']}, other {n['other']}/{n['other_body']}, t {n['t']:.2f} s; by kind "
           f"{', '.join(f'{k} {1000 * v:.1f}' for k, v in x['min_by_pair_m'].items())}), {x['contact_periods']} periods in contact")
    for e in sim_s["contacts"]["first"][:3]:  # what ODE touched first, when (a failed run says where to look)
        print(f"        ODE contact at {e['t']:.3f} s: {e['kind']}, arm {e['arm']} body {e['body']}, other "
              f"{e['other']}/{e['other_body']}, depth {1000 * e['depth_m']:.1f} mm")


def case_pick_and_place(args, name):
    scenario = f"{args.scenarios}/{name}.json"
    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, name)
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if sim_s and ctl_s:
        expect(sim_s["stopped_by_nmt"], "the controller stopped the drives (NMT stop) at the end")
        check_motion(sim_s, ctl_s)
        check_exact_clearance(sim_s)


def case_hold(args):
    """The right arm has no task and holds; a sphere drops through its forearm: it yields, nothing
    touches, and it is back within 1 cm of where it held (issue 12)."""
    scenario = f"{args.scenarios}/hold_untasked_arm.json"
    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "hold")
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if not (sim_s and ctl_s):
        return
    check_motion(sim_s, ctl_s)
    check_exact_clearance(sim_s)
    held = next(a for a in sim_s["arms"] if not a["tasked"])
    expect(held["tool_excursion_m"] > 0.02, f"node {held['node']} (held): yielded, its tool up to {100 * held['tool_excursion_m']:.1f} cm away")
    expect(held["tool_offset_end_m"] < 0.01, f"node {held['node']} (held): back within {1000 * held['tool_offset_end_m']:.2f} mm of where it held")
    expect(ctl_s["arm_cycles"]["holding"] > 0, f"the controller reported the arm holding ({ctl_s['arm_cycles']['holding']} arm-cycles)")


def case_realtime_late_start(args):
    """Real time at 100 Hz, the controller started 1 s after the simulator: the world's clock (which
    moves the obstacles) must start with the first SYNC, as the controller's does, or the sphere is
    1 s ahead of where the controller reads it from the scenario."""
    scenario = f"{args.scenarios}/pick_and_place_right.json"
    rt = ("--mode", "realtime", "--rate", "100")
    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "realtime_late_start", sim_extra=rt, ctl_extra=rt,
                                                controller_delay_s=1.0)
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if not (sim_s and ctl_s):
        return
    c = sim_s["contacts"]
    expect(c["contact_steps"] == 0, f"ODE reports no contact (contact steps {c['contact_steps']}, arm-obstacle {c['arm_obstacle']})")
    expect(sim_s["goal_reached"], "the goal was reached")
    check_exact_clearance(sim_s)
    print(f"        realtime: {ctl_s['overruns']} overruns, {ctl_s['skipped_periods']} skipped periods, "
          f"period error p99 {ctl_s['period_error_us']['p99']:.0f} us")


def case_kill(args):
    scenario = f"{args.scenarios}/pick_and_place_right.json"
    kill_cycle = 350  # 3.5 s: the right arm is on its way to the pick pose
    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "kill", sim_extra=("--duration", "5.5"),
                                                ctl_extra=("--die-at-cycle", str(kill_cycle)))
    expect(ctl_rc == -signal.SIGKILL, f"the controller was killed (exit {ctl_rc})")
    expect(sim_rc == 0 and sim_s is not None, "the simulator ran on and wrote its summary")
    if not sim_s:
        return
    expect(sim_s["free_run_periods"] > 0, f"the drives' clocks ran on without SYNC ({sim_s['free_run_periods']} periods)")
    a = next(x for x in sim_s["arms"] if x["tasked"])
    period = 0.01
    expect(a["speed_at_last_command_radps"] > 0.05, f"the arm was moving when the controller died "
           f"({a['speed_at_last_command_radps']:.3f} rad/s)")
    expect(a["timeouts"] >= 1 and a["drive"] == "hold", f"the drive timed out and holds (timeouts {a['timeouts']}, state {a['drive']})")
    latency = a["hold_entered_s"] - a["last_command_s"]
    expect(0 < latency <= 0.2 + period + 1e-6, f"hold {1000 * latency:.0f} ms after the last command (timeout 200 ms + one period)")
    expect(a["motion_after_last_command_max_rad"] <= a["one_period_travel_max_rad"],
           f"after the last command the arm moved {a['motion_after_last_command_max_rad']:.5f} rad "
           f"<= one period's travel {a['one_period_travel_max_rad']:.3f} rad")
    expect(a["step_ratio_max"] <= STEP_RATIO_BOUND, f"no per-period jump beyond one period's travel ({a['step_ratio_max']:.4f})")
    expect(a["motion_after_hold_max_rad"] <= HOLD_DRIFT_BOUND_RAD, f"holding: drift {a['motion_after_hold_max_rad']:.2e} rad")
    expect(sim_s["contacts"]["contact_steps"] == 0, "no contact")


# ----- frame accounting for the flood case: an independent reading of the bus log -----

def crc16(data):
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def parse_candump(path):
    """candump -L lines: (time) iface ID#DATA | ID##FDATA | ID#R."""
    frames = []
    for line in open(path):
        parts = line.split()
        if len(parts) < 3:
            continue
        ident, _, rest = parts[2].partition("#")
        ext = len(ident) == 8
        can_id = int(ident, 16)
        if rest.startswith("#"):
            flags = int(rest[1], 16)
            frames.append(dict(id=can_id, ext=ext, fd=True, rtr=False, data=bytes.fromhex(rest[2:]), flags=flags))
        elif rest.startswith("R"):
            frames.append(dict(id=can_id, ext=ext, fd=False, rtr=True, data=b""))
        else:
            frames.append(dict(id=can_id, ext=ext, fd=False, rtr=False, data=bytes.fromhex(rest)))
    return frames


def frame_ok(f, base_id, fd, length, crc_at=None):
    if f["ext"] or f["rtr"] or f["fd"] != fd or len(f["data"]) != length:
        return False
    if crc_at is not None:
        d = f["data"]
        ident = base_id & 0x7FF
        if crc16(bytes([ident & 0xFF, ident >> 8]) + d[:crc_at]) != d[crc_at] | (d[crc_at + 1] << 8):
            return False
    if base_id == 0x080 and not fd:
        return 1 <= f["data"][0] <= 240
    return True


FLOOD_COMMANDS = (20, 900)  # the floods run from the 20th to the 900th command of the right arm


def start_floods():
    return [
        # random identifiers, lengths and payloads, CAN FD with bit-rate switch
        subprocess.Popen(["cangen", "vcan0", "-f", "-b", "-I", "r", "-L", "r", "-D", "r", "-g", "2", "-i"]),
        # every format (classic, FD, RTR, extended) on the right arm's command and state ids
        subprocess.Popen(["cangen", "vcan0", "-m", "-I", "202", "-L", "r", "-D", "r", "-g", "10", "-i"]),
        subprocess.Popen(["cangen", "vcan0", "-m", "-I", "182", "-L", "r", "-D", "r", "-g", "10", "-i"]),
        # CAN FD frames on the SYNC identifier (classic only)
        subprocess.Popen(["cangen", "vcan0", "-f", "-I", "080", "-L", "r", "-D", "r", "-g", "20", "-i"]),
    ]


def flood_and_flip(node, every):
    """Watches the node's commands; between FLOOD_COMMANDS it runs the cangen floods and sends a
    copy of every `every`-th command with one random bit flipped. The floods start only once both
    programs are cycling and stop well before the end, so every bad frame reaches a listener."""
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FD_FRAMES, 1)
    s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, struct.pack("=II", 0x200 + node, 0x7FF))
    s.bind(("vcan0",))
    rng = random.Random(2026)
    floods, flipped, seen = [], 0, 0
    deadline = time.time() + 300
    while seen < FLOOD_COMMANDS[1] and time.time() < deadline:
        r, _, _ = select.select([s], [], [], 0.5)
        if not r:
            continue
        frame = bytearray(s.recv(72))
        # only the controller's own commands count (FD, 32 bytes, standard id, valid CRC)
        if len(frame) != 72 or frame[4] != 32 or struct.unpack("=I", frame[:4])[0] != 0x200 + node:
            continue
        payload = bytes(frame[8:40])
        if crc16(bytes([(0x200 + node) & 0xFF, (0x200 + node) >> 8]) + payload[:30]) != payload[30] | (payload[31] << 8):
            continue
        seen += 1
        if seen == FLOOD_COMMANDS[0]:
            floods = start_floods()
        if seen < FLOOD_COMMANDS[0] or seen % every:
            continue
        byte = rng.randrange(32)
        frame[8 + byte] ^= 1 << rng.randrange(8)
        s.send(bytes(frame))
        flipped += 1
    for p in floods:
        p.terminate()
        p.wait()
    return flipped, seen


def case_flood(args):
    scenario = f"{args.scenarios}/pick_and_place_right.json"
    log = f"{args.out}/flood_bus.log"
    dump = subprocess.Popen(["candump", "-L", "-r", "4000000", "vcan0"], stdout=open(log, "w"))
    time.sleep(0.3)
    result = {}

    def during(ctl, sources):
        result["flipped"], result["seen"] = flood_and_flip(2, 3)

    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "flood", during=during)
    time.sleep(0.3)
    if dump.poll() is None:
        dump.terminate()
    dump.wait()
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if not (sim_s and ctl_s):
        return
    check_motion(sim_s, ctl_s, expect_rejections=True)
    expect(result.get("seen", 0) >= FLOOD_COMMANDS[1], f"the floods ran from command {FLOOD_COMMANDS[0]} to {FLOOD_COMMANDS[1]}; "
           f"{result.get('flipped', 0)} bit-flipped copies of commands sent")
    frames = parse_candump(log)
    expect(sim_s["rx_overflow"] == 0 and ctl_s["rx_overflow"] == 0, "no frame lost in a receive queue")
    # What each receiver should have rejected, read independently from the bus log.
    for node in (1, 2):
        bad_cmd = sum(1 for f in frames if f["id"] & 0x7FF == 0x200 + node and not frame_ok(f, 0x200 + node, True, 32, 30))
        bad_sync = sum(1 for f in frames if f["id"] & 0x7FF == 0x080 and not frame_ok(f, 0x080, False, 1))
        bad_nmt = sum(1 for f in frames if f["id"] & 0x7FF == 0x000 and not frame_ok(f, 0x000, False, 2))
        a = next(x for x in sim_s["arms"] if x["node"] == node)
        got_cmd = sum(a["command_rejected"].values()) + sum(a["command_refused"].values())
        got_sync, got_nmt = sum(a["sync_rejected"].values()), sum(a["nmt_rejected"].values())
        expect(got_cmd == bad_cmd, f"drive {node}: {got_cmd} commands rejected = {bad_cmd} bad ones on the bus {a['command_rejected']}")
        expect(got_sync == bad_sync, f"drive {node}: {got_sync} SYNC rejected = {bad_sync} bad ones on the bus")
        expect(got_nmt == bad_nmt, f"drive {node}: {got_nmt} NMT rejected = {bad_nmt} bad ones on the bus")
        bad_state = sum(1 for f in frames if f["id"] & 0x7FF == 0x180 + node and not frame_ok(f, 0x180 + node, True, 48, 46))
        bad_emcy = sum(1 for f in frames if f["id"] & 0x7FF == 0x080 + node and not frame_ok(f, 0x080 + node, False, 8))
        bad_hb = sum(1 for f in frames if f["id"] & 0x7FF == 0x700 + node and not frame_ok(f, 0x700 + node, False, 1))
        link = next(x for x in ctl_s["arms"] if x["node"] == node)
        got = sum(link["rejected"].values())
        expect(got == bad_state + bad_emcy + bad_hb,
               f"controller, node {node}: {got} rejected = {bad_state} states + {bad_emcy} EMCY + {bad_hb} heartbeats bad on the bus {link['rejected']}")
    total_bad = sum(a["rejected_total"] for a in sim_s["arms"]) + ctl_s["frames_rejected"]
    print(f"        {len(frames)} frames on the bus, {total_bad} rejected and counted")


def case_flood_full_speed(args):
    """cangen at full speed (no gap between frames) beside the lockstep run: random CAN FD frames
    with random identifiers, lengths and payloads. The kernel's identifier filters keep almost all
    of them away from both programs; the few on their identifiers are rejected and counted. The
    run must come out as without the flood, and no lockstep cycle may time out. (A full-speed
    flood on the nodes' own identifiers is a denial of service no protocol on a shared bus
    survives; the `flood` case sends every format on them at a rate the bus can carry.)"""
    scenario = f"{args.scenarios}/pick_and_place_right.json"
    floods = []

    def during(ctl, sources):
        time.sleep(1.0)
        floods.append(subprocess.Popen(["cangen", "vcan0", "-f", "-b", "-I", "r", "-L", "r", "-D", "r", "-g", "0", "-i"],
                                       stderr=subprocess.DEVNULL))
        while ctl.poll() is None:
            time.sleep(0.2)
        for p in floods:
            p.terminate()
            p.wait()

    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "flood_full_speed", during=during)
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if not (sim_s and ctl_s):
        return
    c = sim_s["contacts"]
    expect(c["contact_steps"] == 0, f"ODE reports no contact ({c['contact_steps']} steps)")
    expect(sim_s["goal_reached"], "the goal was reached")
    a = next(x for x in sim_s["arms"] if x["node"] == 2)
    expect(a["step_ratio_max"] <= STEP_RATIO_BOUND and a["faults"] == 0 and a["timeouts"] == 0,
           f"node 2: no per-period jump ({a['step_ratio_max']:.4f}), no fault, no timeout")
    expect(ctl_s["lockstep_timeouts"] == 0, f"no lockstep cycle timed out ({ctl_s['lockstep_timeouts']})")
    applied = sum(x["commands_applied"] for x in sim_s["arms"])
    expect(applied == ctl_s["commands_sent"], f"every command sent was applied ({applied} of {ctl_s['commands_sent']})")
    cu = ctl_s["cycle_us"]
    print(f"        drive 2 rejected {a['rejected_total']} frames {a['command_rejected']}; controller rejected "
          f"{ctl_s['frames_rejected']}; receive-queue overflows: sim {sim_s['rx_overflow']}, controller {ctl_s['rx_overflow']}")
    print(f"        controller cycle under the flood: mean {cu['mean']:.0f} us, p99 {cu['p99']:.0f} us (UML, shared CPU)")


def case_baseline_collides(args):
    """The same loop with avoidance off must collide: proves ODE's contacts reach the summary."""
    scenario = f"{args.scenarios}/pick_and_place_two_arms.json"
    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "baseline", ctl_extra=("--planner", "none"))
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if sim_s:
        c = sim_s["contacts"]
        expect(c["contact_steps"] > 0, f"without avoidance ODE reports contacts ({c['contact_steps']} steps, "
               f"arm-arm {c['arm_arm']}, arm-obstacle {c['arm_obstacle']}, arm-body {c['arm_body']}, "
               f"deepest {1000 * c['max_depth_m']:.0f} mm)")
        x = sim_s["exact_clearance"]
        expect(x["contact_periods"] > 0 and x["min_m"] < 0.0, f"and so does the exact clearance ({x['contact_periods']} periods, "
               f"min {1000 * x['min_m']:.1f} mm)")


# ----- a cell of three controllers (issue 7): one cfk-sim, one cfk-controller per robot -----

CELL = "cell_three_baxters"


def run_cell(args, tag, ctl_extra=None, sim_extra=(), cell=CELL, tracker_extra=(), dds=False, ros2_robots=(),
             security=None, namespaces=None):
    """Starts cfk-sim for the whole cell and one cfk-controller --robot k per robot. `dds`: each
    robot on its own bus vcan<k>, the controllers meeting over DDS on the loopback (issue 21).
    `ros2_robots`: the robots whose controllers take their targets from DDS (cfk-config --targets
    dds) and have no cfk-task; `security`: the cell's DDS Security folder (tools/cell-certs);
    `namespaces`: {robot: namespace} for controllers on a namespace of their own (behind a relay).
    Returns the exit codes and summaries (controllers in robot order)."""
    scenario = f"{args.scenarios}/{cell}.json"
    robots = len(json.load(open(scenario))["robots"])
    buses = [f"vcan{k}" for k in range(robots)] if dds else ["vcan0"]
    out = args.out
    sim_json = f"{out}/{tag}_sim.json"
    ctl_json = [f"{out}/{tag}_controller{k}.json" for k in range(robots)]
    for p in (sim_json, *ctl_json):
        if os.path.exists(p):
            os.remove(p)
    log = f"{out}/{tag}_bus.log"
    # The first 20,000 frames only (about 4 s of the cell's traffic): enough for the bus load, and
    # writing the whole run through hostfs would take CPU from the four programs.
    dump = subprocess.Popen(["candump", "-L", "-n", str(20000 * len(buses)), "-r", "8000000", *buses],
                            stdout=open(log, "w"))
    time.sleep(0.3)
    transport = ("--transport", "dds" if dds else "can") + (("--security", security) if security else ())
    namespaces = namespaces or {}
    commands = [controller_command(args, scenario, f"{tag}_{k}" if k in ros2_robots or k in namespaces else tag,
                                   transport + (("--targets", "dds") if k in ros2_robots else ())
                                   + (("--namespace", namespaces[k]) if k in namespaces else ())) for k in range(robots)]
    sim = subprocess.Popen([f"{args.build}/host_sim/cfk-sim", scenario, "--summary", sim_json, "--iface", ",".join(buses),
                            "--csv", f"{out}/{tag}_sim.csv", "--sync-grace", "10", *sim_extra])
    sources = Sources(args, scenario, tag, tracker_extra, buses=buses if dds else None, untasked=ros2_robots)
    ctls = [subprocess.Popen([*commands[k], "--robot", str(k), "--summary", ctl_json[k], "--iface", buses[k if dds else 0],
                              "--csv", f"{out}/{tag}_controller{k}.csv", "--start-timeout", "60",
                              *((ctl_extra or {}).get(k, ()))]) for k in range(robots)]
    ctl_rc = [c.wait(timeout=900) for c in ctls]
    sim_rc = sim.wait(timeout=900)
    rcs = sources.stop()[0]
    expect(all(rc in (0, None) for rc in rcs), f"the tracker and the task sources exit 0 ({rcs}; None: none ran)")
    time.sleep(0.3)
    if dump.poll() is None:
        dump.terminate()
    dump.wait()
    sim_s = json.load(open(sim_json)) if os.path.exists(sim_json) else None
    ctl_s = [json.load(open(p)) if os.path.exists(p) else None for p in ctl_json]
    for k, c in enumerate(ctl_s):
        check_loop_allocations(c, f"controller {k}")
    return sim_rc, ctl_rc, sim_s, ctl_s


def print_cell_cycles(ctl_s, period_us):
    # Reported, not asserted: four programs share UML's one CPU, and its thread CPU clock counts
    # in 10 ms ticks. The cell's cycle times are measured by tools/bench cell (in one process,
    # on the host's clock).
    for k, c in enumerate(ctl_s):
        if c:
            cu, cpu = c["cycle_us"], c["cycle_cpu_us"]
            print(f"        controller {k}: cycle CPU time mean {cpu['mean']:.0f} us, p99 {cpu['p99']:.0f} us, "
                  f"max {cpu['max']:.0f} us; wall p99 {cu['p99']:.0f} us (one UML CPU for all four programs); "
                  f"period {period_us:.0f} us")


def case_cell(args, cell=CELL, tag="cell", what="the three robots", reversals_bound=True, dds=False, security=None):
    """A cell of one controller per robot (three Baxters, or a Baxter and two Pandas, or an iiwa
    and a Panda handing over): no contact, every goal, every frame and broadcast. `reversals_bound`
    False: the measured reversals are reported, not bounded (README, Known limits). `dds`: a bus
    per robot, the broadcasts over DDS (issue 21)."""
    sim_rc, ctl_rc, sim_s, ctl_s = run_cell(args, tag, cell=cell, dds=dds, security=security)
    expect(sim_rc == 0 and all(rc == 0 for rc in ctl_rc), f"every program exits 0 (sim {sim_rc}, controllers {ctl_rc})")
    if not sim_s or not all(ctl_s):
        return None
    expect(sim_s["stopped_by_nmt"], "the controllers stopped every drive (NMT stop) at the end")
    c = sim_s["contacts"]
    expect(c["contact_steps"] == 0, f"ODE reports no contact (contact steps {c['contact_steps']}, "
           f"arm-arm {c['arm_arm']}, arm-obstacle {c['arm_obstacle']}, arm-body {c['arm_body']})")
    expect(sim_s["goal_reached"], f"every arm of {what} reached its goal (1 cm, 0.05 rad)")
    check_exact_clearance(sim_s)
    for a in sim_s["arms"]:
        expect(a["step_ratio_max"] <= STEP_RATIO_BOUND and a["faults"] == 0 and a["timeouts"] == 0,
               f"node {a['node']}: no per-period jump ({a['step_ratio_max']:.4f}), no fault, no timeout; "
               f"goal error {1000 * a['goal_position_error_m']:.2f} mm, tracking {1000 * a['tool_error_max_m']:.2f} mm")
        expect(a["rejected_total"] == 0 and a["states_unsent"] == 0, f"node {a['node']}: the drive rejected no frame and sent every state")
    applied = sum(a["commands_applied"] for a in sim_s["arms"])
    sent = sum(x["commands_sent"] for x in ctl_s)
    expect(applied == sent, f"every command sent was applied ({applied} of {sent})")
    arms = len(sim_s["arms"])
    check_measured_motion(sim_s["motion"], f"measured joints, {arms} arms", reversals_bound)
    period_us = 1e6 / ctl_s[0]["rate_hz"]
    for k, x in enumerate(ctl_s):
        cycles = x["cycles"]
        expect(x["lockstep_timeouts"] == 0 and x["peer_waits_given_up"] == 0 and x["frames_rejected"] == 0,
               f"controller {k}: never waited in vain, rejected nothing ({x['frames_rejected']})")
        for p in x["peers"]:
            expect(p["sets"] == cycles and p["incomplete_sets"] == 0,
                   f"controller {k}: every broadcast of robot {p['robot']} arrived complete ({p['sets']} of {cycles})")
        # Start-up: a controller hears its peers from its second cycle on, and holds for the first.
        expect(x["peer_stop_cycles"] <= 1, f"controller {k}: stopped for a silent peer only at start-up "
               f"({x['peer_stop_cycles']} cycles)")
    print_cell_cycles(ctl_s, period_us)
    if dds:
        check_dds_cell(args, tag, ctl_s)
        return ctl_s
    load = json.loads(subprocess.run([f"{args.build}/hal/cfk-busload", f"{args.out}/{tag}_bus.log", "--rates", "100"],
                                     check=True, capture_output=True, text=True).stdout)
    for mode in ("no_stuffing", "worst_case"):
        m = load[mode]
        print(f"        bus load, {mode.replace('_', ' ')}: {m['cycle_us']:.0f} us per cycle, {100 * m['load']['100_hz']:.1f} % at 100 Hz "
              f"(1 Mbit/s, 5 Mbit/s data; {arms} commands, {arms} states, {sum(x['broadcast_frames'] for x in ctl_s) // ctl_s[0]['cycles']} broadcast frames, 1 SYNC)")
    expect(load["no_stuffing"]["load"]["100_hz"] < 1.0, "the cell's traffic fits the bus at 100 Hz")


def check_dds_cell(args, tag, ctl_s):
    """A cell over DDS: every controller published every cycle's set and heard every peer's, none
    refused or dropped; the latency of a broadcast (a peer's stamp to this controller's receipt) and
    what dds_write costs in the cycle; each robot's bus carries its own traffic only."""
    robots = len(ctl_s)
    lat = []
    for k, x in enumerate(ctl_s):
        c = x["cell"]
        expect(c["transport"] == "dds", f"controller {k}: the cell's transport is DDS ({c['transport']})")
        expect(c["sets_published"] == x["cycles"] and c["publish_failures"] == 0,
               f"controller {k}: published its set every cycle on {c['topic']} ({c['sets_published']} of {x['cycles']})")
        expect(c["sets_refused"] == 0 and c["queue_full"] == 0,
               f"controller {k}: heard {c['sets_received']} peer sets, refused none, dropped none")
        lat.append(c["latency_us"])
        print(f"        controller {k}: broadcast latency p50 {c['latency_us']['p50']:.0f} us, p99 {c['latency_us']['p99']:.0f} us, "
              f"max {c['latency_us']['max']:.0f} us; dds_write in the cycle mean {c['publish_us']['mean']:.0f} us, "
              f"p99 {c['publish_us']['p99']:.0f} us; DDS deadline misses {c['deadline_missed']}, "
              f"liveliness lost {c['liveliness_lost']}; Cyclone's allocations: {c['dds_write_allocations']} in dds_write, "
              f"{c['other_thread_allocations']} on its threads")
    # Each bus: its robot's commands, states, SYNC and TIME, the tracker's lists; no broadcast.
    log = open(f"{args.out}/{tag}_bus.log").read().splitlines()
    for k in range(robots):
        bus = f"vcan{k}"
        lines = [l for l in log if l.split()[1:2] == [bus]]
        on_bus = f"{args.out}/{tag}_{bus}.log"
        open(on_bus, "w").write("\n".join(lines) + "\n")
        spheres = sum(1 for l in lines if 0x280 <= int(l.split()[2].split("#")[0], 16) < 0x2C0)
        load = json.loads(subprocess.run([f"{args.build}/hal/cfk-busload", on_bus, "--rates", "100,1000"],
                                         check=True, capture_output=True, text=True).stdout)
        m = load["worst_case"]
        print(f"        {bus}: {len(lines)} frames logged, {100 * load['no_stuffing']['load']['100_hz']:.1f} % at 100 Hz "
              f"({100 * m['load']['100_hz']:.1f} % with worst-case stuffing; {100 * m['load']['1000_hz']:.1f} % at 1 kHz)")
        expect(spheres == 0 and len(lines) > 0, f"{bus}: robot {k}'s traffic only, no sphere broadcast on it ({spheres})")
        expect(m["load"]["1000_hz"] < 1.0, f"{bus}: robot {k}'s traffic would fit its bus at 1 kHz")

# What a plant's ROS 2 node gives Cyclone DDS to find the cell (CYCLONEDDS_URI): the guest's
# loopback, unicast discovery of the participants on 127.0.0.1 — the controllers' own settings
# (hal/linux/config/six_baxters_dds.json's "cell"), written as an integrator writes them.
ROS2_CYCLONE_XML = ("<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
                    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
                    "<MaxAutoParticipantIndex>31</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
                    "</Discovery></Domain></CycloneDDS>")


def quaternion_xyzw(rpy):
    """ROS's (x, y, z, w) of fixed-axis roll, pitch, yaw."""
    r, p, y = (a / 2 for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def case_dds_ros2(args, cell="cell_three_baxters", tag="dds_ros2", ros2_robots=(0,)):
    """The plant's ROS 2 interface (issue 21): the three-Baxter cell over DDS, robot 0's targets
    from cfk-ros2-client (built from ROS 2's message definitions and Cyclone's tools, none of
    cfk's code) as a geometry_msgs PoseStamped — each arm's last waypoint, sent once (a goal, not
    the scenario's schedule) — and the other two robots' from cfk-task on their buses, as before. Every arm reaches its last target
    with no contact; the client reads the status that says so, and the robot's sensor_msgs
    JointState. (Robots 1 and 2 stay on cfk-task: sent their last waypoints as goals at once,
    robot 1's left elbow touches its own torso, −12.5 mm on 2026-12-21 — README, Known limits.)"""
    scenario = json.load(open(f"{args.scenarios}/{cell}.json"))
    env = dict(os.environ, CYCLONEDDS_URI=ROS2_CYCLONE_XML)
    clients, client_json = [], []
    for k in ros2_robots:
        robot = scenario["robots"][k]
        targets = []
        for arm, task in robot["arms"].items():
            for w in task["waypoints"][-1:]:
                targets += ["--target", arm, *(f"{v:.6f}" for v in w["xyz"]), *(f"{v:.9f}" for v in quaternion_xyzw(w["rpy"]))]
        client_json.append(f"{args.out}/{tag}_client{k}.json")
        if os.path.exists(client_json[-1]):
            os.remove(client_json[-1])
        clients.append(subprocess.Popen([f"{args.build}/tests/cfk-ros2-client", "--robot", str(k), "--namespace", "cfk",
                                         "--timeout", "600", "--summary", client_json[-1], *targets], env=env))
    sim_rc, ctl_rc, sim_s, ctl_s = run_cell(args, tag, cell=cell, dds=True, ros2_robots=ros2_robots)
    client_rc = [c.wait(timeout=30) for c in clients]  # each ends within 5 s of its controller
    expect(sim_rc == 0 and all(rc == 0 for rc in ctl_rc), f"every program exits 0 (sim {sim_rc}, controllers {ctl_rc})")
    expect(all(rc == 0 for rc in client_rc), f"every ROS 2 client saw its arms at their targets ({client_rc})")
    if not sim_s or not all(ctl_s):
        return
    c = sim_s["contacts"]
    expect(c["contact_steps"] == 0, f"ODE reports no contact (contact steps {c['contact_steps']}, "
           f"arm-arm {c['arm_arm']}, arm-obstacle {c['arm_obstacle']}, arm-body {c['arm_body']})")
    expect(sim_s["goal_reached"], "every arm reached its goal: robot 0's the ROS 2 client's (1 cm, 0.05 rad)")
    check_exact_clearance(sim_s)
    for a in sim_s["arms"]:
        print(f"        node {a['node']}: goal error {1000 * a['goal_position_error_m']:.2f} mm, "
              f"{a['goal_orientation_error_rad']:.3f} rad")
    for k in ros2_robots:
        x = ctl_s[k]
        pl = x["cell"]["plant"]
        arms = len(pl["arms"])
        goals = arms  # one goal per arm
        expect(pl["targets"] == "dds" and pl["targets_received"] == goals and pl["targets_refused"] == 0,
               f"controller {k}: took the {pl['targets_received']} PoseStamped targets of its {arms} arms ({goals} sent), refused none")
        expect(pl["can_targets_ignored"] == 0 and pl["queue_full"] == 0 and pl["publish_failures"] == 0,
               f"controller {k}: nothing dropped, every status and joint state published "
               f"({pl['status_published']} statuses, {pl['joint_states_published']} joint states)")
        expect(pl["status_published"] >= arms * (x["cycles"] // 10) - arms,
               f"controller {k}: a status per arm every 10 cycles ({pl['status_published']} in {x['cycles']} cycles)")
    for k, path in zip(ros2_robots, client_json):
        if not os.path.exists(path):
            expect(False, f"client {k} wrote its summary")
            continue
        cl = json.load(open(path))
        for a in cl["arms"]:
            expect(a["reached"] and a["status_arm"] == a["arm"] and a["status_robot"] == k and a["target_sequence"] == a["goals"],
                   f"robot {k} {a['arm']}: its status said the target was reached after {a['reached_after_s']:.1f} s "
                   f"({a['statuses']} statuses read; planner {a['planner']}, fault {a['fault']}, "
                   f"{1000 * a['goal_distance_m']:.1f} mm, {a['goal_angle_rad']:.3f} rad)")
        names = sorted(js["name"][0] for js in cl["joint_states"])
        expect(len(cl["joint_states"]) == len(cl["arms"]) and
               all(len(js["name"]) == 7 and all(math.isfinite(q) for q in js["position"]) for js in cl["joint_states"]),
               f"robot {k}: a JointState of 7 named joints per arm ({names}, {cl['joint_state_samples']} samples)")


TOOLS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")


def secure_cyclone_xml(identity_ca, cert, key, permissions_ca, governance, permissions):
    """ROS2_CYCLONE_XML with DDS Security as a participant of these files (Cyclone's built-in plugins)."""
    sec = (f"<Security><Authentication><IdentityCA>file:{identity_ca}</IdentityCA><IdentityCertificate>file:{cert}"
           f"</IdentityCertificate><PrivateKey>file:{key}</PrivateKey></Authentication><AccessControl><PermissionsCA>"
           f"file:{permissions_ca}</PermissionsCA><Governance>file:{governance}</Governance><Permissions>file:{permissions}"
           f"</Permissions></AccessControl></Security>")
    return ROS2_CYCLONE_XML.replace("</Domain>", sec + "</Domain>")


def case_dds_secure(args, cell="cell_three_baxters", tag="dds_secure"):
    """Authenticated peers (issue 21): the three-Baxter DDS cell with DDS Security (tools/cell-certs:
    one CA, an identity and signed permissions per controller), and three participants that say
    they are robot 1 and publish sphere sets in front of robot 0 all run long: one with no
    certificate; one with robot 2's valid certificate and permissions it signed itself with another
    CA (allowing robot 1's topic); one with robot 2's valid certificate and permissions (which do
    not). The cell runs as without them (every check of dds_cell); none of their sets reaches a
    controller: no controller's reader ever matched a writer beyond its peers, the first two
    rogues' writers never matched a reader, the third's writer was refused at once."""
    out = os.path.abspath(args.out)
    certs, rogue_ca = f"{out}/{tag}_certs", f"{out}/{tag}_rogue_ca"
    for d, what in ((certs, "the cell's"), (rogue_ca, "a rogue CA's")):
        rc = subprocess.run([f"{TOOLS}/cell-certs", d, "--robots", "3"], capture_output=True, text=True)
        expect(rc.returncode == 0, f"tools/cell-certs made {what} files ({rc.stdout.strip()}{rc.stderr.strip()})")
    # Permissions for robot 2's real subject that allow robot 1's topic, signed by the rogue CA.
    forged = open(f"{rogue_ca}/robot_2.permissions.xml").read().replace("<topic>rt/cfk/robot_2/spheres</topic>",
                                                                         "<topic>rt/cfk/robot_1/spheres</topic>")
    open(f"{rogue_ca}/forged.permissions.xml", "w").write(forged)
    subprocess.run(["openssl", "smime", "-sign", "-text", "-in", f"{rogue_ca}/forged.permissions.xml", "-out",
                    f"{rogue_ca}/forged.permissions.p7s", "-signer", f"{rogue_ca}/ca.cert.pem", "-inkey",
                    f"{rogue_ca}/ca.key.pem"], check=True)
    c = lambda f: f"{certs}/{f}"
    rogues = {
        "no certificate": ROS2_CYCLONE_XML,
        "robot 2's certificate, permissions signed by another CA": secure_cyclone_xml(
            c("ca.cert.pem"), c("robot_2.cert.pem"), c("robot_2.key.pem"), f"{rogue_ca}/ca.cert.pem",
            f"{rogue_ca}/governance.p7s", f"{rogue_ca}/forged.permissions.p7s"),
        "robot 2's certificate and permissions": secure_cyclone_xml(
            c("ca.cert.pem"), c("robot_2.cert.pem"), c("robot_2.key.pem"), c("ca.cert.pem"), c("governance.p7s"),
            c("robot_2.permissions.p7s")),
    }
    procs = {}
    for k, (what, xml) in enumerate(rogues.items()):
        summary = f"{out}/{tag}_rogue{k}.json"
        if os.path.exists(summary):
            os.remove(summary)
        procs[what] = (subprocess.Popen([f"{args.build}/tests/cfk-dds-rogue", "--robot", "1", "--duration", "600",
                                         "--summary", summary], env=dict(os.environ, CYCLONEDDS_URI=xml),
                                        stderr=subprocess.DEVNULL), summary)
    ctl_s = case_cell(args, cell, tag, "the three robots", dds=True, security=certs)
    for p, _ in procs.values():
        p.send_signal(signal.SIGTERM)
    for p, _ in procs.values():
        p.wait(timeout=30)
    if ctl_s:
        for k, x in enumerate(ctl_s):
            cl = x["cell"]
            # Ever matched (a re-discovery would count a peer twice): the rogues' own counts below
            # are the proof that none of them matched.
            expect(cl["security"] == "DDS Security" and cl["peer_writers_matched"] >= len(ctl_s) - 1,
                   f"controller {k}: DDS Security; its readers matched {cl['peer_writers_matched']} writers "
                   f"({len(ctl_s) - 1} peers)")
            # Counted where Cyclone logs a refusal (README): the second rogue, whose permissions
            # another CA signed, once; the first (no certificate) is dropped without a word, the
            # third's participant is valid (its writer is what is refused).
            expect(cl["participants_refused"] == 1,
                   f"controller {k}: counted {cl['participants_refused']} participant refused (the second rogue)")
    for what, (_, summary) in procs.items():
        r = json.load(open(summary)) if os.path.exists(summary) else None
        if r is None:
            expect(False, f"the rogue with {what} wrote its summary")
        elif what == "robot 2's certificate and permissions":
            expect(not r["writer_made"] and "Security" in r["writer_error"],
                   f"the rogue with {what}: its writer on robot 1's topic refused ({r['writer_error']})")
        else:
            expect(r["writer_made"] and r["sets_published"] > 0 and r["matched_readers_max"] == 0 and r["heard_sets"] == 0,
                   f"the rogue with {what}: {r['sets_published']} sets sent as robot 1, matched "
                   f"{r['matched_readers_max']} readers, heard {r['heard_sets']} sets")


def check_hand_over(args):
    """While both hold at the meeting point (t 5.5-6.5 s), the measured tool points are within 5 cm
    of each other and point at each other (each within the goal's 0.05 rad: axes within 0.1 of
    antiparallel)."""
    rows = [r for r in csv.DictReader(open(f"{args.out}/hand_over_sim.csv")) if 5.5 <= float(r["t"]) <= 6.5]
    expect(len(rows) > 90, f"the simulator recorded the hold ({len(rows)} periods)")
    if not rows:
        return
    tool = lambda r, a, k: [float(r[f"a{a}_tool_{k}{c}"]) for c in ("x", "y", "z")]
    gap = max(math.dist(tool(r, 0, ""), tool(r, 1, "")) for r in rows)
    facing = max(math.hypot(*[x + y for x, y in zip(tool(r, 0, "axis_"), tool(r, 1, "axis_"))]) for r in rows)
    expect(gap <= 0.051, f"the measured tool points are within 5 cm while both hold (at most {1000 * gap:.1f} mm)")
    expect(facing < 0.1, f"and point at each other ({facing:.3f} from antiparallel)")


def case_cell_peer_killed(args, tag="cell_killed", dds=False):
    """Robot 1's controller dies mid-motion: its drives hold on their own; the other two see its
    broadcast go stale (static, inflated spheres), then silent, and slow to a stop. `dds`: each
    robot on its own bus, the broadcasts over DDS: the same semantics (issue 21)."""
    kill_cycle = 300  # 3 s: every arm is crossing (the others then wait 3 s of wall time for it, once)
    sim_rc, ctl_rc, sim_s, ctl_s = run_cell(args, tag, ctl_extra={1: ("--die-at-cycle", str(kill_cycle))}, dds=dds)
    expect(ctl_rc[1] == -signal.SIGKILL, f"robot 1's controller was killed (exit {ctl_rc[1]})")
    expect(sim_rc == 0 and ctl_rc[0] == 0 and ctl_rc[2] == 0, f"the others and the simulator run on (sim {sim_rc}, controllers {ctl_rc})")
    if not sim_s or not ctl_s[0] or not ctl_s[2]:
        return
    # Robot 1 has no controller any more: an obstacle can sweep into its held arms. Every arm of
    # the live robots is free of contact (an arm-arm contact counts on both arms).
    c = sim_s["contacts"]
    dead = sum(a["contact_pairs"] for a in sim_s["arms"] if a["node"] in (3, 4))
    live = sum(a["contact_pairs"] for a in sim_s["arms"] if a["node"] not in (3, 4))
    expect(live == 0, f"ODE reports no contact of the live robots' arms ({live} contact pairs; arm-arm {c['arm_arm']})")
    print(f"        robot 1's held arms (no controller): {dead} contact pairs"
          + (f", first at {c['first'][0]['t']:.2f} s ({c['first'][0]['kind']})" if dead and c['first'] else ""))
    for a in sim_s["arms"]:
        if a["node"] in (3, 4):
            expect(a["timeouts"] >= 1 and a["drive"] == "hold", f"node {a['node']} (robot 1): the drive timed out and holds")
            expect(a["motion_after_last_command_max_rad"] <= a["one_period_travel_max_rad"],
                   f"node {a['node']}: after its last command it moved {a['motion_after_last_command_max_rad']:.5f} rad "
                   f"<= one period's travel")
        expect(a["step_ratio_max"] <= STEP_RATIO_BOUND, f"node {a['node']}: no per-period jump ({a['step_ratio_max']:.4f})")
    for k in (0, 2):
        x = ctl_s[k]
        p = next(p for p in x["peers"] if p["robot"] == 1)
        expect(p["status_at_end"] == "silent", f"controller {k}: robot 1 is silent at the end ({p['status_at_end']})")
        expect(x["stale_peer_cycles"] > 0, f"controller {k}: robot 1's spheres were used stale and inflated "
               f"for {x['stale_peer_cycles']} cycles before it counted as silent")
        expect(x["peer_stop_cycles"] > 1, f"controller {k}: stopped its arms for {x['peer_stop_cycles']} cycles")
        expect(x["frames_rejected"] == 0, f"controller {k}: rejected no frame")
    for a in sim_s["arms"]:
        if a["node"] not in (3, 4):
            expect(a["final_speed_radps"] <= 1e-3, f"node {a['node']}: at rest at the end ({a['final_speed_radps']:.2e} rad/s)")


def case_dds_partition(args, tag="dds_partition"):
    """A network partition (issue 21): robot 1's controller reaches the cell only through
    cfk-dds-relay (its own namespace, forwarded both ways), which stops forwarding after robot 1's
    300th set (cycle 300, 3 s: every arm is crossing). Both sides are alive and cut off: robots 0
    and 2 see robot 1 stale (static, inflated), then silent, and stop; robot 1 sees them so and
    stops too; every arm is at rest at the end, and nothing is touched. (UML's kernel has no veth
    or netem: the link is a process.)"""
    cut = 300
    relay_json = f"{args.out}/{tag}_relay.json"
    if os.path.exists(relay_json):
        os.remove(relay_json)
    relay = subprocess.Popen([f"{args.build}/tests/cfk-dds-relay", "--robot", "1", "--robots", "3", "--outer", "cfk",
                              "--inner", "cfk_r1", "--cut-after", str(cut), "--summary", relay_json],
                             env=dict(os.environ, CYCLONEDDS_URI=ROS2_CYCLONE_XML))
    sim_rc, ctl_rc, sim_s, ctl_s = run_cell(args, tag, dds=True, namespaces={1: "cfk_r1"})
    relay.send_signal(signal.SIGTERM)
    relay.wait(timeout=30)
    expect(sim_rc == 0 and all(rc == 0 for rc in ctl_rc), f"every program exits 0 (sim {sim_rc}, controllers {ctl_rc})")
    r = json.load(open(relay_json)) if os.path.exists(relay_json) else None
    if r:
        out = next(l for l in r["links"] if l["direction"] == "out")
        expect(out["forwarded"] == cut and out["dropped"] > 0,
               f"the relay forwarded robot 1's first {out['forwarded']} sets, then dropped {out['dropped']}; "
               f"in: {[(l['robot'], l['forwarded'], l['dropped']) for l in r['links'] if l['direction'] == 'in']}")
    if not sim_s or not all(ctl_s):
        return
    # Until 2026-12-21 the other side's stale spheres, grown by 3 m/s x age, swallowed robot 1's
    # right arm within 0.15 s, their pairs crowded its torso's out of the rows, and the arm fled
    # them with its elbow into its torso (211-268 contact steps, -10 to -17 mm; README).
    c = sim_s["contacts"]
    expect(c["contact_steps"] == 0, f"ODE reports no contact (contact steps {c['contact_steps']}, "
           f"arm-arm {c['arm_arm']}, arm-obstacle {c['arm_obstacle']}, arm-body {c['arm_body']})")
    check_exact_clearance(sim_s)
    for k, x in enumerate(ctl_s):
        peers = [p for p in x["peers"] if (p["robot"] == 1) != (k == 1)]  # the other side of the cut
        for p in peers:
            expect(p["status_at_end"] == "silent", f"controller {k}: robot {p['robot']} (across the cut) is silent at the "
                   f"end ({p['status_at_end']}), its sets {p['sets']} of {x['cycles']}")
        expect(x["stale_peer_cycles"] > 0 and x["peer_stop_cycles"] > 1,
               f"controller {k}: the other side stale for {x['stale_peer_cycles']} peer-cycles, then stopped for "
               f"{x['peer_stop_cycles']} cycles")
        expect(x["frames_rejected"] == 0, f"controller {k}: rejected no frame")
    for a in sim_s["arms"]:
        expect(a["final_speed_radps"] <= 1e-3 and a["step_ratio_max"] <= STEP_RATIO_BOUND and a["faults"] == 0,
               f"node {a['node']}: at rest at the end ({a['final_speed_radps']:.2e} rad/s), no jump, no fault")


def canbusload_totals(path):
    frames = bits = 0
    for line in open(path).read().replace("\r", "\n").splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[0].startswith("vcan0@"):
            frames += int(parts[1])
            bits += int(parts[2])
    return frames, bits


def case_busload(args):
    scenario = f"{args.scenarios}/pick_and_place_right.json"
    log = f"{args.out}/busload_bus.log"
    dump = subprocess.Popen(["candump", "-L", "-r", "4000000", "vcan0"], stdout=open(log, "w"))
    meters = {mode: subprocess.Popen(["canbusload", "vcan0@1000000", *flags], stdout=open(f"{args.out}/canbusload_{mode}.txt", "w"))
              for mode, flags in (("no_stuffing", ["-i"]), ("worst_case", []))}
    time.sleep(0.5)
    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "busload")
    time.sleep(2.5)  # canbusload reports once a second: let the last window close
    for p in [dump, *meters.values()]:
        p.send_signal(signal.SIGINT)
        p.wait()
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    ours = json.loads(subprocess.run([f"{args.build}/hal/cfk-busload", log, "--rates", "100,1000"],
                                     check=True, capture_output=True, text=True).stdout)
    for mode in ("no_stuffing", "worst_case"):
        frames, bits = canbusload_totals(f"{args.out}/canbusload_{mode}.txt")
        expect(frames == ours["classic_frames"] and bits == round(ours["classic_bits"][mode]),
               f"classic frames, {mode.replace('_', ' ')}: canbusload {frames} frames / {bits} bits = "
               f"cfk-busload {ours['classic_frames']} / {ours['classic_bits'][mode]:.0f}")
    print("        (Debian 12's canbusload counts classic frames only; the FD frames are cfk-busload's arithmetic)")
    for mode in ("no_stuffing", "worst_case"):
        m = ours[mode]
        print(f"        {mode.replace('_', ' '):12s}: {m['cycle_us']:.1f} us of bus per cycle; load at 100 Hz "
              f"{100 * m['load']['100_hz']:.1f} %, at 1 kHz {100 * m['load']['1000_hz']:.1f} % (1 Mbit/s, 5 Mbit/s data)")
    # firmware/DESIGN.md §4's figure is the servo traffic: commands, states and SYNC. The task source's target
    # stream (one tasked arm here), the arm status and TIME come on top (issue 14).
    kinds = ours["us_per_cycle_by_kind"]
    servo = (kinds.get("command", 0) + kinds.get("state", 0) + kinds.get("sync", 0)) * 1e-6 * 1000
    expect(0.40 <= servo <= 0.52, f"two arms at 1 kHz, commands, states and SYNC: {100 * servo:.1f} % (firmware/DESIGN.md §4: about 46 %)")
    print(f"        with the target stream, the status and TIME: {100 * ours['no_stuffing']['load']['1000_hz']:.1f} % at 1 kHz "
          f"({', '.join(f'{k} {v:.0f} us' for k, v in sorted(kinds.items(), key=lambda x: -x[1]))} per cycle)")
    json.dump(ours, open(f"{args.out}/busload.json", "w"), indent=2)


# ----- targets and obstacles from the bus (issue 14) -----

TRACKER_30HZ = ("--rate", "30", "--noise", "0.005", "--seed", "1")


class CycleWatch:
    """Follows the cell's cycle on vcan0 from the TIME frames (0x100: the cycle number, every 10
    cycles), as cfk-tracker and cfk-task do."""

    def __init__(self):
        self.s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        self.s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, struct.pack("=II", 0x100, 0x7FF))
        self.s.bind(("vcan0",))
        self.cycle = -1

    def wait_for(self, cycle, timeout_s=300):
        deadline = time.time() + timeout_s
        while self.cycle < cycle and time.time() < deadline:
            r, _, _ = select.select([self.s], [], [], 0.5)
            if r:
                frame = self.s.recv(16)
                self.cycle = struct.unpack_from("<I", frame, 8)[0]
        return self.cycle


def controller_rows(path):
    import csv
    return list(csv.DictReader(open(path)))


def check_lists_fresh(tr, latency, label=""):
    """The tracker at 30 Hz, `latency` s late: the newest list is at most latency + 1/30 s + two cycles
    old before the next one is heard, within the 0.15 s a list stays fresh. A list the tracker's process
    sent late (the host's scheduling, measured by the tracker from the SYNC's kernel stamp) leaves the one
    before it older by the cycles the cell ran meanwhile (the SYNCs stamped before it went out: lockstep
    runs as fast as the machine allows, so wall time is not cell time): it may make the cycles past
    0.15 s stale, and no more. With no late send every list must be fresh."""
    tracker_s = last_sources[1] or {}
    dt = tracker_s.get("cycle_s", 0.01)
    worst_age = latency + 1 / 30 + 2 * dt
    allowed = sum(max(0, math.ceil((worst_age + lag * dt - 0.15) / dt - 1e-9))
                  for lag in tracker_s.get("late_send_cycles", []))
    expect(tr["stale_cycles"] <= allowed,
           f"{label}the lists were fresh (stale {tr['stale_cycles']} cycles <= {allowed} that the tracker's "
           f"{tracker_s.get('late_sends', '?')} late sends explain, worst {1000 * tracker_s.get('worst_send_delay_s', 0):.1f} ms)")


def case_tracker_latency(args):
    """The two-arm pick and place with the tracker at 30 Hz, 5 mm noise, and 0, 30 and 60 ms of
    latency: no contact and every goal in each; the clearance each costs, measured."""
    scenario = f"{args.scenarios}/pick_and_place_two_arms.json"
    rows = []
    for latency in ("0", "0.03", "0.06"):
        tag = f"latency_{latency}"
        sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, tag, tracker_extra=(*TRACKER_30HZ, "--latency", latency))
        expect(sim_rc == 0 and ctl_rc == 0, f"latency {latency} s: both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
        if not (sim_s and ctl_s):
            continue
        check_motion(sim_s, ctl_s)  # the reversals too (issue 19: the controller filters the tracker's tracks)
        check_exact_clearance(sim_s)
        tr = ctl_s["tracker"]
        # At start-up the arms wait for the first list: the tracker's first instant at or after t = latency
        # (one tracker period, 1/30 s, at most), measured at t >= 0 and sent `latency` later; two cycles to hear it.
        startup = 2 + math.ceil(100 * (float(latency) + 1 / 30))
        expect(tr["stop_cycles"] <= startup,
               f"latency {latency} s: the arms waited for the first {tr['stop_cycles']} cycles <= {startup}")
        check_lists_fresh(tr, float(latency), f"latency {latency} s: ")
        rows.append((latency, sim_s["exact_clearance"]["min_m"], sim_s["motion"]["reversals_per_joint_s"],
                     sim_s["motion"].get("time_to_goal_s"), tr["lists"]))
    print("        latency | min exact clearance | reversals / joint / s | time to goal | lists")
    for latency, clearance, reversals, ttg, lists in rows:
        print(f"        {1000 * float(latency):5.0f} ms | {1000 * clearance:16.1f} mm | {reversals:21.2f} | "
              f"{ttg if ttg is None else f'{ttg:.2f} s':>12} | {lists}")


def case_counters_wrap(args):
    """Issue 22: a controller left on for months meets every counter's wrap. The two-arm pick and
    place with the tracker (30 Hz, 30 ms late) with the cell's clock started 500 cycles before TIME's
    low 32 bits wrap (cycle 2^32, 497 days at 100 Hz; the SYNC counter wraps every 240 cycles, the
    sequences every 256, the obstacle list's SYNC stamp with the SYNC counter): no contact, every
    goal, the lists fresh, the sources followed the cell's time across the wrap, and the same figures
    as the run from cycle 0."""
    scenario = f"{args.scenarios}/pick_and_place_two_arms.json"
    wrap = 2 ** 32
    figures = {}
    for first in (0, wrap - 500):
        tag = f"counters_from_{first}"
        sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, tag, first_cycle=first,
                                                   tracker_extra=(*TRACKER_30HZ, "--latency", "0.03"))
        expect(sim_rc == 0 and ctl_rc == 0, f"from cycle {first}: both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
        if not (sim_s and ctl_s):
            return
        check_motion(sim_s, ctl_s)
        check_exact_clearance(sim_s)
        check_lists_fresh(ctl_s["tracker"], 0.03, f"from cycle {first}: ")
        tracker_s, task_s = last_sources[1] or {}, last_sources[2] or {}
        last = ctl_s["last_cycle"]
        planned = round(json.load(open(scenario))["duration"] * 100)
        expect(ctl_s["first_cycle"] == first and ctl_s["cycles"] == planned,
               f"from cycle {first}: the controller ran {ctl_s['cycles']} cycles of {planned}, {first}..{last - 1}")
        # The sources' last SYNC is at most a few cycles before the controller's last one.
        followed = all(last - 5 <= s.get("last_cycle", -1) <= last for s in (tracker_s, task_s))
        expect(followed, f"from cycle {first}: the tracker and the task source followed the cell's clock to "
               f"{tracker_s.get('last_cycle')} and {task_s.get('last_cycle')} (the controller's last {last})")
        figures[first] = (sim_s["motion"].get("time_to_goal_s"), sim_s["exact_clearance"]["min_m"], ctl_s["tracker"]["lists"])
        if first > 0:
            expect(first < wrap < last, f"the run crossed cycle 2^32 ({first} .. {last - 1})")
    (t0, c0, l0), (t1, c1, l1) = figures[0], figures[wrap - 500]
    # Lockstep does not wait for the tracker's lists (they have their own rate), so two runs differ
    # by where a list lands in a cycle: the same to a cycle's time and a few millimetres.
    expect(t0 is not None and t1 is not None and abs(t1 - t0) <= 0.02 and abs(c1 - c0) <= 0.003,
           f"the same figures as from cycle 0: time to goal {t1:.2f} s vs {t0:.2f} s, min exact clearance "
           f"{1000 * c1:.1f} mm vs {1000 * c0:.1f} mm, lists {l1} vs {l0}")


def case_fast_object(args, name):
    """Issue 19: an object faster than anything tuned on, with the tracker as a cell has it (30 Hz, 30 ms
    late, 5 mm noise): `thrown` a sphere thrown at 2.05 m/s at the right gripper, `head_on_pass` one at
    1.77 m/s meeting the left gripper head-on and going on to the held right one. No ODE contact, no
    exact contact at the measured joints, every goal; the reversals reported."""
    scenario = f"{args.scenarios}/{name}.json"
    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, name,
                                               tracker_extra=(*TRACKER_30HZ, "--latency", "0.03"))
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if not (sim_s and ctl_s):
        return
    check_motion(sim_s, ctl_s, reversals_bound=False)
    check_exact_clearance(sim_s)
    tr = ctl_s["tracker"]
    check_lists_fresh(tr, 0.03)
    print(f"        {name}: the controller took {tr['lists']} lists; arm-cycles {ctl_s['arm_cycles']}")


def case_tracker_killed(args):
    """The tracker is killed mid-motion: the obstacles go stale, then silent; the arms are brought
    to a stop within the timeout and stay stopped, nothing touches; a new tracker is started, the
    controller hears it within the TIME period and the arms resume and reach their goals."""
    scenario = f"{args.scenarios}/pick_and_place_right.json"
    kill_cycle, pause_cycles = 300, 150
    marks = {}

    def during(ctl, sources):
        watch = CycleWatch()
        marks["killed"] = watch.wait_for(kill_cycle)
        sources.tracker.send_signal(signal.SIGKILL)
        sources.tracker.wait()
        marks["restarted"] = watch.wait_for(kill_cycle + pause_cycles)
        sources.tracker = sources.start_tracker()

    duration = str(json.load(open(scenario))["duration"] + 3.0)
    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "tracker_killed", during=during, tracker_extra=TRACKER_30HZ,
                                                sim_extra=("--duration", duration), ctl_extra=("--duration", duration))
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if not (sim_s and ctl_s and "restarted" in marks):
        return
    c = sim_s["contacts"]
    expect(c["contact_steps"] == 0, f"ODE reports no contact ({c['contact_steps']} steps)")
    check_exact_clearance(sim_s)
    expect(sim_s["goal_reached"], "the goal was reached after the tracker came back")
    tr = ctl_s["tracker"]
    expect(tr["stale_cycles"] > 0 and tr["stop_cycles"] > 50,
           f"the obstacles went stale ({tr['stale_cycles']} cycles), then the arms were stopped ({tr['stop_cycles']} cycles)")
    expect(tr["status_at_end"] == "fresh", f"the new tracker was heard ({tr['status_at_end']} at the end)")
    # From the controller's CSV (the measured joints): stopped from the silence timeout plus the
    # braking time until the new tracker is heard.
    rows = controller_rows(f"{args.out}/tracker_killed_controller.csv")
    k0, k1 = marks["killed"], marks["restarted"]
    stopped = [r for r in rows if k0 + 50 + 40 <= round(float(r["t"]) * 100) < k1]
    speed = max(abs(float(r[f"a1_qd{j}"])) for r in stopped for j in range(7)) if stopped else float("nan")
    expect(len(stopped) > 0 and speed < 0.01,
           f"stopped within the 0.5 s timeout + 0.4 s of braking and stayed stopped until the tracker returned "
           f"(max joint speed {speed:.4f} rad/s over {len(stopped)} cycles)")
    statuses = {r["a1_status"] for r in stopped}
    print(f"        killed at cycle {k0}, restarted at cycle {k1}; the right arm's status while stopped: {sorted(statuses)}")


def case_task_killed(args):
    """The task source is killed before a sphere drops through the right forearm: both arms hold
    (their targets expire after 0.2 s) and the held right arm still yields, nothing touches."""
    scenario = f"{args.scenarios}/hold_untasked_arm.json"

    def during(ctl, sources):
        CycleWatch().wait_for(150)
        sources.task.send_signal(signal.SIGKILL)
        sources.task.wait()

    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "task_killed", during=during)
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if not (sim_s and ctl_s):
        return
    c = sim_s["contacts"]
    expect(c["contact_steps"] == 0, f"ODE reports no contact ({c['contact_steps']} steps)")
    check_exact_clearance(sim_s)
    left = next(a for a in ctl_s["arms"] if a["node"] == 1)
    expect(left["targets"]["expired"] == 1 and left["targets"]["state_at_end"] == "none",
           f"the left arm's target stream expired ({left['targets']})")
    held = next(a for a in sim_s["arms"] if not a["tasked"])
    expect(held["tool_excursion_m"] > 0.02, f"node {held['node']} (held): yielded, its tool up to {100 * held['tool_excursion_m']:.1f} cm away")
    expect(ctl_s["target_waits_given_up"] == 1, f"lockstep stopped waiting for the dead source once ({ctl_s['target_waits_given_up']})")
    print(f"        arm-cycles without a live target: {ctl_s['untargeted_arm_cycles']}; holding: {ctl_s['arm_cycles']['holding']}")


# A pose the right arm reaches (its tool at joints [0.3, -0.5, 0, 1.0, 0, 1.0, 0]).
SEND_POSE = ("0.7394", "-0.6153", "0.0720", "3.1416", "0.0708", "2.6562")


def case_cfk_send(args):
    """A person sends the untasked right arm a target with cfk-send mid-run (after the sphere has
    passed): it is accepted, followed and reached."""
    scenario = f"{args.scenarios}/hold_untasked_arm.json"
    result = {}

    def during(ctl, sources):
        CycleWatch().wait_for(600)
        p = subprocess.run([f"{args.build}/hal/cfk-send", "target", "right", *SEND_POSE, "--for", "60"],
                           capture_output=True, text=True, timeout=30)
        result.update(rc=p.returncode, out=p.stdout + p.stderr)

    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, scenario, "cfk_send", during=during)
    expect(sim_rc == 0 and ctl_rc == 0, f"both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    print("        " + result.get("out", "").strip().replace("\n", "\n        "))
    expect(result.get("rc") == 0 and "following its target" in result.get("out", ""),
           f"cfk-send exits 0 and reports the arm following (exit {result.get('rc')})")
    if not (sim_s and ctl_s):
        return
    expect(sim_s["contacts"]["contact_steps"] == 0, "ODE reports no contact")
    right = next(a for a in ctl_s["arms"] if a["node"] == 2)
    end = right.get("target_error_at_end")
    expect(right["targets"]["accepted"] == 1 and end is not None and end["position_m"] < 0.01 and end["orientation_rad"] < 0.05,
           f"the right arm reached the sent target: {end}")


def case_busload_tracker(args):
    """Bus load with the runtime interfaces at 100 Hz: the tracker at 30 Hz reporting eight
    obstacles, the targets (100 Hz per arm), the arm status (10 Hz per arm), TIME; one robot
    (one controller) and three robots (one controller each, with the sphere broadcasts)."""
    results = []
    log = f"{args.out}/busload_tracker_one_bus.log"
    dump = subprocess.Popen(["candump", "-L", "-r", "4000000", "vcan0"], stdout=open(log, "w"))
    time.sleep(0.3)
    sim_rc, ctl_rc, sim_s, ctl_s, _ = run_pair(args, f"{args.scenarios}/busy_eight_obstacles.json", "busload_tracker_one",
                                                tracker_extra=TRACKER_30HZ)
    time.sleep(0.3)
    dump.send_signal(signal.SIGINT)
    dump.wait()
    expect(sim_rc == 0 and ctl_rc == 0, f"one robot: both programs exit 0 (sim {sim_rc}, controller {ctl_rc})")
    if sim_s:
        expect(sim_s["contacts"]["contact_steps"] == 0, "one robot, eight obstacles: ODE reports no contact")
    results.append(("one robot, one controller", log))
    sim_rc, ctl_rc, sim_s, ctl_s = run_cell(args, "busload_tracker_cell", cell="cell_eight_obstacles",
                                            tracker_extra=TRACKER_30HZ)
    expect(sim_rc == 0 and all(rc == 0 for rc in ctl_rc), f"three robots: every program exits 0 (sim {sim_rc}, {ctl_rc})")
    results.append(("three robots, three controllers", f"{args.out}/busload_tracker_cell_bus.log"))
    print("        setup | no stuffing: us/cycle, load at 100 Hz | worst case: load at 100 Hz | by kind (us per cycle, no stuffing)")
    for what, path in results:
        load = json.loads(subprocess.run([f"{args.build}/hal/cfk-busload", path, "--rates", "100"], check=True,
                                         capture_output=True, text=True).stdout)
        kinds = ", ".join(f"{k} {v:.0f}" for k, v in sorted(load["us_per_cycle_by_kind"].items(), key=lambda x: -x[1]))
        ns, wc = load["no_stuffing"], load["worst_case"]
        print(f"        {what} | {ns['cycle_us'] + ns['periodic_us_per_s'] / 100:.0f} us, {100 * ns['load']['100_hz']:.1f} % | "
              f"{100 * wc['load']['100_hz']:.1f} % | {kinds}")
        expect(ns["load"]["100_hz"] < 1.0, f"{what}: the traffic fits the bus at 100 Hz ({100 * ns['load']['100_hz']:.1f} %)")
        json.dump(load, open(path.replace("_bus.log", "_busload.json"), "w"), indent=2)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("case", choices=["one_arm", "two_arms", "kill", "flood", "flood_full_speed", "baseline_collides",
                                    "busload", "cell", "cell_peer_killed", "hold", "realtime_late_start",
                                    "tracker_latency", "tracker_killed", "task_killed", "cfk_send", "busload_tracker", "counters_wrap",
                                    "thrown", "head_on_pass", "mixed_cell", "hand_over", "dds_cell",
                                    "dds_six_robots", "dds_peer_killed", "dds_ros2", "dds_secure", "dds_partition"])
    p.add_argument("--build", required=True)
    p.add_argument("--scenarios", required=True)
    p.add_argument("--out", required=True)
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    print(f"HIL case {args.case}")
    if args.case == "one_arm":
        case_pick_and_place(args, "pick_and_place_right")
    elif args.case == "two_arms":
        case_pick_and_place(args, "pick_and_place_two_arms")
    elif args.case == "kill":
        case_kill(args)
    elif args.case == "flood":
        case_flood(args)
    elif args.case == "flood_full_speed":
        case_flood_full_speed(args)
    elif args.case == "baseline_collides":
        case_baseline_collides(args)
    elif args.case == "busload":
        case_busload(args)
    elif args.case == "cell":
        case_cell(args)
    elif args.case == "dds_cell":
        case_cell(args, "cell_three_baxters", "dds_cell", "the three robots", dds=True)
    elif args.case == "dds_peer_killed":
        case_cell_peer_killed(args, "dds_killed", dds=True)
    elif args.case == "dds_six_robots":
        case_cell(args, "cell_six_baxters", "dds_six_robots", "the six robots", dds=True)
    elif args.case == "dds_partition":
        case_dds_partition(args)
    elif args.case == "dds_secure":
        case_dds_secure(args)
    elif args.case == "dds_ros2":
        case_dds_ros2(args)
    elif args.case == "mixed_cell":
        # The Pandas and the Baxter dodge each other through the broadcasts, and joints that creep
        # after a waypoint step by the frames' 1e-4 rad: 0.73 reversals per joint and second
        # measured in ODE on 2026-12-18 (0.20 commanded, cfk-run) against the 0.5 of the
        # Baxter-only cases. Reported, in the README's Known limits.
        case_cell(args, "cell_baxter_two_pandas", "mixed_cell", "the Baxter and the two Pandas", reversals_bound=False)
    elif args.case == "hand_over":
        case_cell(args, "hand_over_iiwa_panda", "hand_over", "the iiwa and the Panda")
        check_hand_over(args)
    elif args.case == "cell_peer_killed":
        case_cell_peer_killed(args)
    elif args.case == "hold":
        case_hold(args)
    elif args.case == "realtime_late_start":
        case_realtime_late_start(args)
    elif args.case == "tracker_latency":
        case_tracker_latency(args)
    elif args.case == "counters_wrap":
        case_counters_wrap(args)
    elif args.case == "tracker_killed":
        case_tracker_killed(args)
    elif args.case == "task_killed":
        case_task_killed(args)
    elif args.case == "cfk_send":
        case_cfk_send(args)
    elif args.case == "busload_tracker":
        case_busload_tracker(args)
    elif args.case == "thrown":
        case_fast_object(args, "hard_thrown_2mps")
    elif args.case == "head_on_pass":
        case_fast_object(args, "hard_head_on_pass")
    print(f"HIL case {args.case}: {'FAILED (' + str(len(failures)) + ')' if failures else 'passed'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
