"""Tables of the recorded benchmarks (``benchmarks/results/*.json``) for the documentation.

Used by the MkDocs hook (``on_page_markdown``, named in ``mkdocs.yml``): on a page, a
line ``<!-- benchmark: NAME -->`` becomes the table of ``benchmarks/results/NAME.json``,
with the machine it was measured on, so that the verification page shows the numbers
the benchmarks wrote and none typed by hand. ``python scripts/docs_tables.py NAME``
prints one table.
"""
from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
MARKER = re.compile(r"^<!-- benchmark: ([a-z0-9_]+) -->$", re.MULTILINE)


def _days(seconds):
    return seconds / 86400.0


def _mm(metres):
    return 1000.0 * metres


def _pct(fraction):
    return 100.0 * fraction


#: the columns of a desiccation disk's crack measures
_DISK = [
    ("initiation [d]", lambda r: _days(r["crack_initiation_time"]), "{:.2f}"),
    ("S at initiation", "saturation_at_initiation", "{:.3f}"),
    ("vertical strain [%]", lambda r: _pct(r["vertical_strain_at_initiation"]), "{:.2f}"),
    ("spacing [mm]", lambda r: _mm(r["mean_crack_spacing"]), "{:.1f}"),
    ("in one network [%]", lambda r: _pct(r["crack_network_fraction"]), "{:.0f}"),
    ("events", "fracture_events", "{:.0f}"), ("wall [s]", "wall_time", "{:.0f}")]

#: the base's yield stress τ_y of a sliding base, in kPa
_YIELD = ("τ_y [kPa]", lambda r: r["base_yield"] / 1e3, "{:g}")
#: the run's node spacing l_m, in mm
_L_M = ("l_m [mm]", lambda r: _mm(r["l_m"]), "{:.1f}")

#: the columns every before/after comparison of two commits has
_COMMIT = ("commit", lambda r: r["commit"][:7], "{}")
_MEMORY = ("peak memory per process [MB]", lambda r: " / ".join(
    f"{x:.0f}" for x in r["peak_rss_mb_per_process"]), "{}")

#: a before/after comparison of fracture events on 1 and 2 processes
#: (benchmarks/compare_events_parallel.sh)
_COMPARE_EVENTS = ("rows", [
    _COMMIT, ("processes", "processes", "{}"),
    ("per fracture event [ms], best of 2", "per_event_ms", "{:.1f}"),
    ("rounds [ms]", lambda r: " / ".join(f"{x:.1f}" for x in r["per_event_ms_rounds"]),
     "{}"),
    _MEMORY])


#: a desiccation run's grid, fracture events, spacing and wall time
_DESICCATION_RUN = [
    ("nodes", "nodes", "{:,}"), ("fracture events", "fracture_events", "{:.0f}"),
    ("mean spacing [mm]", lambda r: 1e3 * r["mean_crack_spacing"], "{:.1f}"),
    ("wall [s]", "wall_time", "{:.0f}"), ("events per s", "events_per_s", "{:.2f}")]
#: one desiccation case run by two commits at once (benchmarks/compare_desiccation.sh)
_COMPARE_DESICCATION = ("rows", [_COMMIT, ("case", "case", "{}"), *_DESICCATION_RUN])
#: the same, at two commits whose case files give different node spacings
_COMPARE_GRIDS = ("rows", [_COMMIT, ("case", "case", "{}"), _L_M, *_DESICCATION_RUN])

#: every shipped case on 1, 2 and 3 processes (bench_parallel.py --cases)
_CASES = ("rows", [
    ("case", "case", "{}"), ("output times", "output_times", "{}"),
    ("exit on 1 / 2 / 3 processes", lambda r: f"{r['exit_1']} / {r['exit_2']} / "
                                               f"{r['exit_3']}", "{}"),
    ("wall on 1 / 2 / 3 [s]", lambda r: f"{r['wall_1_s']:.1f} / {r['wall_2_s']:.1f} / "
                                        f"{r['wall_3_s']:.1f}", "{}"),
    ("largest relative difference, 2", "max_rel_difference_2", "{:.1e}"),
    ("… 3", "max_rel_difference_3", "{:.1e}")])

