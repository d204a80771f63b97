"""Accuracy–cost studies: ``coupler study STUDY.yaml``.

A study runs one case file (or one per series) many times with ``--set`` overrides,
measures each run's wall time and one metric from its results file, turns the metric
into an error against a stated reference, and writes

- ``DIR/NAME.nc``: an xarray dataset over ``run`` with ``wall_time`` [s], ``value``
  (the metric, in its unit), ``error`` [1] and, as coordinates, ``series``, ``label``
  and ``overrides``; rewritten after every run, so a crash or Ctrl-C keeps what is done;
- ``DIR/runs/*.nc``: every run's results;
- the chart (``chart`` key, default ``DIR/NAME.png``): error against wall time, one
  line per series, its reference and the machine stated under the title.

A study file::

    study: {name: richards_infiltration, description: ...}
    case: ../infiltration_column.yaml         # relative to the study file
    set: [time.step=7200]                     # overrides of every run
    metric: {kind: gardner_rms}               # or final_value with variable/probe
    reference: {kind: exact, text: "Ogata & Banks (1961)"}
    series:
      refined together:
        runs: {25 cells: [grid.cells=25], 50 cells: [grid.cells=50]}
      time step at 200 cells:
        set: [grid.cells=200]
        vary: flow.time_stepping.maximum
        values: [288, 144, 72]

Reference kinds: ``exact`` (the metric is already an error, e.g. the RMS difference to
an analytical solution), ``value`` (relative error to ``value``: a published number or
an energy balance) and ``finest`` (relative error to the run named by ``run``,
``SERIES/LABEL``, by default the run with the longest wall time; that run is drawn as
the reference, not as a point).
"""
from __future__ import annotations

import datetime
import os
import platform
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from .schema import CaseError, Key, Section, validate

__all__ = ["Study", "load_study", "run_study", "METRICS", "machine_text"]


# ---------------------------------------------------------------- metrics
def _final_value(ds, cfg: dict, metric: dict) -> float:
    """The metric's variable at the last output time: a global or scalar variable, or
    its value at a probe (the node nearest it); ``component`` indexes vector or tensor
    components."""
    name = metric["variable"]
    if name not in ds:
        raise CaseError("metric.variable", f"the results have no variable {name!r}")
    v = ds[name]
    if "time" in v.dims:
        t = ds["time"].values
        k = -1 if metric["time"] is None else int(np.argmin(np.abs(t - metric["time"])))
        if metric["time"] is not None and abs(t[k] - metric["time"]) > 1e-6 * max(t[-1], 1):
            raise CaseError("metric.time", f"no output at t = {metric['time']:g} s "
                                           f"(nearest {t[k]:g} s): set the output times")
        v = v.isel(time=k)
    if metric["probe"] is not None:
        names = [str(p) for p in ds["probe"].values] if "probe" in ds else []
        if metric["probe"] not in names or "node" not in v.dims:
            raise CaseError("metric.probe", f"no node probe {metric['probe']!r} for {name} "
                                            f"(probes: {', '.join(names) or 'none'})")
        v = v.isel(node=int(ds["probe_node"].values[names.index(metric["probe"])]))
    a = np.asarray(v.values)
    for c in metric["component"]:
        a = a[int(c)]
    if np.size(a) != 1:
        raise CaseError("metric", f"{name!r} is not one number at the last output "
                                  f"(shape {np.shape(a)}): give a probe and/or components")
    return float(np.reshape(a, -1)[0])


def _crack_volume(ds, cfg: dict, metric: dict) -> float:
    """Σ w A, the crack openings times their facet areas, at the last output time [m³;
    a 2-D grid: m² times its thickness]."""
    if "crack_opening" not in ds:
        raise CaseError("metric.kind", "crack_volume needs crack_opening in the results "
                                       "(a lattice run)")
    w = np.nan_to_num(ds["crack_opening"].values[-1])
    return float(np.sum(w * ds["area"].values))


