#!/usr/bin/env bash
# Compare this checkout against another commit in one run, on the same machine:
# bench_fracture.py at its default size (events/s, woodbury and refactor, alternating
# A B A B), and the start-up of `coupler --help` and `coupler validate` of a column
# case (median of five), this checkout's last commit (HEAD) against OTHER_COMMIT.
# Usage: benchmarks/compare_commits.sh OTHER_COMMIT [OUT.json]
set -euo pipefail
cd "$(dirname "$0")/.."
other=${1:?give the commit to compare against}
out=${2:-benchmarks/results/compare_commits.json}
py=$(pwd)/.venv/bin/python
work=$(mktemp -d)
trap 'git worktree remove --force "$work/other" >/dev/null 2>&1 || true
      git worktree remove --force "$work/this" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git worktree add -q --detach "$work/other" "$other"
git worktree add -q --detach "$work/this" HEAD     # this checkout's last commit
here=$work/this
declare -A dirs=([this]="$here" [other]="$work/other")
for round in 1 2; do
  for which in other this; do
    d=${dirs[$which]}
    echo "bench_fracture, $which ($round)" >&2
    (cd "$d" && PYTHONPATH="$d" "$py" benchmarks/bench_fracture.py \
        --out "$work/fracture_${which}_${round}.json" > "$work/fracture_${which}_${round}.log")
  done
done
startup() {   # median of five wall times [s] of a command run in directory $1
  local d=$1; shift
  for i in 1 2 3 4 5; do
    /usr/bin/time -f "%e" env PYTHONPATH="$d" "$py" -m coupler.cli "$@" 2>&1 >/dev/null | tail -1
  done | sort -n | sed -n 3p
}
"$py" - "$work" "$out" "$other" "$(git rev-parse HEAD)" \
  "$(startup "$work/other" --help)" "$(startup "$here" --help)" \
  "$(cd "$work/other" && startup "$work/other" validate cases/swelling_column.yaml)" \
  "$(cd "$here" && startup "$here" validate cases/swelling_column.yaml)" <<'PY'
import json, sys
from pathlib import Path
work, out, other, this = Path(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
help_o, help_t, val_o, val_t = map(float, sys.argv[5:9])
rates = {}
for which in ("other", "this"):
    for rnd in (1, 2):
        doc = json.loads((work / f"fracture_{which}_{rnd}.json").read_text())
        for r in doc["runs"]:
            rates.setdefault((which, r["mode"]), []).append(r["events_per_s"])
row = {mode: {"other_events_per_s": rates[("other", mode)],
              "this_events_per_s": rates[("this", mode)],
              "ratio_this_to_other": (sum(rates[("this", mode)]) / sum(rates[("other", mode)]))}
       for mode in ("woodbury", "refactor")}
doc = {"other_commit": other, "this_commit": this, "bench_fracture_default": row,
       "startup_median_of_5_s": {"help": {"other": help_o, "this": help_t},
                                 "validate_swelling_column": {"other": val_o, "this": val_t}}}
sys.path.insert(0, "benchmarks")
from _common import write_result
write_result(out, doc)
print(json.dumps(doc, indent=1))
PY
