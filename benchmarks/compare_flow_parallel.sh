#!/usr/bin/env bash
# Newton iterations of 3-D Richards flow (bench_flow.py's Voronoi infiltration) on 1, 2
# and 3 MPI processes, this checkout's last commit (HEAD) against OTHER_COMMIT, in one
# run on the same machine, A B A B: per solver (MUMPS; GMRES with ILU(0), block Jacobi
# on several processes; GMRES with BoomerAMG) the linear iterations (PETSc's
# -ksp_converged_reason, counted alike for both commits), and the times per Newton
# iteration of the linear solve, of the cells' properties and of the residual's and
# Jacobian's assembly (best of two rounds), and the cells the first process holds.
# Usage: benchmarks/compare_flow_parallel.sh OTHER_COMMIT [CELLS] [OUT.json]
set -euo pipefail
cd "$(dirname "$0")/.."
other=${1:?give the commit to compare against}
cells=${2:-20000}
out=${3:-benchmarks/results/compare_flow_parallel.json}
source benchmarks/_worktrees.sh
cp benchmarks/bench_flow.py "$work/other/benchmarks/bench_flow.py"   # the same worker
for round in 1 2; do
  for which in other this; do
    for P in 1 2 3; do
      for solver in "direct hypre" "iterative ilu" "iterative hypre"; do
        set -- $solver
        echo "flow, $which, $P processes, $1 $2 ($round)" >&2
        # PYTHONPATH: that checkout's packages, not the ones the venv installed
        (cd "$work/$which" && OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 \
          PYTHONPATH="$work/$which" PETSC_OPTIONS="-ksp_converged_reason" \
          mpirun $root --oversubscribe -x PYTHONPATH -n "$P" "$py" \
          benchmarks/bench_flow.py --newton "$cells" "$1" "$2" \
          > "$work/${which}_${P}_$1_$2_${round}.log")
      done
    done
  done
done
"$py" - "$work" "$out" "$other" "$(git rev-parse HEAD)" "$cells" <<'PY'
import json, re, sys
from pathlib import Path
work, out, other, this, cells = Path(sys.argv[1]), sys.argv[2], *sys.argv[3:6]
solvers = [("direct", "hypre"), ("iterative", "ilu"), ("iterative", "hypre")]
rows = []
for which in ("other", "this"):
    for P in (1, 2, 3):
        for solver, pc in solvers:
            runs = []
            for r in (1, 2):
                text = (work / f"{which}_{P}_{solver}_{pc}_{r}.log").read_text()
                # (the line may go on with what the launcher prints, "\x1b[0m")
                found = re.search(r"RESULT (\{.*)", text)
                if found is None:
                    sys.exit(f"no RESULT line in {which}_{P}_{solver}_{pc}_{r}.log:\n{text}")
                row = json.JSONDecoder().raw_decode(found.group(1))[0]
                its = [int(m) for m in re.findall(r"iterations (\d+)", text)]
                runs.append((row, sum(its)))
            name = "MUMPS" if solver == "direct" else f"GMRES + {'ILU(0)' if pc == 'ilu' else 'BoomerAMG'}"
            rows.append({"commit": other if which == "other" else this, "which": which,
                         "processes": P, "solver": name, "cells": runs[0][0]["cells"],
                         "newton_iterations": runs[0][0]["newton_iterations"],
                         "linear_iterations": runs[0][1],
                         "solve_per_newton_s": min(x["per_iteration_s"]["solve"]
                                                   for x, _ in runs),
                         "solve_rounds_s": [x["per_iteration_s"]["solve"] for x, _ in runs],
                         "assembly_per_newton_s": min(x["per_iteration_s"]["assembly"]
                                                      for x, _ in runs),
                         "properties_per_newton_s": min(x["per_iteration_s"]["properties"]
                                                        for x, _ in runs),
                         "cells_held": runs[0][0]["cells_held"],
                         "mass_balance_error": runs[0][0]["mass_balance_error"]})
doc = {"other_commit": other, "this_commit": this, "cells_target": int(cells), "rows": rows}
sys.path.insert(0, "benchmarks")
from _common import write_result
write_result(out, doc)
for r in rows:
    print(f"{r['which']:>5} {r['processes']} {r['solver']:<18} linear {r['linear_iterations']:>4} "
          f"solve {1e3 * r['solve_per_newton_s']:.1f} ms/Newton, assembly "
          f"{1e3 * r['assembly_per_newton_s']:.1f}, properties "
          f"{1e3 * r['properties_per_newton_s']:.1f} ms/Newton, {r['cells_held']} cells held")
PY