@dataclass(frozen=True)
class Metric:
    """What a study measures in a results file: ``fn(ds, case_config, metric_section)``,
    a function or a ``"module:function"`` string imported when first used (a component
    package's own measures, which the coupler does not import)."""

    target: Callable[[Any, dict, dict], float] | str
    doc: str

    @property
    def fn(self) -> Callable[[Any, dict, dict], float]:
        if callable(self.target):
            return self.target
        import importlib

        module, _, name = self.target.partition(":")
        return getattr(importlib.import_module(module), name)


METRICS: dict[str, Metric] = {
    "final_value": Metric(_final_value, "a variable at the last (or a given) output "
                                        "time: global, scalar, or at a probe; components "
                                        "by index"),
    "crack_volume": Metric(_crack_volume, "the crack volume Σ w A of the lattice at the "
                                          "last output time"),
    "gardner_rms": Metric("flow.analytic:gardner_rms", "RMS error of the saturation against the exact "
                                        "Gardner-soil infiltration (Ogata & Banks 1961)"),
}

# ----------------------------------------------------------------- schema
_SCHEMA = {
    "study": Section("the study", {
        "name": Key("string", "name: the dataset and chart file names"),
        "description": Key("string", "one line", default=""),
        "warm_up": Key("bool", "run the first run once, untimed, before the study (numba "
                               "compilation and caches out of the first wall time)",
                       default=False),
    }, optional=False),
    "case": Key("file", "case file of every series that names none (relative to the "
                        "study file)", default=None),
    "set": Key("strings", "overrides of every run (key=value)", default=[]),
    "metric": Section("what is measured in each results file", {
        "kind": Key("string", "metric", choices=tuple(METRICS)),
        "variable": Key("string", "final_value: the variable", default=None),
        "probe": Key("string", "final_value: at this probe", default=None),
        "component": Key("integers", "final_value: component indices", default=[]),
        "time": Key("number", "final_value: at the output time nearest this, not the "
                              "last", default=None, unit="s", minimum=0.0),
        "unit": Key("string", "unit of the value, for the chart", default=""),
        "scale": Key("number", "the value is multiplied by this (sign or unit)",
                     default=1.0),
    }, optional=False),
    "reference": Section("what the error is measured against", {
        "kind": Key("string", "exact: the metric is an error; value: relative to value; "
                              "finest: relative to one run", choices=("exact", "value",
                                                                      "finest")),
        "value": Key("number", "value: the reference value", default=None),
        "run": Key("string", "finest: SERIES/LABEL of the reference run (default: the "
                             "run with the longest wall time)", default=None),
        "text": Key("string", "what the reference is, stated on the chart"),
    }, optional=False),
    "series": Key("mapping", "named series, one chart line each", item=Section("a series", {
        "case": Key("file", "this series' case file", default=None),
        "set": Key("strings", "overrides of this series' runs", default=[]),
        "vary": Key("string", "a key varied over values (with values)", default=None),
        "values": Key("strings", "its values", default=[]),
        "label": Key("string", "label of each value's run, {} standing for the value "
                               "(default KEY=VALUE)", default=None),
        "runs": Key("mapping", "named runs: label to overrides",
                    item=Key("strings", "overrides"), default={}),
    })),
    "output": Section("where the results go (relative to the study file)", {
        "directory": Key("string", "dataset and runs (default: NAME beside the study "
                                   "file)", default=None),
        "chart": Key("string", "PNG chart (default DIRECTORY/NAME.png)", default=None),
    }),
}


@dataclass(frozen=True)
class Run:
    """One run of a study: its series, label, case file and overrides."""

    series: str
    label: str
    case: Path
    overrides: tuple[str, ...]

    @property
    def key(self) -> str:
        return f"{self.series}/{self.label}"

    @property
    def resume_key(self) -> tuple[str, str]:
        """What identifies the run in an earlier dataset: its key and overrides."""
        return self.key, " ".join(self.overrides)


