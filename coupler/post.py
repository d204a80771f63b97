"""Post-processing helpers on results datasets: summaries and probe time series."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .results import open_results

__all__ = ["describe", "probe_series", "is_grid_file", "fracture_series"]

_STATIC = {"x", "element_nodes", "volume", "area", "facet_centroid", "probe", "probe_x",
           "probe_node", "time"}


def is_grid_file(ds) -> bool:
    return "time" not in ds.dims and "element_nodes" in ds


def is_study_file(ds) -> bool:
    """A dataset written by ``coupler study`` (one row per run)."""
    return "run" in ds.dims and "study" in ds.attrs


def probe_series(ds, probe: str, name: str) -> np.ndarray:
    """Time series of node variable ``name`` at the node nearest ``probe``."""
    if "probe" not in ds:
        raise KeyError("the results file has no probes")
    names = [str(p) for p in ds["probe"].values]
    if probe not in names:
        raise KeyError(f"unknown probe {probe!r}; probes: {', '.join(names)}")
    node = int(ds["probe_node"].values[names.index(probe)])
    return ds[name].isel(node=node).values


def fracture_series(ds) -> dict[str, np.ndarray]:
    """Time series of the flow's fracture cells, from a results dataset.

    ``cells`` (nt,): number of fracture cells; ``pressure`` (nt,) [Pa]: the highest
    fracture-cell liquid pressure (the injection pressure when fluid is injected into
    the network); ``pressure_min`` (nt,) [Pa]: the lowest; ``extent`` (nt,) [m]: the
    spread of the fracture cells' facet centroids along their principal direction (a
    straight crack's length); ``volume`` (nt,) [m³]: the liquid the fracture cells
    hold, ``Σ A b S``. Raises KeyError without fracture variables.
    """
    for name in ("fracture_liquid_pressure", "fracture_aperture", "fracture_saturation"):
        if name not in ds:
            raise KeyError(f"the results file has no {name} (flow.fractures)")
    p = ds["fracture_liquid_pressure"].values
    b = ds["fracture_aperture"].values
    S = ds["fracture_saturation"].values
    area, xc = ds["area"].values, ds["facet_centroid"].values
    nt = p.shape[0]
    out = {k: np.full(nt, np.nan) for k in ("pressure", "pressure_min", "extent", "volume")}
    out["cells"] = np.zeros(nt, dtype=np.int64)
    for k in range(nt):
        on = np.isfinite(b[k])
        out["cells"][k] = int(on.sum())
        if not on.any():
            continue
        out["pressure"][k], out["pressure_min"][k] = np.max(p[k, on]), np.min(p[k, on])
        out["volume"][k] = float(np.sum(area[on] * b[k, on] * S[k, on]))
        out["extent"][k] = 0.0
        if on.sum() > 1:
            x = xc[on] - xc[on].mean(axis=0)
            axis = np.linalg.svd(x, full_matrices=False)[2][0]   # principal direction
            out["extent"][k] = float(np.ptp(x @ axis))
    return out


def _fracture_lines(ds) -> list[str]:
    try:
        f = fracture_series(ds)
    except KeyError:
        return []
    if not f["cells"].any():
        return ["  fracture cells: none"]
    t = ds["time"].values
    k = int(np.nanargmax(f["pressure"]))
    return ["  fracture cells (flow.fractures):",
            f"    cells {f['cells'][0]} at t = {t[0]:g} s, {f['cells'][-1]} at the end; extent "
            f"{f['extent'][0]:.4g} → {f['extent'][-1]:.4g} m",
            f"    highest fracture pressure {f['pressure'][k]:.6g} Pa at t = {t[k]:g} s; "
            f"liquid held at the end {f['volume'][-1]:.4g} m3"]


def describe(path) -> str:
    """A human-readable summary of a results or grid file (``coupler info``)."""
    ds = open_results(path)
    lines = [f"{path}"]
    a = ds.attrs
    if is_study_file(ds):
        return "\n".join(lines + _study_lines(ds))
    if is_grid_file(ds):
        lines.append(f"  grid: {ds.sizes['node']} nodes, {ds.sizes['element']} connections, "
                     f"{ds.sizes['dim']}-D, {ds.sizes.get('boundary_facet', 0)} boundary facets")
        if a.get("grid_description"):
            lines.append(f"  made as: {a['grid_description']}")
        lines.append(f"  total volume: {float(ds['volume'].sum()):.6g} m3")
        if "fracture" in ds:
            f = ds["fracture"].values
            lines.append(f"  fracture connections: {int((f >= 0).sum())}")
        return "\n".join(lines)
    lines.append(f"  case: {a.get('case_name', '?')}, status: {a.get('status', 'not closed: the run was killed or is still going')}, "
                 f"software {a.get('software', '?')} {a.get('software_version', '?')}"
                 + (f", on {a['processes']} process{'es' if str(a['processes']) != '1' else ''}"
                    if "processes" in a else ""))
    if a.get("overrides"):
        lines.append(f"  overrides: {a['overrides']}")
    if a.get("resumed"):
        lines.append(f"  resumed {a['resumed']}")
    for kind in ("flow", "mechanics"):
        if a.get(f"{kind}_statistics"):
            lines.append(f"  {kind} work: {a[f'{kind}_statistics']}")
    from .restart import restart_path, where

    if a.get("status") != "completed" and restart_path(path).is_file():
        lines.append(f"  restart file: {restart_path(path).name} (`coupler run CASE -o "
                     f"{Path(path).name} --resume` goes on from it),\n    written "
                     f"{where(restart_path(path))}")
    lines.append(f"  grid: {ds.sizes['node']} nodes, {ds.sizes['element']} elements, "
                 f"{ds.sizes['dim']}-D")
    t = ds["time"].values
    if t.size:
        lines.append(f"  time: {t.size} output times, {t[0]:g} … {t[-1]:g} s")
    else:
        lines.append("  time: no output times")
    scalars = [n for n, v in ds.data_vars.items() if v.ndim == 0]
    fields = [n for n, v in ds.data_vars.items()
              if "time" in v.dims and n not in _STATIC]
    if fields:
        lines.append("  variables (at the last output time):")
        for n in fields:
            v = ds[n]
            last = v.isel(time=-1).values if t.size else np.array([np.nan])
            lines.append(f"    {n:18s} {str(v.dims):28s} [{v.attrs.get('units', '')}] "
                         f"{np.nanmin(last):.6g} … {np.nanmax(last):.6g}")
    if "probe" in ds and t.size:
        lines.append("  probes (at the last output time):")
        node_fields = [n for n in fields if ds[n].dims == ("time", "node")]
        for k, p in enumerate(ds["probe"].values):
            x = ", ".join(f"{c:g}" for c in ds["probe_x"].values[k])
            vals = ", ".join(f"{n} = {probe_series(ds, str(p), n)[-1]:.6g}"
                             for n in node_fields)
            lines.append(f"    {p} at ({x}) m, node {int(ds['probe_node'].values[k])}: {vals}")
    lines += _fracture_lines(ds)
    if scalars:
        lines.append("  results:")
        for n in scalars:
            v = ds[n]
            lines.append(f"    {n} = {float(v.values):.6g} {v.attrs.get('units', '')}".rstrip())
    return "\n".join(lines)


def _study_lines(ds) -> list[str]:
    """The runs of a study dataset as a table: series, label, wall time, value, error."""
    a = ds.attrs
    unit = ds["value"].attrs.get("units", "")
    out = [f"  study: {a['study']} ({a.get('description', '')}), {ds.sizes['run']} runs",
           f"  reference ({a.get('reference_kind', '?')}): {a.get('reference', '?')}",
           f"  machine: {a.get('machine', '?')}, {a.get('date', '?')}",
           f"  {'series':<34} {'run':<16} {'wall [s]':>9} {'value [' + unit + ']':>16} "
           f"{'error':>10}"]
    ref = int(a.get("reference_run", -1))
    for i in range(ds.sizes["run"]):
        mark = "  (reference)" if i == ref else (
            "" if ds["status"].values[i] == "completed" else f"  ({ds['status'].values[i]})")
        out.append(f"  {str(ds['series'].values[i]):<34} {str(ds['label'].values[i]):<16} "
                   f"{float(ds['wall_time'][i]):9.2f} {float(ds['value'][i]):16.6g} "
                   f"{float(ds['error'][i]):10.3g}{mark}")
    return out
