"""The desiccation figures of the README, from results files of the desiccation cases.

- ``docs/desiccation_patterns.png``: plan views of the final crack patterns side by
  side (the seed's Fig. 11b analog), each titled with its thickness, node spacing, crack
  initiation time and mean crack spacing (one panel per thickness, disk and node
  spacing: the first random grid given of each, runs stopped at initiation left out);
- ``docs/desiccation_spacing.png``: mean crack spacing against thickness (Fig. 12
  analog), every run a point, with the seed's simulated spacings (47.2 and 51.9 mm at
  8 mm, 98.8 and 101.3 mm at 16 mm, two node densities each);
- a Markdown table of the measures on standard output (the README's table), with the
  top face's spacing also measured with the cracks less than 2 l_m apart counted as one
  (``coupler.cracks.merge_cracks``: two cracks one Voronoi cell apart, a grid-scale
  check);
- with ``--detail RESULTS.nc`` (one of the results given): ``docs/NAME_detail.png``,
  the centre of that disk's top face as measured and with those cracks merged;
- with ``--so-far RESULTS.nc`` (a run stopped inside its cascade, with its restart file
  beside it): ``docs/NAME_so_far.png``, the plan view of the cracks it had made where
  its restart file stands, and their spacing (a long cascade's progress, measured as
  the finished runs are).

The script measures the final damage both ways, whatever the case's own measure: the
spacing of the cracks seen on the top face, the drying face a photograph shows
(``post.crack_surface: top``, the cases' measure), and that of every crack projected
through the thickness: the results' case is set up again for its grid, and the final
damage is measured with :func:`coupler.cracks.crack_summary`.

Usage: ``.venv/bin/python scripts/desiccation_figures.py RESULTS.nc ... [--out docs]
[--name desiccation] [--detail RESULTS.nc] [--so-far RESULTS.nc]`` (each file written by ``coupler run cases/desiccation_*.yaml``;
``--name`` prefixes the figures' file names: ``NAME_patterns.png``, ``NAME_spacing.png``).
"""
from __future__ import annotations

import argparse
import os
import platform
import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from coupler import load_text, prepare  # noqa: E402
from coupler.cracks import crack_summary, mean_crack_spacing, merge_cracks, run_settings  # noqa: E402
from coupler.results import open_results  # noqa: E402

SEED_SPACING = {0.008: (47.2e-3, 51.9e-3), 0.016: (98.8e-3, 101.3e-3)}
MEASURES = ("crack_initiation_time", "saturation_at_initiation",
            "vertical_strain_at_initiation", "mean_crack_spacing", "crack_network_fraction",
            "crack_triple_junctions")


def summary(path) -> dict:
    ds = open_results(path)
    out = {"file": str(path), **run_settings(ds)}
    for m in MEASURES:
        out[m] = float(ds[m].values) if m in ds else np.nan
    out["top_spacing"] = out["through_spacing"] = out["merged_spacing"] = np.nan
    if "damage" in ds and np.isfinite(out["mean_crack_spacing"]):
        grid = prepare(load_text(ds.attrs["case"])).grid
        broken = ds["damage"].values[-1] >= out["crack_damage"]
        top = crack_summary(grid, broken, surface="top")
        out["top_spacing"] = top["spacing"]
        out["merged_spacing"] = mean_crack_spacing(          # cracks one cell apart as one
            top["crack"], top["inside"], top["pixel"], merge=2 * out["l_m"])["spacing"]
        out["top"] = top
        out["through_spacing"] = crack_summary(grid, broken)["spacing"]
    out["plan"] = ds["crack_plan"].values if "crack_plan" in ds else None
    out["extent"] = ((float(ds.plan_x[0]), float(ds.plan_x[-1]), float(ds.plan_y[0]),
                      float(ds.plan_y[-1])) if "crack_plan" in ds else None)
    return out


