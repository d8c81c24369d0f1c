#!/usr/bin/python3
"""tools/bench cycles: deterministic instruction counts of Controller::step for every Table I
environment (recorded whole by cfk-record-workload), both planners:
  host   callgrind (x86-64), one dump per cycle (cfk-cycle-count brackets each step)
  M7     the Cortex-M7 image under qemu-system-arm -icount shift=0: SysTick ticks per cycle times
         the instructions per tick the image calibrates (a loop of known length)
and what the M7 figure means on a 480 MHz STM32H7-class part, assuming one instruction per clock
(an estimate: the M7 is dual-issue, but flash wait states and FPU latencies work the other way).

    bench_cycles.py HOST_BUILD M7_BUILD OUT.json
"""
import concurrent.futures
import glob
import json
import os
import re
import subprocess
import sys
import tempfile
import time

PAPER_MS = {"1arm_1obstacle": 2.01, "2arms": 5.66, "2arms_1obstacle": 9.12, "2arms_2obstacles": 12.4,
            "2arms_3obstacles": 19.2, "2baxters": 20.4, "3baxters": 45.0, "2arms_3obstacles_evasion": None}
LABEL = {"1arm_1obstacle": (7, "one arm + 1 obstacle"), "2arms": (14, "both arms"),
         "2arms_1obstacle": (14, "both arms + 1 obstacle"), "2arms_2obstacles": (14, "both arms + 2 obstacles"),
         "2arms_3obstacles": (14, "both arms + 3 obstacles"), "2baxters": (28, "two Baxters"), "3baxters": (42, "three Baxters"),
         "2arms_3obstacles_evasion": (14, "both arms + 3 obstacles, evading")}
CLOCK_HZ = 480e6


def callgrind(program, workload):
    with tempfile.TemporaryDirectory() as d:
        subprocess.run(["valgrind", "--tool=callgrind", "--collect-atstart=no", "--dump-instr=no", "--dump-line=no",
                        f"--callgrind-out-file={d}/cg.out", program, workload],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        counts = []
        for path in sorted(glob.glob(f"{d}/cg.out.*"), key=lambda p: int(p.rsplit(".", 1)[1])):
            m = re.search(r"^summary: (\d+)", open(path).read(), re.M)
            counts.append(int(m.group(1)) if m else 0)
    return counts


def qemu(image):
    out = subprocess.run(["qemu-system-arm", "-machine", "mps2-an500", "-cpu", "cortex-m7", "-nographic", "-icount", "shift=0",
                          "-semihosting-config", "enable=on,target=native", "-kernel", image],
                         check=True, capture_output=True, text=True, timeout=3600).stdout
    cal = re.search(r"^calibrate (\d+) (\d+)", out, re.M)
    per_tick = int(cal.group(1)) / int(cal.group(2))
    ticks = [int(t) for t in re.findall(r"^cost \d+ (\d+)", out, re.M)]
    return [t * per_tick for t in ticks], per_tick


def stats(v):
    return {"mean": sum(v) / len(v), "max": max(v), "min": min(v), "n": len(v)}


def main():
    host, m7, out_path = sys.argv[1:4]
    # Every Table I environment, and the evasion row (hard_walk_in_and_throws: the rows cannot always hold).
    workloads = sorted(glob.glob(f"{host}/tests/workloads/table1_*.bin") + glob.glob(f"{host}/tests/workloads/evasion_*.bin"))
    if not workloads:
        sys.exit("bench_cycles: no recorded workloads (build the host target bench_workloads)")
    jobs = {}
    started = time.monotonic()
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        for w in workloads:
            stem = os.path.basename(w)[:-len(".bin")]
            kind, name = stem.split("_", 1)
            if kind == "evasion":  # evasion_ENV-PLANNER: the environment's evasion row
                env, planner = name.rsplit("-", 1)
                name = f"{env}_evasion-{planner}"
            jobs[name] = (pool.submit(callgrind, f"{host}/tests/cfk-cycle-count", w),
                          pool.submit(qemu, f"{m7}/tests/cfk-cycles-{stem}-m7.elf"))
        # Progress on stderr (stdout carries only the table): runs done, rate, time left.
        runs = [f for pair in jobs.values() for f in pair]
        for done, _ in enumerate(concurrent.futures.as_completed(runs), 1):
            elapsed = time.monotonic() - started
            left = elapsed / done * (len(runs) - done)
            print(f"bench cycles: {done} / {len(runs)} runs (callgrind and QEMU), {elapsed:.0f} s, about {left:.0f} s left",
                  file=sys.stderr, flush=True)
        rows = []
        for name, (cg, qm) in jobs.items():
            env, planner = name.rsplit("-", 1)
            h = stats(cg.result())
            m7_counts, per_tick = qm.result()
            m = stats(m7_counts)
            rows.append(dict(environment=env, planner=planner, dof=LABEL[env][0], label=LABEL[env][1], host=h, m7=m,
                             m7_instructions_per_tick=per_tick, m7_480mhz_max_ms=1e3 * m["max"] / CLOCK_HZ,
                             m7_480mhz_mean_ms=1e3 * m["mean"] / CLOCK_HZ, paper_ms=PAPER_MS[env]))
    order = list(LABEL)
    rows.sort(key=lambda r: (order.index(r["environment"]), r["planner"] != "paper"))
    print("| DOF | environment | planner | host instr. mean | host instr. max | M7 instr. mean | M7 instr. max | "
          "M7 max/min | est. 480 MHz mean ms | est. 480 MHz max ms | paper ms |")
    print("|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['dof']} | {r['label']} | {r['planner']} | {r['host']['mean'] / 1e6:.2f} M | {r['host']['max'] / 1e6:.2f} M | "
              f"{r['m7']['mean'] / 1e6:.2f} M | {r['m7']['max'] / 1e6:.2f} M | {r['m7']['max'] / max(r['m7']['min'], 1):.1f}x | "
              f"{r['m7_480mhz_mean_ms']:.2f} | {r['m7_480mhz_max_ms']:.2f} | {r['paper_ms'] or '—'} |")
    json.dump(rows, open(out_path, "w"), indent=2)
    print(f"(JSON: {out_path}; {rows[0]['m7']['n']} cycles per environment; M7 instructions = SysTick ticks x "
          f"{rows[0]['m7_instructions_per_tick']:.2f})")


if __name__ == "__main__":
    main()
