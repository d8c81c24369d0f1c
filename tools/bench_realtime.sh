#!/bin/bash
# tools/bench realtime (inside tools/vcan-run): cfk-controller and cfk-sim in real time over vcan0,
# the right-arm pick and place at 100 Hz and at 1 kHz; writes the controllers' summaries.
set -uo pipefail
build=$1 out=$2
scenario=host_sim/scenarios/pick_and_place_right.json
for rate in 100 1000; do
  "$build/host_sim/cfk-sim" "$scenario" --mode realtime --rate $rate --summary "$out/realtime_${rate}_sim.json" &
  sim=$!
  "$build/hal/cfk-controller" "$scenario" --mode realtime --rate $rate --summary "$out/realtime_${rate}_controller.json"
  wait $sim
done