#: desiccation disks on random grids (their node spacing and seed)
_DISK_GRIDS = ("rows", [
    ("case", "case", "{}"), _L_M,
    ("grid seed", "grid_seed", "{}"), ("nodes", "nodes", "{:,}"), *_DISK])

#: a desiccation disk run whole on 1 and on 2 processes (bench_parallel.py --whole)
_WHOLE_DISK = ("rows", [
    ("processes", "processes", "{}"), ("wall [s]", "wall_time", "{:.0f}"),
    ("fracture events", "fracture_events", "{:.0f}"),
    ("factorisations", "factorisations", "{}"),
    ("spacing, top face [mm]", lambda r: _mm(r["mean_crack_spacing"]), "{:.1f}")])

#: per results file: the list of rows (key of the JSON document) and the columns,
#: each (title, key in a row or a function of the row, format)
TABLES = {
    "fracture": ("runs", [
        ("updates", "mode", "{}"), ("nodes", "nodes", "{:,}"), ("DOFs", "dofs", "{:,}"),
        ("events", "events", "{}"), ("events/s", "events_per_s", "{:.3f}"),
        ("factorisations", "factorisations", "{}")]),
    "lattice": ("rows", [
        ("nodes", "nodes", "{:,}"), ("elements", "elements", "{:,}"),
        ("DOFs", "dofs", "{:,}"),
        ("assembly AIJ [elements/s]", "assembly_elements_per_s", "{:.3g}"),
        ("assembly BAIJ [elements/s]", "assembly_baij_elements_per_s", "{:.3g}"),
        ("factorisation [s]", "t_factor_s", "{:.2f}"),
        ("direct solve [s]", "t_direct_solve_s", "{:.3f}"),
        ("CG + GAMG [s]", "t_cg_s", "{:.2f}"), ("CG iterations", "cg_iterations", "{}")]),
    "flow": ("runs", [
        ("cells", "cells", "{:,}"), ("solver", "solver", "{}"),
        ("Newton iterations", "newton_iterations", "{}"),
        ("properties [s/it]", lambda r: r["per_iteration_s"]["properties"], "{:.4f}"),
        ("assembly [s/it]", lambda r: r["per_iteration_s"]["assembly"], "{:.3f}"),
        ("linear solve [s/it]", lambda r: r["per_iteration_s"]["solve"], "{:.3f}"),
        ("solve share [%]", lambda r: _pct(r["fraction_solve"]), "{:.0f}"),
        ("mass balance error", "mass_balance_error", "{:.1e}")]),
    "tessellation": ("rows", [
        ("nodes", "nodes", "{:,}"), ("images", "images", "{:,}"),
        ("connections", "connections", "{:,}"),
        ("tessellation [s]", "t_tessellation_s", "{:.2f}"),
        ("scipy Delaunay [s]", "t_delaunay_s", "{:.2f}"),
        ("ratio", "ratio_to_delaunay", "{:.2f}"), ("volume error", "volume_error", "{:.1e}")]),
    "desiccation": _DISK_GRIDS,
    "desiccation_cases": _DISK_GRIDS,
    "desiccation_slip_tolerance": ("rows", [
        ("case", "case", "{}"), ("slip_check_tolerance", "slip_check_tolerance", "{:g}"),
        ("nodes", "nodes", "{:,}"), ("factorisations", "factorisations", "{}"), *_DISK]),
    "desiccation_16mm_mesh": _DISK_GRIDS,
    "desiccation_4mm_mesh": _DISK_GRIDS,
    "desiccation_base_yield": ("rows", [
        ("case", "case", "{}"), _YIELD,
        ("nodes", "nodes", "{:,}"), *_DISK]),
    "desiccation_node_contact": ("rows", [
        ("case", "case", "{}"), _YIELD,
        _L_M, ("nodes", "nodes", "{:,}"),
        *_DISK, ("slips / sticks", lambda r: f"{r['contact_slips']} / {r['contact_sticks']}",
                 "{}")]),
    "desiccation_compliant_nodes": ("rows", [
        ("case", "case", "{}"), ("k_i [Pa/m]", "base_stiffness", "{:.3g}"),
        _L_M, ("nodes", "nodes", "{:,}"),
        *_DISK]),
    "desiccation_compliant": ("rows", [
        ("case", "case", "{}"), ("nodes", "nodes", "{:,}"), *_DISK]),
    "desiccation_fracture_energy": ("rows", [
        ("case", "case", "{}"), ("G_F [J/m²]", "fracture_energy", "{:g}"),
        ("strength cap", "strength_cap", "{}"),
        ("elements over 2 l_ch, last step", lambda r: f"{r['over_crack_band']:,} of "
                                                       f"{r['elements']:,}", "{}"),
        ("triple junctions", "crack_triple_junctions", "{:.0f}"), *_DISK]),
    "parallel": ("rows", [
        ("measurement", "measurement", "{}"), ("processes", "processes", "{}"),
        ("nodes / cells", lambda r: r.get("nodes", r.get("cells")), "{:,}"),
        ("assembly [s]", "t_assembly_s", "{:.3f}"),
        ("factorisation [s]", "t_factor_s", "{:.2f}"),
        ("CG + GAMG [s]", "t_cg_s", "{:.2f}"),
        ("per fracture event [ms]", lambda r: 1e3 * r["per_event_s"], "{:.1f}"),
        ("per Newton iteration [s]", "per_iteration_s", "{:.3f}"),
        ("… its linear solve [s]", "t_linear_solve_per_iteration_s", "{:.3f}"),
        ("peak memory per process [MB]", lambda r: max(r["peak_rss_mb_per_process"]),
         "{:,.0f}")]),
    "parallel_cases": _CASES,
    "parallel_cases_whole": _CASES,
    "parallel_desiccation_8mm": _WHOLE_DISK,
    "parallel_desiccation_16mm": _WHOLE_DISK,
    "compare_events_parallel": _COMPARE_EVENTS,
    "compare_flow_parallel": ("rows", [
        _COMMIT, ("processes", "processes", "{}"),
        ("solver", "solver", "{}"), ("cells", "cells", "{:,}"),
        ("Newton iterations", "newton_iterations", "{}"),
        ("linear iterations", "linear_iterations", "{}"),
        ("linear solve per Newton iteration [ms], best of 2",
         lambda r: 1e3 * r["solve_per_newton_s"], "{:.1f}"),
        ("assembly per Newton iteration [ms], best of 2",
         lambda r: 1e3 * r["assembly_per_newton_s"], "{:.1f}")]),
    "compare_flow_regions": ("rows", [
        _COMMIT, ("processes", "processes", "{}"),
        ("solver", "solver", "{}"), ("cells the first process holds", "cells_held", "{:,}"),
        ("linear iterations", "linear_iterations", "{}"),
        ("linear solve per Newton iteration [ms]",
         lambda r: 1e3 * r["solve_per_newton_s"], "{:.1f}"),
        ("properties [ms]", lambda r: 1e3 * r["properties_per_newton_s"], "{:.1f}"),
        ("assembly [ms]", lambda r: 1e3 * r["assembly_per_newton_s"], "{:.1f}")]),
    "compare_events_search": _COMPARE_EVENTS,
    "compare_events_sparse": _COMPARE_EVENTS,
    "compare_desiccation_8mm": _COMPARE_DESICCATION,
    "compare_desiccation_8mm_lm5": _COMPARE_DESICCATION,
    "compare_desiccation_8mm_analysis": _COMPARE_DESICCATION,
    "compare_desiccation_8mm_case": _COMPARE_GRIDS,
    "compare_flow_parallel_large": ("rows", [
        _COMMIT, ("processes", "processes", "{}"),
        ("solver", "solver", "{}"), ("cells", "cells", "{:,}"),
        ("Newton iteration [s]", "per_newton_s", "{:.2f}"),
        ("… its linear solve [s]", "solve_per_newton_s", "{:.2f}"),
        ("… properties and assembly [s]", "assembly_per_newton_s", "{:.2f}"),
        _MEMORY]),
    "compare_flow_regions_large": ("rows", [
        _COMMIT, ("processes", "processes", "{}"), ("cells", "cells", "{:,}"),
        ("Newton iteration [s]", "per_newton_s", "{:.2f}"),
        ("… its linear solve [s]", "solve_per_newton_s", "{:.2f}"),
        ("… properties and assembly [s]", "assembly_per_newton_s", "{:.3f}"),
        _MEMORY]),
    "desiccation_compliant_mesh": ("rows", [
        ("case", "case", "{}"), _L_M,
        ("nodes", "nodes", "{:,}"),
        ("initiation [d]", lambda r: _days(r["crack_initiation_time"]), "{:.2f}"),
        ("spacing, top face [mm]", lambda r: _mm(r["mean_crack_spacing"]), "{:.1f}"),
        ("through the thickness [mm]", lambda r: _mm(r["through_thickness_spacing"]),
         "{:.1f}"),
        ("events", "fracture_events", "{:.0f}")]),
}


