#!/usr/bin/python3
"""tools/bench hard: the project's own hard cases (host_sim/scenarios/hard_*.json: faster, closer,
several at once, arms crossing, a sphere in the way, held arms struck, two robots reaching for
the same place), each through cfk-run (kinematic plant) for the cfk planner, the paper's planner
and the run without avoidance, with the motion figures against the latter.

    bench_hard.py CFK_RUN SCENARIO_DIR JSON_OUT
"""
import glob
import json
import os
import subprocess
import sys


def run(cfk_run, scenario, planner):
    p = subprocess.run([cfk_run, scenario, "--planner", planner], capture_output=True, text=True)
    if p.returncode not in (0, 1):  # 1: a target was refused (said on stderr); the summary is still there
        sys.exit(f"bench_hard: cfk-run failed on {scenario}: {p.stderr}")
    return json.loads(p.stdout)


def ratio(a, b):
    return a / b if b else None


def main():
    cfk_run, scenarios, out = sys.argv[1:4]
    rows = []
    for path in sorted(glob.glob(f"{scenarios}/hard_*.json")):
        name = os.path.basename(path)[:-len(".json")]
        results = {p: run(cfk_run, path, p) for p in ("cfk", "paper", "none")}
        ref = results["none"]["motion"]
        for planner, s in results.items():
            m = s["motion"]
            held = [a["tool_excursion_m"] for a in s["arms"] if not a["tasked"]]
            rows.append({"scenario": name, "planner": planner, "contact_cycles": s["exact_contact_cycles"], "cycles": s["cycles"],
                         "min_clearance_m": s["min_clearance_m"], "goal": s["goal_reached"], "motion": m,
                         "travel_ratio": ratio(m["travel_rad"], ref["travel_rad"]),
                         "time_to_goal_ratio": ratio(m["time_to_goal_s"] or 0, ref["time_to_goal_s"] or 0) if m["time_to_goal_s"] else None,
                         "held_excursion_m": max(held) if held else None,
                         "held_back_m": max([a["tool_offset_end_m"] for a in s["arms"] if not a["tasked"]], default=None),
                         "cycle_us": s["cycle_us"]})
    fmt = lambda v, f: "—" if v is None else format(v, f)
    print("| case | planner | contact cycles | min exact clearance m | goal | reversals / joint / s | RMS jerk rad/s^3 | travel rad | "
          "travel / none | time to goal s | held arm: yielded / back m | cycle us mean / max |")
    print("|---|---|---:|---:|---|---:|---:|---:|---:|---:|---|---|")
    for r in rows:
        m = r["motion"]
        held = "—" if r["held_excursion_m"] is None else f"{r['held_excursion_m']:.3f} / {r['held_back_m']:.4f}"
        print(f"| {r['scenario'][len('hard_'):]} | {r['planner']} | {r['contact_cycles']} / {r['cycles']} | {r['min_clearance_m']:.3f} | "
              f"{'yes' if r['goal'] else 'no'} | {m['reversals_per_joint_s']:.2f} | {m['jerk_rms_radps3']:.1f} | {m['travel_rad']:.2f} | "
              f"{fmt(r['travel_ratio'], '.2f')} | {fmt(m['time_to_goal_s'], '.2f')} | {held} | {r['cycle_us']['mean']:.0f} / {r['cycle_us']['max']:.0f} |")
    with open(out, "w") as f:
        json.dump(rows, f, indent=2)
    print(f"\nJSON written to {out}")


if __name__ == "__main__":
    main()
