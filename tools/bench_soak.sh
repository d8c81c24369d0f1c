#!/usr/bin/env bash
# tools/bench_soak.sh BUILD OUT CYCLES (inside tools/vcan-run): cfk-controller left on, in lockstep
# with cfk-sim (ODE), cfk-tracker and cfk-task on vcan0, for CYCLES cycles of the periodic soak
# scenario, with no log but the summaries and a progress line every CYCLES / 10 cycles (the cycle,
# resident memory, loop allocations). tools/bench soak reads OUT/controller.log and the summaries.
set -uo pipefail
build=$1 out=$2 cycles=$3
scenario=$(cd "$(dirname "$0")/.." && pwd)/host_sim/scenarios/soak_circling.json
mkdir -p "$out"
"$build/host_sim/cfk-config" "$scenario" --out "$out/config.json" || exit 1
duration=$(python3 -c "print($cycles / 100.0)")
"$build/host_sim/cfk-sim" "$scenario" --duration "$(python3 -c "print($duration + 1.0)")" --summary "$out/sim.json" &
sim=$!
"$build/host_sim/cfk-tracker" "$scenario" --summary "$out/tracker.json" &
tracker=$!
"$build/host_sim/cfk-task" "$scenario" --summary "$out/task.json" &
task=$!
"$build/hal/cfk-controller" "$out/config.json" --duration "$duration" --summary "$out/controller.json" \
  --progress $((cycles / 10)) 2>"$out/controller.log"
ctl=$?
wait $sim
simrc=$?
kill -INT $tracker $task 2>/dev/null
wait $tracker
trackerrc=$?
wait $task
taskrc=$?
cat "$out/controller.log" >&2
if [ $ctl -ne 0 ] || [ $simrc -ne 0 ] || [ $trackerrc -ne 0 ] || [ $taskrc -ne 0 ]; then
  echo "bench_soak: cfk-controller exited $ctl, cfk-sim $simrc, cfk-tracker $trackerrc, cfk-task $taskrc" >&2
  exit 1
fi
