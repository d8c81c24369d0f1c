#!/usr/bin/env bash
# run_fuzz.sh TARGET SECONDS SCRATCH SEED_DIR... — one bounded libFuzzer run: new inputs go to
# SCRATCH, the seeds are read only. Prints the executions made; a crash fails the run and leaves
# the input (crash-*) in SCRATCH/.. for a regression test.
set -euo pipefail
target=$1 seconds=$2 scratch=$3
shift 3
mkdir -p "$scratch"
cd "$(dirname "$scratch")"
log=$(mktemp)
status=0
"$target" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 "$scratch" "$@" >"$log" 2>&1 || status=$?
grep -E "^(stat::number_of_executed_units|stat::peak_rss_mb|#[0-9]+ +DONE)" "$log" || true
if [ $status -ne 0 ]; then
  tail -n 60 "$log"
  echo "run_fuzz: $(basename "$target") found a failure (exit $status); the input is in $(pwd)"
fi
rm -f "$log"
exit $status
