#!/bin/bash
# tools/bench_realtime.sh must fail when either program fails: stand-in programs (a simulator
# that succeeds, a controller that exits 1, and the other way round) in a throw-away build tree.
set -uo pipefail
root=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/build/host_sim" "$work/build/hal" "$work/out"
run_with() {  # run_with SIM_RC CTL_RC -> the script's exit status
  printf '#!/bin/sh\nexit %s\n' "$1" > "$work/build/host_sim/cfk-sim"
  printf '#!/bin/sh\nexit %s\n' "$2" > "$work/build/hal/cfk-controller"
  for p in cfk-config cfk-tracker cfk-task; do printf '#!/bin/sh\nexit 0\n' > "$work/build/host_sim/$p"; done
  chmod +x "$work/build/host_sim/"* "$work/build/hal/cfk-controller"
  (cd "$root" && tools/bench_realtime.sh "$work/build" "$work/out" 2> "$work/err")
}
fail=0
run_with 0 0 || { echo "FAIL: both programs succeed, the script failed"; fail=1; }
run_with 0 1 && { echo "FAIL: the controller exited 1, the script succeeded"; fail=1; }
grep -q "cfk-controller exited 1" "$work/err" || { echo "FAIL: the message does not name the controller"; fail=1; }
run_with 3 0 && { echo "FAIL: the simulator exited 3, the script succeeded"; fail=1; }
grep -q "cfk-sim 3" "$work/err" || { echo "FAIL: the message does not name the simulator"; fail=1; }
[ "$fail" -eq 0 ] && echo "bench_realtime.sh fails, naming the program, when either exits non-zero"
exit "$fail"
