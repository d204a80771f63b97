#!/usr/bin/env bash
# One desiccation case run by this checkout's last commit (HEAD) and by OTHER_COMMIT at
# once, one process each on its own core (the machine's two), from checkouts side by
# side: their wall times, fracture events and crack measures
# (bench_desiccation.py --compare). The results files are kept in KEEP_DIR if given.
# Usage: benchmarks/compare_desiccation.sh OTHER_COMMIT CASE NAME [--set KEY=VALUE ...]
# (writes benchmarks/results/NAME.json)
set -euo pipefail
cd "$(dirname "$0")/.."
other=${1:?give the commit to compare against}
case_file=${2:?give the case file}
name=${3:?give the name of the results JSON}
shift 3
source benchmarks/_worktrees.sh
pids=()
for which in other this; do
  (cd "$work/$which" && OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 \
    "$py" -m coupler.cli run "$case_file" -o "$work/$which.nc" --progress none "$@" \
    > "$work/$which.log" 2>&1) &
  pids+=($!)
done
for pid in "${pids[@]}"; do   # a failed run stops the script (its log in $work)
  wait "$pid" || { cat "$work"/*.log >&2; exit 1; }
done
[ -n "${KEEP_DIR:-}" ] && cp "$work/other.nc" "$work/this.nc" "$KEEP_DIR"/
(cd benchmarks && "$py" bench_desiccation.py --compare "$work/other.nc" "$work/this.nc" \
  "$other" "$(git rev-parse HEAD)" --name "$name")
