#!/usr/bin/env bash
# Fracture events on 1 and 2 MPI processes, this checkout's last commit (HEAD) against
# OTHER_COMMIT, in one run on the same machine, alternating A B A B: the 3-D prism of
# bench_parallel.py's events measurement at node spacing L_M_UM [um] up to END [s]
# (wall time per event, peak memory per process, whether the event sequences agree).
# Usage: benchmarks/compare_events_parallel.sh OTHER_COMMIT [L_M_UM] [END] [OUT.json]
set -euo pipefail
cd "$(dirname "$0")/.."
other=${1:?give the commit to compare against}
l_m=${2:-2500}
end=${3:-44}
out=${4:-benchmarks/results/compare_events_parallel.json}
source benchmarks/_worktrees.sh
for round in 1 2; do
  for which in other this; do
    for P in 1 2; do
      echo "events, $which, $P processes ($round)" >&2
      (cd "$work/$which" && OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 \
        mpirun $root --oversubscribe -n "$P" "$py" benchmarks/bench_parallel.py \
        --worker events --size "$l_m" --end "$end" | grep -a RESULT \
        | sed 's/.*RESULT //' > "$work/${which}_${P}_${round}.json")
    done
  done
done
"$py" - "$work" "$out" "$other" "$(git rev-parse HEAD)" "$l_m" "$end" <<'PY'
import json, sys
from pathlib import Path
work, out, other, this = Path(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
runs = {(w, p, r): json.JSONDecoder().raw_decode((work / f"{w}_{p}_{r}.json").read_text())[0]
        for w in ("other", "this") for p in (1, 2) for r in (1, 2)}
rows, best = [], {}
for w in ("other", "this"):
    for p in (1, 2):
        rr = [runs[(w, p, r)] for r in (1, 2)]
        best[(w, p)] = min(1e3 * x["per_event_s"] for x in rr)
        rows.append({"commit": other if w == "other" else this, "which": w, "processes": p,
                     "per_event_ms_rounds": [1e3 * x["per_event_s"] for x in rr],
                     "per_event_ms": best[(w, p)],
                     "peak_rss_mb_per_process": rr[0]["peak_rss_mb_per_process"]})
first = runs[("this", 1, 1)]
doc = {"other_commit": other, "this_commit": this, "prism_l_m_um": int(sys.argv[5]),
       "end_s": float(sys.argv[6]), "nodes": first["nodes"], "events": first["events"],
       "same_sequence": len({x["events_digest"] for x in runs.values()}) == 1,
       "rows": rows,
       "ratio_other_to_this_per_event": {str(p): best[("other", p)] / best[("this", p)]
                                         for p in (1, 2)},
       "speedup_1_to_2": {w: best[(w, 1)] / best[(w, 2)] for w in ("other", "this")}}
sys.path.insert(0, "benchmarks")
from _common import write_result
write_result(out, doc)
print(json.dumps(doc, indent=1))
PY