@dataclass(frozen=True)
class Study:
    """A validated study file: its configuration (defaults filled in) and its runs."""

    path: Path
    config: dict
    runs: tuple[Run, ...]

    @property
    def name(self) -> str:
        return self.config["study"]["name"]

    def resolve(self, key: str) -> Path:
        """A path of the ``output`` section, relative to the study file."""
        p = Path(key)
        return p if p.is_absolute() else (self.path.parent / p).resolve()

    @property
    def directory(self) -> Path:
        return self.resolve(self.config["output"]["directory"] or self.name)

    @property
    def chart(self) -> Path:
        c = self.config["output"]["chart"]
        return self.resolve(c) if c else self.directory / f"{self.name}.png"


def load_study(path) -> Study:
    """Read and validate a study file; every run's case is validated too.

    Raises
    ------
    CaseError
        naming the dotted key of the first problem (``series.coarse.vary``, or the
        run whose overrides make a bad case).
    """
    from .case import load_case

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"study file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise CaseError("", f"not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise CaseError("", "a study file is a mapping (study, case, metric, reference, "
                            "series)")
    for s in (data.get("series") or {}).values():   # numbers in values → strings
        if isinstance(s, dict) and isinstance(s.get("values"), list):
            s["values"] = [str(v) for v in s["values"]]
    cfg = validate(data, _SCHEMA, base_dir=path.parent)
    ref = cfg["reference"]
    if ref["kind"] == "value" and ref["value"] is None:
        raise CaseError("reference.value", "kind value needs a value")
    if cfg["metric"]["kind"] == "final_value" and cfg["metric"]["variable"] is None:
        raise CaseError("metric.variable", "final_value needs a variable")
    if not cfg["series"]:
        raise CaseError("series", "give at least one series")
    runs = []
    for name, s in cfg["series"].items():
        where = f"series.{name}"
        case = s["case"] or cfg["case"]
        if case is None:
            raise CaseError(f"{where}.case", "no case file (give case at the top or here)")
        if bool(s["vary"]) != bool(s["values"]):
            raise CaseError(f"{where}.vary", "vary and values go together")
        if not s["vary"] and not s["runs"]:
            raise CaseError(where, "give runs, or vary with values")
        fmt = s["label"] or (s["vary"] or "").split(".")[-1] + "={}"
        items = [(fmt.format(v), [f"{s['vary']}={v}"])
                 for v in s["values"]] + list(s["runs"].items())
        for label, over in items:
            runs.append(Run(name, label, Path(case), tuple(cfg["set"] + s["set"] + over)))
    keys = [r.key for r in runs]
    if len(set(keys)) != len(keys):
        raise CaseError("series", "two runs have the same series/label")
    if ref["kind"] == "finest" and ref["run"] is not None and ref["run"] not in keys:
        raise CaseError("reference.run", f"no run {ref['run']!r} (runs: {', '.join(keys)})")
    for r in runs:
        try:
            load_case(r.case, r.overrides)
        except CaseError as exc:
            raise CaseError(f"series.{r.series}.{r.label}: {exc.path}", exc.message) from None
    return Study(path, cfg, tuple(runs))


# --------------------------------------------------------------------- run
def machine_text() -> str:
    """The machine, for charts: platform, processor count, Python."""
    return (f"{platform.machine()} {platform.system()}, {os.cpu_count()} cores, "
            f"Python {platform.python_version()}")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._=-]+", "_", text).strip("_")


