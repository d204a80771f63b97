"""Figures from results and grid files (``coupler plot``), with matplotlib's Agg backend."""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from .post import is_grid_file, probe_series
from .results import open_results
from .schema import CaseError

__all__ = ["plot_file"]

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


def plot_file(path, out, variables: Sequence[str] = (), probes: Sequence[str] = ()) -> Path:
    """Plot a results file (probe time series, or profiles) or a grid file to PNG."""
    ds = open_results(path)
    plt = _pyplot()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if is_grid_file(ds):
        fig = _plot_grid(ds, plt)
    else:
        node_vars = [n for n, v in ds.data_vars.items() if v.dims == ("time", "node")]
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


def _plot_grid(ds, plt):
    from matplotlib.collections import LineCollection, PolyCollection

    x = ds["x"].values
    dim = x.shape[1]
    verts = ds["facet_vertices"].values
    off = ds["facet_vertex_offsets"].values
    frac = ds["fracture"].values if "fracture" in ds else np.full(off.size - 1, -1)
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    if dim == 2:
        segs = [verts[off[k]:off[k + 1]] for k in range(off.size - 1)]
        colors = ["tab:red" if f >= 0 else "0.5" for f in frac]
        widths = [2.0 if f >= 0 else 0.6 for f in frac]
        ax.add_collection(LineCollection(segs, colors=colors, linewidths=widths))
        ax.plot(x[:, 0], x[:, 1], ".", ms=2, color="tab:blue")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    else:
        # a slice through the middle of z: facets crossing it drawn in plan view
        zmid = 0.5 * (verts[:, 2].min() + verts[:, 2].max())
        polys, colors = [], []
        for k in range(off.size - 1):
            p = verts[off[k]:off[k + 1]]
            if p[:, 2].min() <= zmid <= p[:, 2].max() and np.ptp(p[:, 2]) > 0:
                polys.append(p[:, :2])
                colors.append("tab:red" if frac[k] >= 0 else "0.6")
        ax.add_collection(PolyCollection(polys, facecolors="none", edgecolors=colors,
                                         linewidths=0.6))
        sel = np.abs(x[:, 2] - zmid) <= np.ptp(x[:, 2]) / 2 + 1e-12
        ax.plot(x[sel, 0], x[sel, 1], ".", ms=2, color="tab:blue")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"facets crossing z = {zmid:.4g} m")
    ax.set_aspect("equal")
    ax.autoscale()
    fig.suptitle(ds.attrs.get("grid_description", "grid"))
    fig.tight_layout()
    return fig
