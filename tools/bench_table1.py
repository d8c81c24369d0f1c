#!/usr/bin/python3
"""The paper's Table I: every environment with its N, T and one sphere per link, for the paper's
planner and cfk's, through cfk-run (kinematic plant), and the run without avoidance as the
reference of the motion figures. Cycle time is the wall-clock time of one Controller::step for all
arms (the paper's "processing time for a solution (all arms)"), on one core. The paper's planner
runs with the scenario's tau = 5 s; the cfk planner with its own window (control::Parameters).
Usage: bench_table1.py CFK_RUN JSON_OUT"""
import json
import platform
import subprocess
import sys

ROWS = [  # scenario, DOF, environment, spheres, T, N, paper's ms (i7-7700HQ, one core)
    ("table1_1arm_1obstacle", 7, "one arm + 1 obstacle", 8, 2, 2, 2.01),
    ("table1_2arms", 14, "both arms", 14, 3, 2, 5.66),
    ("table1_2arms_1obstacle", 14, "both arms + 1 obstacle", 15, 3, 3, 9.12),
    ("table1_2arms_2obstacles", 14, "both arms + 2 obstacles", 16, 4, 3, 12.4),
    ("table1_2arms_3obstacles", 14, "both arms + 3 obstacles", 17, 4, 4, 19.2),
    ("table1_2baxters", 28, "two Baxters", 28, 3, 3, 20.4),
    ("table1_3baxters", 42, "three Baxters", 42, 4, 3, 45.0),
]


def cpu():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main():
    run, out = sys.argv[1], sys.argv[2]
    results = []
    for scenario, dof, env, spheres, T, N, paper_ms in ROWS:
        for planner in ("paper", "cfk", "none"):
            summary = json.loads(subprocess.run([run, f"host_sim/scenarios/{scenario}.json", "--planner", planner],
                                                check=True, capture_output=True, text=True).stdout)
            c = summary["cycle_us"]
            results.append({"scenario": scenario, "dof": dof, "environment": env, "spheres": spheres, "T": T, "N": N,
                            "planner": planner, "mean_ms": c["mean"] / 1e3, "p99_ms": c["p99"] / 1e3, "max_ms": c["max"] / 1e3,
                            "paper_ms": paper_ms, "speedup": paper_ms / (c["mean"] / 1e3),
                            "collisions": summary["collisions"], "exact_contact_cycles": summary["exact_contact_cycles"],
                            "goal_reached": summary["goal_reached"], "cycles": summary["cycles"], "motion": summary["motion"],
                            "max_tracking_error_m": summary["max_tracking_error_m"]})
    reference = {r["scenario"]: r["motion"] for r in results if r["planner"] == "none"}
    for r in results:
        ref = reference[r["scenario"]]
        r["jerk_ratio"] = r["motion"]["jerk_rms_radps3"] / ref["jerk_rms_radps3"] if ref["jerk_rms_radps3"] > 0 else None
        r["travel_ratio"] = r["motion"]["travel_rad"] / ref["travel_rad"] if ref["travel_rad"] > 0 else None
        t, t_ref = r["motion"]["time_to_goal_s"], ref["time_to_goal_s"]
        r["time_to_goal_ratio"] = t / t_ref if t is not None and t_ref else None
    print(f"Table I, one core of {cpu()}; one sphere per link (paper set), kinematic plant at 100 Hz")
    print()
    print("| DOF | environment | spheres | T | N | planner | mean ms | p99 ms | max ms | paper ms | paper / mean | contact cycles | goal |")
    print("|---:|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---|")
    for r in results:
        if r["planner"] == "none":
            continue
        print(f"| {r['dof']} | {r['environment']} | {r['spheres']} | {r['T']} | {r['N']} | {r['planner']} | {r['mean_ms']:.3f} | "
              f"{r['p99_ms']:.3f} | {r['max_ms']:.3f} | {r['paper_ms']} | {r['speedup']:.0f}x | {r['exact_contact_cycles']} / {r['cycles']} | "
              f"{'yes' if r['goal_reached'] else 'no'} |")
    print()
    print("Motion, against the run without avoidance ('none') of the same environment")
    print()
    print("| DOF | environment | planner | reversals / joint / s | RMS jerk rad/s^3 | jerk / none | travel rad | travel / none | "
          "time to goal s | time / none | tracking mm | contact cycles | goal |")
    print("|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    fmt = lambda v, f, unit="": "—" if v is None else format(v, f) + unit
    for r in results:
        m = r["motion"]
        print(f"| {r['dof']} | {r['environment']} | {r['planner']} | {m['reversals_per_joint_s']:.2f} | {m['jerk_rms_radps3']:.1f} | "
              f"{fmt(r['jerk_ratio'], '.1f', 'x')} | {m['travel_rad']:.2f} | {fmt(r['travel_ratio'], '.2f', 'x')} | {fmt(m['time_to_goal_s'], '.2f')} | "
              f"{fmt(r['time_to_goal_ratio'], '.2f', 'x')} | {1000 * r['max_tracking_error_m']:.2f} | {r['exact_contact_cycles']} / {r['cycles']} | {'yes' if r['goal_reached'] else 'no'} |")
    with open(out, "w") as f:
        json.dump({"cpu": cpu(), "rows": results}, f, indent=2)
    print(f"\nJSON written to {out}")


if __name__ == "__main__":
    main()