def detail(r: dict, out: Path, half: float = 0.06) -> None:
    """The centre of one run's top face (a square 2 ``half`` [m] wide) as measured and
    with the cracks less than 2 l_m apart merged (:func:`coupler.cracks.merge_cracks`):
    where the two differ, the pattern is resolved by few Voronoi cells."""
    top = r["top"]
    merged = merge_cracks(top["crack"], top["pixel"], 2 * r["l_m"]) & top["inside"]
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 5.4), sharey=True)
    for ax, band, what, sp in ((axes[0], None, "the cracks on the top face",
                                r["top_spacing"]),
                               (axes[1], merged, f"cracks < 2 $l_m$ = {2e3 * r['l_m']:g} mm "
                                "apart as one (red)", r["merged_spacing"])):
        _plan_panel(ax, top["crack"], top["extent"], band)
        x0, x1, y0, y1 = (1e3 * v for v in top["extent"])
        ax.set_xlim(0.5 * (x0 + x1) - 1e3 * half, 0.5 * (x0 + x1) + 1e3 * half)
        ax.set_ylim(0.5 * (y0 + y1) - 1e3 * half, 0.5 * (y0 + y1) + 1e3 * half)
        ax.set_title(f"{what}: spacing {_mm(sp)} mm", fontsize=9)
    axes[0].set_ylabel("y [mm]")
    fig.suptitle(f"{1e3 * r['thickness']:g} mm, $l_m$ = {1e3 * r['l_m']:g} mm{_disk(r)} "
                 f"({r['nodes']} nodes): the centre of the disk (spacings of the whole top face)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def patterns(rows, out: Path) -> None:
    """One panel per disk, thickness, node spacing and hold of the base (the first random
    grid given of each: further draws of the same disk show in the spacing plot and the
    table)."""
    seen, kept = set(), []
    for r in rows:
        key = (r["thickness"], r["l_m"], r["diameter"], r.get("base_law"), r.get("base_yield"),
               r.get("base_bond"), r.get("interface_slip"))
        if r["plan"] is not None and not r["stopped_at_initiation"] and key not in seen:
            seen.add(key)
            kept.append(r)
    rows = kept
    if not rows:
        print(f"{out}: not written, no run given that cracked (runs stopped at their first "
              "crack show no pattern)")
        return
    tall = any(_base(r) for r in rows)            # a third line in the titles
    fig, axes = plt.subplots(1, len(rows), figsize=(4.2 * len(rows), 5.0 if tall else 4.6),
                             squeeze=False)
    for ax, r in zip(axes[0], rows):
        _plan_panel(ax, r["plan"], r["extent"])
        ax.set_title(f"{1e3 * r['thickness']:g} mm, $l_m$ = {1e3 * r['l_m']:g} mm"
                     f"{_disk(r)} ({r['nodes']} nodes){_base(r)}\n"
                     f"initiation {r['crack_initiation_time'] / 86400:.1f} d, "
                     f"spacing {1e3 * r['mean_crack_spacing']:.0f} mm", fontsize=9)
    axes[0][0].set_ylabel("y [mm]")
    seen = {r["crack_surface"] for r in rows}
    what = (f"broken facets seen on the {seen.pop()} face" if len(seen) == 1 and None not in seen
            else "broken facets")
    title = f"Desiccation crack patterns in plan view ({what}), drying from the top"
    fig.suptitle(textwrap.fill(title, 50 * len(rows)), fontsize=10)   # one panel: 2 lines
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")


def _plan_panel(ax, crack, extent, band=None) -> None:
    """A plan view of cracks (pixels, ``crack_summary``'s image) in mm, with the disk's
    outline; ``band`` (an image of the same pixels), under the cracks in light red."""
    x0, x1, y0, y1 = (1e3 * v for v in extent)
    rgb = np.ones(np.shape(crack) + (3,))
    if band is not None:
        rgb[np.asarray(band, bool)] = (1.0, 0.7, 0.7)
    rgb[np.asarray(crack, bool)] = 0.0           # (the results' crack_plan is 0/1 numbers)
    ax.imshow(rgb.transpose(1, 0, 2), origin="lower", extent=(x0, x1, y0, y1),
              interpolation="nearest")
    ax.add_patch(plt.Circle((0.5 * (x0 + x1), 0.5 * (y0 + y1)), 0.5 * (x1 - x0),
                            fill=False, lw=0.8, color="0.5"))
    ax.set_xlabel("x [mm]")
    ax.set_aspect("equal")


def spacing_plot(rows, out: Path) -> None:
    rows = [r for r in rows if np.isfinite(r["top_spacing"])]
    fig, ax = plt.subplots(figsize=(5.2, 4.0))
    H = np.array([1e3 * r["thickness"] for r in rows])
    top = np.array([1e3 * r["top_spacing"] for r in rows])
    ax.plot(H, top, "o", color="C0", label="this project: cracks on the top face "
                                           "(each run a point)")
    s = np.array([1e3 * r["through_spacing"] for r in rows])
    ax.plot(H, s, "^", color="C1", mfc="none",
            label="this project: every crack, projected")
    m = np.array([1e3 * r["merged_spacing"] for r in rows])
    ax.plot(H + 0.25, m, "x", color="0.4", ms=5,
            label="this project: top face, cracks < 2 $l_m$ apart as one")
    for r, x, y in zip(rows, H, top):
        if _disk(r):                 # a smaller disk than the seed's: say so at its point
            ax.annotate(_disk(r)[2:], (x, y), xytext=(-6, -3), textcoords="offset points",
                        fontsize=7, color="0.3", ha="right")
    for h, vals in SEED_SPACING.items():
        ax.plot([1e3 * h] * len(vals), [1e3 * v for v in vals], "s", mfc="none", color="C3",
                label="seed (two node densities)" if h == 0.008 else None)
    ax.set_xlabel("thickness [mm]")
    ax.set_ylabel("mean crack spacing [mm]")
    ax.set_xlim(0, 18)
    ax.set_ylim(0, None)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Mean crack spacing (Colina–Roux) vs thickness", fontsize=10)
    fig.text(0.01, 0.01, "reference: the seed's simulated spacings (its §4.3); runs: "
                         f"cases/desiccation_*.yaml, {platform.machine()}, "
                         f"{os.cpu_count()} cores", fontsize=6, color="0.4")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")


def _mm(v) -> str:
    return f"{1e3 * v:.1f}" if np.isfinite(v) else "–"


def _disk(r) -> str:
    """The disk's diameter in a title, where it is not the seed's 225 mm."""
    d = r["diameter"]
    return "" if not np.isfinite(d) or abs(d - 0.225) < 1e-9 else f", disk {1e3 * d:.0f} mm"


def _base(r) -> str:
    """The base's hold in a title, where it is not the cases' secant caps."""
    law, tau = r.get("base_law"), r.get("base_yield")
    if r.get("base_bond") == "interface" and law is None:    # the seed's rigid sheet
        w_c = r.get("interface_slip")
        return ("\nrigid sheet, breakable elements to it"
                + (f", $w_c$ = {1e3 * w_c:g} mm" if isinstance(w_c, float) else ""))
    if law in (None, "secant"):
        return ""
    held = f", τ_y = {tau / 1e3:g} kPa" if isinstance(tau, float) else ""
    return f"\n{law.replace('/', ' at the ')}{held}"


def so_far(path, out: Path) -> dict:
    """The cracks of an unfinished run where its restart file stands: the case set up
    again, the lattice restored from the restart file, its damage measured and drawn as
    the finished runs' are (top face and through the thickness)."""
    from coupler.restart import load, restart_path, stands

    ds = open_results(path)
    settings = run_settings(ds)
    setup = prepare(load_text(ds.attrs["case"]))
    state = load(restart_path(path), setup.case)
    setup.mechanics.restore(state["mechanics"])
    broken = setup.mechanics.get_value("damage") >= settings["crack_damage"]
    top = crack_summary(setup.grid, broken, surface="top")
    through = crack_summary(setup.grid, broken)
    where = stands(state)
    fig, ax = plt.subplots(figsize=(5.6, 6.0))
    _plan_panel(ax, top["crack"], top["extent"])
    ax.set_ylabel("y [mm]")
    ax.set_title(f"{1e3 * settings['thickness']:g} mm, $l_m$ = {1e3 * settings['l_m']:g} mm"
                 f"{_disk(settings)} ({settings['nodes']} nodes), part-way through its "
                 f"cracking\n{int(broken.sum())} elements broken, spacing so far "
                 f"{1e3 * top['spacing']:.1f} mm (top face)", fontsize=9)
    fig.text(0.01, 0.01, f"{Path(path).name}: restart file written {where}", fontsize=5,
             color="0.4", wrap=True)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")
    return {"file": str(path), "where": where, "broken": int(broken.sum()),
            "top_spacing": top["spacing"], "through_spacing": through["spacing"],
            "network_fraction": top["largest_fraction"],
            "triple_junctions": top["triple_junctions"]}


def table(rows) -> str:
    lines = ["| thickness | disk | l_m | grid seed | nodes | initiation [d] "
             "| S at initiation | vertical strain | spacing, top face [mm] "
             "| through the thickness [mm] | top face, cracks < 2 l_m apart as one [mm] "
             "| seed spacing [mm] | in one network |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        seed = SEED_SPACING.get(round(r["thickness"], 3))
        lines.append(
            f"| {1e3 * r['thickness']:g} mm | {1e3 * r['diameter']:.0f} mm "
            f"| {1e3 * r['l_m']:g} mm | {r['grid_seed'] if r['grid_seed'] is not None else '–'} "
            f"| {r['nodes']} "
            f"| {r['crack_initiation_time'] / 86400:.2f} | {r['saturation_at_initiation']:.3f} "
            f"| {100 * r['vertical_strain_at_initiation']:.2f} % "
            f"| {_mm(r['top_spacing'])} | {_mm(r['through_spacing'])} "
            f"| {_mm(r['merged_spacing'])} "
            f"| {' / '.join(f'{1e3 * v:.1f}' for v in seed) if seed else '–'} "
            + ("| stopped at initiation |" if r["stopped_at_initiation"]
               else f"| {100 * r['crack_network_fraction']:.0f} % |"))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", nargs="*", type=Path)
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "docs")
    p.add_argument("--name", default="desiccation", help="prefix of the figures' file names")
    p.add_argument("--detail", type=Path, metavar="RESULTS.nc",
                   help="one of the results: NAME_detail.png, the centre of its top face "
                        "as measured and with cracks less than 2 l_m apart merged")
    p.add_argument("--so-far", type=Path, metavar="RESULTS.nc",
                   help="an unfinished run: the cracks where its restart file stands")
    args = p.parse_args(argv)
    try:
        _figures(args, p)
    except BlockingIOError as exc:     # a results file still being written
        p.exit(2, f"error: {exc}\n")


def _figures(args, p) -> None:
    if args.detail is not None and args.detail.resolve() not in {f.resolve() for f in
                                                                 args.results}:
        p.error(f"--detail {args.detail}: not one of the results given")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.so_far is not None:
        r = so_far(args.so_far, args.out / f"{args.name}_so_far.png")
        print(f"{r['file']}: {r['broken']} elements broken, spacing so far "
              f"{_mm(r['top_spacing'])} mm on the top face, {_mm(r['through_spacing'])} mm "
              f"through the thickness, {100 * r['network_fraction']:.0f} % in one network, "
              f"{r['triple_junctions']} triple junctions; restart file written {r['where']}")
    if not args.results:
        return
    rows = sorted((summary(f) for f in args.results),
                  key=lambda r: (r["thickness"], -r["l_m"], -r["diameter"],
                                 r["grid_seed"] if r["grid_seed"] is not None else -1))
    patterns(rows, args.out / f"{args.name}_patterns.png")
    if args.detail is not None:
        one = next(r for r in rows if Path(r["file"]).resolve() == args.detail.resolve())
        if "top" not in one:
            p.error(f"--detail {args.detail}: no crack pattern to show (not cracked, or "
                    "stopped at its first crack)")
        detail(one, args.out / f"{args.name}_detail.png")
    spacing_plot(rows, args.out / f"{args.name}_spacing.png")
    print(table(rows))


if __name__ == "__main__":
    main()
