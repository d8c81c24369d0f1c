#!/bin/bash
# tools/bench realtime (inside tools/vcan-run): cfk-controller and cfk-sim in real time over vcan0,
# the right-arm pick and place at 100 Hz and at 1 kHz; writes the programs' summaries. Fails, and
# says which program, when either exits non-zero (a run that did not happen is no figure).
set -euo pipefail
build=$1 out=$2
scenario=host_sim/scenarios/pick_and_place_right.json
for rate in 100 1000; do
  "$build/host_sim/cfk-sim" "$scenario" --mode realtime --rate "$rate" --summary "$out/realtime_${rate}_sim.json" &
  sim=$!
  ctl_rc=0
  "$build/hal/cfk-controller" "$scenario" --mode realtime --rate "$rate" \
    --summary "$out/realtime_${rate}_controller.json" || ctl_rc=$?
  sim_rc=0
  wait "$sim" || sim_rc=$?
  if [ "$ctl_rc" -ne 0 ] || [ "$sim_rc" -ne 0 ]; then
    echo "tools/bench realtime: at $rate Hz cfk-controller exited $ctl_rc and cfk-sim $sim_rc: no figures" >&2
    exit 1
  fi
done
