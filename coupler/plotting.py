"""Figures from results and grid files (``coupler plot``), with matplotlib's Agg backend."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from .post import is_grid_file, probe_series
from .results import open_results
from .schema import CaseError

__all__ = ["plot_file", "plot_files"]

_DAY = 86400.0


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _time_axis(t: np.ndarray):
    if t.size and t[-1] >= 2 * _DAY:
        return t / _DAY, "time [d]"
    if t.size and t[-1] >= 2 * 3600:
        return t / 3600.0, "time [h]"
    return t, "time [s]"


def _component(ds, name: str):
    """``stress_zz``-style names: a component of a (time, node, dim[, dim2]) variable."""
    import re

    m = re.fullmatch(r"(\w+?)_([xyz])([xyz]?)", name)
    if name in ds or not m or m.group(1) not in ds:
        return None
    base = ds[m.group(1)]
    idx = ["xyz".index(c) for c in (m.group(2) + m.group(3))]
    if base.ndim != 2 + len(idx) or base.dims[:2] != ("time", "node"):
        return None
    sel = {d: i for d, i in zip(base.dims[2:], idx)}
    v = base.isel(sel)
    v.attrs = dict(base.attrs, long_name=f"{base.attrs.get('long_name', m.group(1))}, {name}")
    return v


def _with_components(ds, names):
    for n in names:
        if n not in ds:
            v = _component(ds, n)
            if v is not None:
                ds[n] = v
    return ds


def _plot_overlay(paths, out, variables, probes) -> Path:
    """Probe time series of several results files, one line per file and probe."""
    plt = _pyplot()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    dsets = [_with_components(open_results(p), variables) for p in paths]
    names = list(variables) or [n for n, v in dsets[0].data_vars.items()
                                if v.dims == ("time", "node")]
    fig, axes = plt.subplots(len(names), 1, figsize=(6.4, 2.4 * len(names) + 0.6),
                             sharex=True, squeeze=False)
    for ds, path in zip(dsets, paths):
        if "probe" not in ds:
            raise CaseError("--probe", f"{path} has no probes")
        t, label = _time_axis(ds["time"].values)
        for ax, name in zip(axes[:, 0], names):
            if name not in ds:
                raise CaseError("--var", f"{path} has no variable {name!r}")
            for pr in probes or [str(p) for p in ds["probe"].values]:
                tag = ds.attrs.get("overrides") or ds.attrs.get("case_name", str(path))
                ax.plot(t, probe_series(ds, pr, name), label=f"{pr}: {tag}")
            ax.set_ylabel(f"{name.replace('_', ' ')} [{ds[name].attrs.get('units', '')}]")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize="x-small")
    axes[-1, 0].set_xlabel(label)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def plot_files(paths: Sequence, out, variables: Sequence[str] = (),
               probes: Sequence[str] = (), kind: str = "auto") -> Path:
    """Plot one or more results files to PNG.

    ``kind``: ``auto`` (probe time series or profiles; load–displacement when the file
    has a load), ``cracks`` (plan view of the broken facets), ``load`` (load against
    load displacement, one curve per file), ``fields``.
    """
    paths = list(paths)
    if len(paths) == 1 and kind == "auto":
        from .post import is_study_file

        ds = open_results(paths[0])
        if is_study_file(ds):            # a `coupler study` dataset: its chart again
            from .study import plot_study

            return plot_study(ds, out)
    if kind in ("auto", "fields") and len(paths) > 1 and (variables or probes):
        return _plot_overlay(paths, out, variables, probes)
    if kind == "auto" and len(paths) > 1:
        kind = "load"
    if kind == "load":
        return _plot_load(paths, out)
    if len(paths) != 1:
        raise CaseError("plot", f"{kind} plots take one file, got {len(paths)}")
    if kind == "cracks":
        return _plot_cracks(paths[0], out)
    return plot_file(paths[0], out, variables, probes, auto=(kind == "auto"))


def _plot_load(paths, out) -> Path:
    plt = _pyplot()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for p in paths:
        ds = open_results(p)
        if "load" not in ds or "load_displacement" not in ds:
            raise CaseError("plot", f"{p} has no load and load_displacement")
        label = ds.attrs.get("overrides") or ds.attrs.get("case_name", str(p))
        ax.plot(ds["load_displacement"].values * 1e3, ds["load"].values * 1e-3, label=label)
    ax.set_xlabel("displacement [mm]")
    ax.set_ylabel("load [kN]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def _plot_cracks(path, out) -> Path:
    """Broken facets at the last output time in plan view (3-D) or in the plane (2-D)."""
    from matplotlib.collections import LineCollection, PolyCollection

    from geometry import Grid

    ds = open_results(path)
    if "damage" not in ds:
        raise CaseError("plot", f"{path} has no damage: not a mechanics result")
    plt = _pyplot()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    grid = Grid.from_dataset(_grid_part(ds, path))
    damage = ds["damage"].values[-1]
    broken = np.flatnonzero(damage >= 1.0)
    fig, ax = plt.subplots(figsize=(6.0, 6.0))
    off, verts = grid.facet_vertex_offsets, grid.facet_vertices
    if grid.dim == 2:
        segs = [verts[off[k]:off[k + 1]] for k in broken]
        ax.add_collection(LineCollection(segs, colors="k", linewidths=1.5))
        partial = np.flatnonzero((damage > 0) & (damage < 1))
        ax.add_collection(LineCollection([verts[off[k]:off[k + 1]] for k in partial],
                                         colors="tab:orange", linewidths=0.6))
        ax.set_ylabel("y [m]")
    else:
        polys = [verts[off[k]:off[k + 1], :2] for k in broken]
        ax.add_collection(PolyCollection(polys, facecolors="0.2", edgecolors="k",
                                         linewidths=0.2, alpha=0.5))
        ax.set_ylabel("y [m]")
    lo, hi = grid.bounds
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    t = ds["time"].values[-1]
    ax.set_title(f"{ds.attrs.get('case_name', '')}: {broken.size} broken facets at t = {t:.4g} s")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def _grid_part(ds, path):
    """The grid of a results file: results files keep only part of it, so rebuild it
    from the case text they carry."""
    from .case import load_text
    from .grids import build_grid

    case = load_text(ds.attrs["case"])
    return build_grid(case.config["grid"]).to_dataset()


def plot_file(path, out, variables: Sequence[str] = (), probes: Sequence[str] = (),
              auto: bool = True) -> Path:
    """Plot a results file (probe time series, or profiles) or a grid file to PNG.

    With ``auto``, a file with a load is drawn as a load–displacement curve and a
    mechanics result without node fields as a crack pattern."""
    ds = open_results(path)
    plt = _pyplot()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if auto and "load" in ds and "load_displacement" in ds and not variables and not probes:
        plt.close("all")
        return _plot_load([path], out)
    if is_grid_file(ds):
        fig = _plot_grid(ds, plt)
    else:
        ds = _with_components(ds, variables)
        node_vars = [n for n, v in ds.data_vars.items() if v.dims == ("time", "node")]
        if auto and not node_vars and "damage" in ds:
            plt.close("all")
            return _plot_cracks(path, out)
        chosen = list(variables) or node_vars
        for name in chosen:
            if name not in ds:
                raise CaseError("--var", f"unknown variable {name!r}; available: "
                                         f"{', '.join(node_vars)}")
            if ds[name].dims != ("time", "node"):
                raise CaseError("--var", f"{name} has dims {ds[name].dims}; only node "
                                         f"fields (time, node) are plotted")
        if not chosen:
            raise CaseError("--var", "the file has no node fields to plot")
        have_probes = "probe" in ds
        if probes and not have_probes:
            raise CaseError("--probe", "the results file has no probes")
        if have_probes:
            names = [str(p) for p in ds["probe"].values]
            for p in probes:
                if p not in names:
                    raise CaseError("--probe", f"unknown probe {p!r}; probes: {', '.join(names)}")
            fig = _plot_probes(ds, plt, chosen, list(probes) or names)
        else:
            fig = _plot_profiles(ds, plt, chosen)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def _plot_probes(ds, plt, variables, probes):
    t, label = _time_axis(ds["time"].values)
    fig, axes = plt.subplots(len(variables), 1, figsize=(6.4, 2.4 * len(variables) + 0.6),
                             sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], variables):
        for p in probes:
            ax.plot(t, probe_series(ds, p, name), marker=".", label=p)
        v = ds[name]
        ax.set_ylabel(f"{name.replace('_', ' ')} [{v.attrs.get('units', '')}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    axes[-1, 0].set_xlabel(label)
    fig.suptitle(f"{ds.attrs.get('case_name', '')}: probes")
    fig.tight_layout()
    return fig


def _plot_profiles(ds, plt, variables):
    x = ds["x"].values
    axis = int(np.argmax(np.ptp(x, axis=0)))
    order = np.argsort(x[:, axis])
    t = ds["time"].values
    picks = np.unique(np.linspace(0, t.size - 1, min(t.size, 6)).round().astype(int))
    fig, axes = plt.subplots(1, len(variables), figsize=(3.6 * len(variables) + 0.6, 4.2),
                             sharey=True, squeeze=False)
    for ax, name in zip(axes[0], variables):
        for k in picks:
            ax.plot(ds[name].values[k, order], x[order, axis], label=f"t = {t[k]:.3g} s")
        ax.set_xlabel(f"{name.replace('_', ' ')} [{ds[name].attrs.get('units', '')}]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel(f"{'xyz'[axis]} [m]")
    axes[0, -1].legend(fontsize="small")
    fig.suptitle(f"{ds.attrs.get('case_name', '')}: profiles")
    fig.tight_layout()
    return fig


def _slice_segments(verts, off, z0):
    """Segments where the facet polygons cross the plane z = z0, and their facets."""
    counts = np.diff(off)
    owner = np.repeat(np.arange(counts.size), counts)
    nxt = np.arange(verts.shape[0]) + 1
    nxt[off[1:] - 1] = off[:-1]
    za, zb = verts[:, 2] - z0, verts[nxt, 2] - z0
    cut = (za > 0) != (zb > 0)
    t = za[cut] / (za[cut] - zb[cut])
    pts = verts[cut] + t[:, None] * (verts[nxt][cut] - verts[cut])
    own = owner[cut]
    order = np.argsort(own, kind="stable")
    pts, own = pts[order], own[order]
    first = np.concatenate([[True], own[1:] != own[:-1]])
    start = np.flatnonzero(first)
    two = np.diff(np.concatenate([start, [own.size]])) == 2    # convex facets: 2 points
    start = start[two]
    return np.stack([pts[start, :2], pts[start + 1, :2]], axis=1), own[start]


def _plot_grid(ds, plt):
    import textwrap

    from matplotlib.collections import LineCollection, PolyCollection

    x = ds["x"].values
    dim = x.shape[1]
    verts = ds["facet_vertices"].values
    off = ds["facet_vertex_offsets"].values
    frac = ds["fracture"].values if "fracture" in ds else np.full(off.size - 1, -1)
    title = textwrap.fill(ds.attrs.get("grid_description", "grid"), 70)
    if dim == 2:
        fig, ax = plt.subplots(figsize=(6.4, 6.0))
        segs = verts.reshape(-1, 2, 2)
        colors = np.where(frac >= 0, "tab:red", "0.55")
        widths = np.where(frac >= 0, 2.0, 0.6)
        ax.add_collection(LineCollection(segs, colors=colors, linewidths=widths))
        ax.plot(x[:, 0], x[:, 1], ".", ms=2, color="tab:blue")
        axes = [ax]
    else:
        fig, axes = plt.subplots(1, 2, figsize=(11.0, 5.6))
        z0 = 0.5 * (x[:, 2].min() + x[:, 2].max())
        segs, owner = _slice_segments(verts, off, z0)
        hit = frac[owner] >= 0
        axes[0].add_collection(LineCollection(segs[~hit], colors="0.55", linewidths=0.6))
        axes[0].add_collection(LineCollection(segs[hit], colors="tab:red", linewidths=1.6))
        near = np.abs(x[:, 2] - z0) < 0.5 * np.median(ds["length"].values)
        axes[0].plot(x[near, 0], x[near, 1], ".", ms=2, color="tab:blue")
        axes[0].set_title(f"cells cut by z = {z0:.4g} m (fracture facets red)")
        marked = np.flatnonzero(frac >= 0)
        polys = [verts[off[k]:off[k + 1], :2] for k in marked[:20000]]
        cmap = plt.get_cmap("tab10")
        axes[1].add_collection(PolyCollection(polys, facecolors=[cmap(frac[k] % 10) for k in
                                                                 marked[:20000]],
                                              edgecolors="k", linewidths=0.2, alpha=0.6))
        axes[1].set_title(f"fracture facets in plan view ({marked.size})")
        pts = np.vstack([x, verts])
        lo, hi = pts.min(0), pts.max(0)
        axes[1].set_xlim(lo[0], hi[0] if hi[0] > lo[0] else lo[0] + 1.0)
        axes[1].set_ylim(lo[1], hi[1] if hi[1] > lo[1] else lo[1] + 1.0)
    for ax in axes:
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
        ax.autoscale()
    fig.suptitle(title, fontsize="medium")
    fig.tight_layout()
    return fig