def run_study(study: Study, progress: Callable[[str], None] = print,
              resume: bool = False, stop=None):
    """Run every run of ``study``; return the dataset (also written, with the chart).

    With ``resume``, runs already in the study's dataset with a finite wall time are
    taken from it, not run again. ``stop`` (a :class:`coupler.runloop.StopToken`) stops
    the run in progress and the study with it.
    """
    from .case import load_case
    from .results import open_results
    from .runloop import RunFailed, run

    out_dir = study.directory
    (out_dir / "runs").mkdir(parents=True, exist_ok=True)
    nc = out_dir / f"{study.name}.nc"
    done = _previous(nc) if resume else {}
    metric = study.config["metric"]
    rows = []
    todo = [r for r in study.runs if r.resume_key not in done]
    if study.config["study"]["warm_up"] and todo:
        r = todo[0]
        progress(f"warming up with {r.key} (untimed)")
        try:
            run(load_case(r.case, r.overrides), out_dir / "runs" / "warm_up.nc", stop=stop)
        except RunFailed:              # its timed run records the failure
            pass
    for k, r in enumerate(study.runs, 1):
        prev = done.get(r.resume_key)
        if prev is not None:
            rows.append(prev)
            progress(f"[{k}/{len(study.runs)}] {r.key}: kept from {nc.name}")
            continue
        res = out_dir / "runs" / f"{_slug(r.series)}__{_slug(r.label)}.nc"
        t0 = time.perf_counter()
        try:
            outcome = run(load_case(r.case, r.overrides), res, stop=stop)
        except RunFailed as exc:       # a method that fails here is a point of the map
            outcome = exc.outcome
        wall = time.perf_counter() - t0
        value = np.nan
        if outcome.status == "completed":
            ds = open_results(res)
            cfg = yaml.safe_load(ds.attrs["case"])
            value = METRICS[metric["kind"]].fn(ds, cfg, metric) * metric["scale"]
            ds.close()
        rows.append({"series": r.series, "label": r.label, "overrides": r.resume_key[1],
                     "wall_time": wall, "value": float(value), "status": outcome.status})
        unit = f" {metric['unit']}" if metric["unit"] else ""
        progress(f"[{k}/{len(study.runs)}] {r.key}: {metric['kind']} = {value:.6g}{unit}, "
                 f"{wall:.1f} s ({outcome.status})")
        _write(_dataset(study, rows), nc)
        if outcome.status == "interrupted":
            raise KeyboardInterrupt
    ds_out = _dataset(study, rows)
    _write(ds_out, nc)
    plot_study(ds_out, study.chart)
    return ds_out


def _previous(nc: Path) -> dict:
    if not nc.is_file():
        return {}
    import xarray as xr

    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        out = {}
        for i in range(ds.sizes["run"]):
            row = {k: (ds[k].values[i].item() if hasattr(ds[k].values[i], "item")
                       else ds[k].values[i])
                   for k in ("series", "label", "overrides", "wall_time", "value", "status")}
            if np.isfinite(row["wall_time"]):
                out[(f"{row['series']}/{row['label']}", row["overrides"])] = row
    return out


def _errors(study: Study, rows: list[dict]) -> tuple[np.ndarray, int | None]:
    """Errors of the rows against the reference; the index of the reference run."""
    ref = study.config["reference"]
    v = np.array([r["value"] for r in rows], dtype=float)
    if ref["kind"] == "exact":
        return np.abs(v), None
    if ref["kind"] == "value":
        return np.abs(v - ref["value"]) / abs(ref["value"]), None
    keys = [f"{r['series']}/{r['label']}" for r in rows]
    if ref["run"] is not None:
        if ref["run"] not in keys:
            return np.full(v.shape, np.nan), None
        i = keys.index(ref["run"])
    else:
        ok = [j for j, r in enumerate(rows) if np.isfinite(r["value"])]
        if not ok:
            return np.full(v.shape, np.nan), None
        i = max(ok, key=lambda j: rows[j]["wall_time"])
    return np.abs(v - v[i]) / abs(v[i]), i