def _cell(row, key, fmt) -> str:
    try:
        value = key(row) if callable(key) else row[key]
    except (KeyError, TypeError):
        return "–"
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"                                     # none, or no crack (NaN, inf)
    return fmt.format(value).replace(",", " ")


def _machine(doc) -> str:
    m = doc.get("machine")
    if isinstance(m, dict):
        return f"{m.get('cpus', '?')} cores, {m.get('platform', '')}, Python {m.get('python', '')}"
    return str(m or "not recorded")


def table(name: str, results: Path = RESULTS) -> str:
    """The Markdown table of ``results/NAME.json``, with its machine."""
    if name not in TABLES:
        raise KeyError(f"no table for benchmark {name!r}; known: {', '.join(TABLES)}")
    doc = json.loads((results / f"{name}.json").read_text())
    rows_key, columns = TABLES[name]
    lines = ["| " + " | ".join(c[0] for c in columns) + " |",
             "| " + " | ".join("---" for _ in columns) + " |"]
    for row in doc[rows_key]:
        lines.append("| " + " | ".join(_cell(row, k, f) for _, k, f in columns) + " |")
    extra = []
    if "ratio_events_per_s" in doc:
        extra.append(f"ratio of event rates {doc['ratio_events_per_s']:.1f}×, the event "
                     f"sequence identical over the first {doc['compared_events']} events: "
                     f"{doc['identical_sequence']}")
    if "max_rel_difference" in doc:
        extra.append(f"the largest relative difference of the results from one "
                     f"process's {doc['max_rel_difference']:.1e}, 1 → 2 processes "
                     f"{doc['speedup_1_to_2']:.2f}×")
    note = f"*`benchmarks/results/{name}.json`; measured on {_machine(doc)}"
    note += ("; " + "; ".join(extra) if extra else "") + ".*"
    return "\n".join(lines) + "\n\n" + note + "\n"


def on_page_markdown(markdown: str, **_kwargs) -> str:
    """MkDocs hook: each ``<!-- benchmark: NAME -->`` line becomes its table (a line
    that starts as one but is not one is an error, not an invisible comment)."""
    for line in re.findall(r"^<!-- benchmark:.*$", markdown, re.MULTILINE):
        if not MARKER.fullmatch(line):
            raise ValueError(f"not a benchmark marker (NAME: a-z, 0-9, _): {line!r}")
    return MARKER.sub(lambda m: table(m.group(1)), markdown)


if __name__ == "__main__":
    for name in sys.argv[1:] or TABLES:
        print(f"## {name}\n\n{table(name)}")
