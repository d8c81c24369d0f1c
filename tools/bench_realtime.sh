#!/bin/bash
# tools/bench realtime (inside tools/vcan-run): the right-arm pick and place in real time over
# vcan0 at 100 Hz and at 1 kHz — cfk-controller on the cell's config (cfk-config), cfk-sim,
# cfk-tracker (30 Hz) and cfk-task; writes the programs' summaries. Fails, and says which program,
# when the controller or the simulator exits non-zero (a run that did not happen is no figure).
# At 1 kHz the tracker's timeouts are 0.06 / 0.1 s (the obstacle list's SYNC counter spans 120
# periods: 0.12 s there).
set -euo pipefail
build=$1 out=$2
scenario=host_sim/scenarios/pick_and_place_right.json
duration=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["duration"])' "$scenario")
for rate in 100 1000; do
  timeouts=()
  [ "$rate" -gt 240 ] && timeouts=(--tracker-stale 0.06 --tracker-silent 0.1)
  "$build/host_sim/cfk-config" "$scenario" --rate "$rate" "${timeouts[@]}" --out "$out/realtime_${rate}_config.json"
  "$build/host_sim/cfk-sim" "$scenario" --mode realtime --rate "$rate" --summary "$out/realtime_${rate}_sim.json" &
  sim=$!
  "$build/host_sim/cfk-tracker" "$scenario" --summary "$out/realtime_${rate}_tracker.json" &
  tracker=$!
  "$build/host_sim/cfk-task" "$scenario" --summary "$out/realtime_${rate}_task.json" &
  task=$!
  ctl_rc=0
  "$build/hal/cfk-controller" "$out/realtime_${rate}_config.json" --mode realtime --duration "$duration" \
    --summary "$out/realtime_${rate}_controller.json" || ctl_rc=$?
  sim_rc=0
  wait "$sim" || sim_rc=$?
  kill -INT "$tracker" "$task" 2>/dev/null || true
  wait "$tracker" "$task" 2>/dev/null || true
  if [ "$ctl_rc" -ne 0 ] || [ "$sim_rc" -ne 0 ]; then
    echo "tools/bench realtime: at $rate Hz cfk-controller exited $ctl_rc and cfk-sim $sim_rc: no figures" >&2
    exit 1
  fi
done