def _dataset(study: Study, rows: list[dict]):
    import xarray as xr

    err, iref = _errors(study, rows)
    ref = study.config["reference"]
    metric = study.config["metric"]
    col = lambda k: np.array([r[k] for r in rows])  # noqa: E731
    ds = xr.Dataset(
        {"wall_time": ("run", col("wall_time").astype(float),
                       {"units": "s", "long_name": "wall time of the run (set-up included)"}),
         "value": ("run", col("value").astype(float),
                   {"units": metric["unit"] or "1", "long_name": f"metric {metric['kind']}"
                    + (f" of {metric['variable']}" if metric["variable"] else "")}),
         "error": ("run", err, {"units": "1", "long_name": f"error against the reference "
                                                          f"({ref['kind']})"}),
         "status": ("run", col("status").astype(str))},
        coords={"run": np.arange(len(rows)), "series": ("run", col("series").astype(str)),
                "label": ("run", col("label").astype(str)),
                "overrides": ("run", col("overrides").astype(str))},
        attrs={"study": study.name, "description": study.config["study"]["description"],
               "metric": metric["kind"], "variable": metric["variable"] or "",
               "reference": ref["text"],
               "reference_kind": ref["kind"],
               "reference_run": -1 if iref is None else int(iref),
               "machine": machine_text(),
               "date": datetime.date.today().isoformat()})
    if ref["kind"] == "value":
        ds.attrs["reference_value"] = float(ref["value"])
    return ds


def _write(ds, nc: Path) -> None:
    tmp = nc.with_suffix(".tmp.nc")
    ds.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, nc)                # never a half-written dataset


# -------------------------------------------------------------------- chart
def plot_study(ds, out) -> Path:
    """Error against wall time, one line per series, labels at the points."""
    from .plotting import _pyplot

    plt = _pyplot()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(9.0, 4.8))
    iref = int(ds.attrs.get("reference_run", -1))
    series = list(dict.fromkeys(ds["series"].values.tolist()))
    for name in series:
        idx = [i for i in np.flatnonzero(ds["series"].values == name) if i != iref]
        idx = sorted(idx, key=lambda i: ds["wall_time"].values[i])   # a cost axis
        t, e = ds["wall_time"].values[idx], ds["error"].values[idx]
        ok = np.isfinite(e) & (e > 0)
        line, = ax.plot(t[ok], e[ok], "o-", label=name)
        for i in np.asarray(idx)[ok]:
            ax.annotate(str(ds["label"].values[i]), (ds["wall_time"].values[i],
                                                     ds["error"].values[i]),
                        textcoords="offset points", xytext=(4, 4), fontsize=7,
                        color=line.get_color())
        bad = [i for i in idx if ds["status"].values[i] != "completed"]
        for i in bad:
            ax.annotate(f"{ds['label'].values[i]}: {ds['status'].values[i]}",
                        (0.02, 0.02 + 0.05 * bad.index(i)), xycoords="axes fraction",
                        fontsize=7, color="crimson")
    if iref >= 0:
        ax.axvline(ds["wall_time"].values[iref], color="0.5", ls=":", lw=1)
        ax.annotate(f"reference run: {ds['series'].values[iref]} / "
                    f"{ds['label'].values[iref]}", (ds["wall_time"].values[iref], 1.0),
                    xycoords=("data", "axes fraction"), xytext=(-4, -12),
                    textcoords="offset points", ha="right", fontsize=7, color="0.4")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time [s]")
    what = f"{ds.attrs['metric']}" + (f" of {ds.attrs['variable']}"
                                      if ds.attrs.get("variable") else "")
    ax.set_ylabel({"exact": f"error: {what}",
                   "value": f"|{what} − reference| / |reference|",
                   "finest": f"|{what} − reference run| / |reference run|"}
                  [ds.attrs["reference_kind"]])
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small", bbox_to_anchor=(1.02, 1.0), loc="upper left",
              borderaxespad=0.0)
    ax.set_title(f"{ds.attrs['study']}: {ds.attrs['description']}", fontsize=10)
    fig.text(0.01, 0.01, f"reference: {ds.attrs['reference']}\nmachine: "
                         f"{ds.attrs['machine']}, {ds.attrs['date']}", fontsize=7,
             color="0.3", va="bottom")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
