#!/usr/bin/python3
"""The paper's Table I: every environment with its N, T, tau = 5 s and one sphere per link, for
the paper's planner and cfk's, through cfk-run (kinematic plant). Cycle time is the wall-clock
time of one Controller::step for all arms (the paper's "processing time for a solution (all
arms)"), on one core. Usage: bench_table1.py CFK_RUN JSON_OUT"""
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
        for planner in ("paper", "cfk"):
            summary = json.loads(subprocess.run([run, f"host_sim/scenarios/{scenario}.json", "--planner", planner],
                                                check=True, capture_output=True, text=True).stdout)
            c = summary["cycle_us"]
            results.append({"scenario": scenario, "dof": dof, "environment": env, "spheres": spheres, "T": T, "N": N,
                            "planner": planner, "mean_ms": c["mean"] / 1e3, "p99_ms": c["p99"] / 1e3, "max_ms": c["max"] / 1e3,
                            "paper_ms": paper_ms, "speedup": paper_ms / (c["mean"] / 1e3),
                            "collisions": summary["collisions"], "exact_contact_cycles": summary["exact_contact_cycles"],
                            "goal_reached": summary["goal_reached"], "cycles": summary["cycles"]})
    print(f"Table I, one core of {cpu()}; tau = 5 s, one sphere per link (paper set), kinematic plant at 100 Hz")
    print()
    print("| DOF | environment | spheres | T | N | planner | mean ms | p99 ms | max ms | paper ms | paper / mean | contact cycles | goal |")
    print("|---:|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---|")
    for r in results:
        print(f"| {r['dof']} | {r['environment']} | {r['spheres']} | {r['T']} | {r['N']} | {r['planner']} | {r['mean_ms']:.3f} | "
              f"{r['p99_ms']:.3f} | {r['max_ms']:.3f} | {r['paper_ms']} | {r['speedup']:.0f}x | {r['exact_contact_cycles']} / {r['cycles']} | "
              f"{'yes' if r['goal_reached'] else 'no'} |")
    with open(out, "w") as f:
        json.dump({"cpu": cpu(), "rows": results}, f, indent=2)
    print(f"\nJSON written to {out}")


if __name__ == "__main__":
    main()
