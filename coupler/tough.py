"""TOUGH decks in and out, through toughio.

- :func:`export_mesh`: a grid (or a results file's grid) as a TOUGH ``MESH`` file
  (ELEME and CONNE blocks), and with a results time an ``INCON`` file, so that the
  same Voronoi grid runs in TOUGH3, as the seed's TOUGH-RBSN did.
- :func:`import_deck`: the flow part of a TOUGH deck (MESH, ROCKS, PARAM, INCON, TIMES,
  GENER) as a case file and a grid file; EOS9-like decks become ``richards`` cases,
  EOS3/EOS4-like isothermal ones ``two-phase``; what the case cannot hold is named in
  the case file's header and in the returned notes.

TOUGH's element names have 5 characters: three letters and two digits here
(``AAA00``, ``AAA01``, …), room for 1 757 600 elements. Fixed-format records keep about
three to four significant digits of volumes, areas and distances.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .schema import CaseError

__all__ = ["element_labels", "MeshArrays", "mesh_blocks", "export_mesh", "import_deck", "ImportReport"]

_LETTERS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
MAX_ELEMENTS = 26 ** 3 * 100
#: TOUGH's marker of a boundary element: a volume this large (or none) holds its state
FIXED_VOLUME = 1e20
ATM = 101325.0


def element_labels(n: int) -> list[str]:
    """``n`` TOUGH element names of 5 characters, in order."""
    if n > MAX_ELEMENTS:
        raise CaseError("-o", f"{n} cells: TOUGH's 5-character names hold at most "
                              f"{MAX_ELEMENTS}")
    out = []
    for k in range(n):
        a, digits = divmod(k, 100)
        b, c3 = divmod(a, 26)
        c1, c2 = divmod(b, 26)
        out.append(f"{_LETTERS[c1]}{_LETTERS[c2]}{_LETTERS[c3]}{digits:02d}")
    return out


@dataclass(frozen=True)
class MeshArrays:
    """What a TOUGH mesh needs of a grid: node positions (n, dim) and volumes, the
    connections' node pairs, areas, node-to-facet distances (m, 2) and unit vectors."""
    x: np.ndarray
    volume: np.ndarray
    pairs: np.ndarray
    area: np.ndarray
    d: np.ndarray
    normal: np.ndarray

    @classmethod
    def of(cls, ds) -> MeshArrays:
        """From a grid file, or a results file (distances from the facet centroids)."""
        x = ds["x"].values
        pairs = ds["element_nodes"].values.astype(np.int64)
        vec = x[pairs[:, 1]] - x[pairs[:, 0]]
        normal = vec / np.linalg.norm(vec, axis=1)[:, None]
        if "d" in ds:
            d = ds["d"].values
        else:
            c = ds["facet_centroid"].values
            d = np.stack([np.einsum("md,md->m", c - x[pairs[:, 0]], normal),
                          np.einsum("md,md->m", x[pairs[:, 1]] - c, normal)], 1)
        return cls(x, ds["volume"].values, pairs, ds["area"].values, d, normal)


def mesh_blocks(grid: MeshArrays, material: str = "MATRX") -> dict:
    """The ELEME and CONNE blocks of ``grid`` as toughio parameters.

    Each connection's ISOT is the axis its normal is closest to; BETAX the cosine of
    the angle between gravity (−z, 2-D: −y) and the line from its first element to its
    second.
    """
    n, dim = grid.x.shape
    labels = element_labels(n)
    x = np.zeros((n, 3))
    x[:, :dim] = grid.x
    elements = {lab: {"material": material, "volume": float(v), "center": list(map(float, c))}
                for lab, v, c in zip(labels, grid.volume, x)}
    connections = {}
    for k, (i, j) in enumerate(grid.pairs):
        nk = grid.normal[k]
        connections[labels[i] + labels[j]] = {
            "permeability_direction": int(np.argmax(np.abs(nk))) + 1,
            "nodal_distances": [float(grid.d[k, 0]), float(grid.d[k, 1])],
            "interface_area": float(grid.area[k]),
            "gravity_cosine_angle": float(-nk[dim - 1]),
        }
    return {"elements": elements, "connections": connections}


def _incon(ds, labels, time_index: int) -> dict:
    """INCON records of a results file at one output time: EOS9's single variable
    (saturation below 1, else the liquid pressure) for a Richards results file, EOS3's
    (P, X_air, T) or (P_g, S_g + 10, T) for a two-phase one."""
    import yaml

    case = yaml.safe_load(ds.attrs.get("case", "")) or {}
    flow = case.get("flow", {})
    model = flow.get("model")
    S = ds["saturation"].values[time_index]
    phi = ds["porosity"].values[time_index] if "porosity" in ds else None
    records = {}
    if model == "richards":
        P = ds["liquid_pressure"].values[time_index]
        values = [[float(s)] if s < 1.0 else [float(p)] for s, p in zip(S, P)]
    elif model == "two-phase":
        T = float(flow["material"]["temperature"]) - 273.15
        Pg, Pl = (ds[v].values[time_index] for v in ("gas_pressure", "liquid_pressure"))
        X = ds["air_mass_fraction"].values[time_index]
        if np.any(S <= 0.0):
            raise CaseError("--time", "gas-only cells have no INCON record here (EOS3's "
                                      "single-phase gas)")
        values = [[float(pl), float(x), T] if s >= 1.0 else [float(pg), 1.0 - s + 10.0, T]
                  for s, pl, pg, x in zip(S, Pl, Pg, X)]
    else:
        raise CaseError("--time", f"an INCON needs a richards or two-phase results file, "
                                  f"not flow.model {model!r}")
    for k, lab in enumerate(labels):
        records[lab] = {"porosity": None if phi is None else float(phi[k]),
                        "values": values[k]}
    return {"initial_conditions": records}


def _output_time_nearest(ds, source: Path, time: float) -> int:
    """Index of the output time nearest ``time`` [s], which must lie within the
    results' output times."""
    if "time" not in ds.dims:
        raise CaseError("--time", f"{source} is a grid file: an INCON needs results")
    times = ds["time"].values
    if times.size == 0:
        raise CaseError("--time", f"{source} has no output times")
    if not (np.isfinite(time) and times[0] <= time <= times[-1]):
        raise CaseError("--time", f"{time:g} s is not within the output times of {source}, "
                                  f"{times[0]:g} … {times[-1]:g} s")
    return int(np.argmin(np.abs(times - time)))


def export_mesh(source: Path, output: Path, time: float | None = None) -> list[Path]:
    """Write ``output`` (MESH: ELEME and CONNE) from the grid of ``source`` (a grid or
    results file) and, with ``time`` (a results time [s]; nearest output), its INCON
    beside it (``output`` with suffix ``.incon``). Returns the files written."""
    import toughio
    import xarray as xr

    with xr.open_dataset(source, engine="h5netcdf") as ds:
        ds = ds.load()
    k = None if time is None else _output_time_nearest(ds, source, time)
    params = mesh_blocks(MeshArrays.of(ds))
    output.parent.mkdir(parents=True, exist_ok=True)
    toughio.write_input(output, params, file_format="tough", block="mesh")
    written = [output]
    if k is not None:
        incon = _incon(ds, list(params["elements"]), k)
        out = output.with_suffix(".incon")
        toughio.write_input(out, incon, file_format="tough", block="incon")
        written.append(out)
    return written


# ------------------------------------------------------------------ import
@dataclass
class ImportReport:
    """What :func:`import_deck` wrote and what it left out."""
    case: Path
    grid: Path
    model: str
    notes: list[str] = field(default_factory=list)


def _deck(path: Path) -> dict:
    import toughio

    try:
        params = toughio.read_input(path, file_format="tough")
    except Exception as exc:            # toughio raises bare errors on bad decks
        why = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        raise CaseError("DECK", f"{path}: not a TOUGH input file toughio can read "
                                f"({why})") from None
    if not params.get("elements"):
        mesh = path.parent / "MESH"
        if mesh.is_file():
            params.update(toughio.read_input(mesh, file_format="tough"))
    if not params.get("elements") or not params.get("connections"):
        raise CaseError("DECK", f"{path}: no ELEME and CONNE blocks (in the deck or a "
                                f"MESH file beside it)")
    return params


def _axes(normal: np.ndarray) -> np.ndarray:
    """(m, 2, 3) two unit vectors across each unit ``normal``."""
    helper = np.where(np.abs(normal[:, [0]]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    s = np.cross(normal, helper)
    s /= np.linalg.norm(s, axis=1)[:, None]
    return np.stack([s, np.cross(normal, s)], axis=1)


@dataclass
class _Mesh:
    """A TOUGH mesh split into the active elements and the fixed (boundary) ones."""
    labels: list
    x: np.ndarray
    volume: np.ndarray
    material: list
    active: np.ndarray
    pairs: np.ndarray         # (m, 2) element indices of each connection
    d: np.ndarray             # (m, 2) nodal distances
    area: np.ndarray


def _read_mesh(params) -> _Mesh:
    elements, connections = params["elements"], params["connections"]
    labels = list(elements)
    index = {lab: k for k, lab in enumerate(labels)}
    x, volume, material = [], [], []
    for lab in labels:
        e = elements[lab]
        if e.get("center") is None:
            raise CaseError("DECK", f"element {lab!r} has no coordinates (ELEME columns "
                                    f"51-80 or a COORD block): the grid needs them")
        x.append(e["center"])
        volume.append(e.get("volume") or 0.0)
        material.append(e.get("material"))
    width = len(labels[0])
    pairs, d, area = [], [], []
    for name, c in connections.items():
        a, b = name[:width], name[width:]
        if a not in index or b not in index:
            raise CaseError("DECK", f"connection {name!r} names an element not in ELEME")
        pairs.append((index[a], index[b]))
        d.append(c["nodal_distances"])
        area.append(c["interface_area"])
    volume = np.asarray(volume, dtype=float)
    active = (volume > 0) & (volume < FIXED_VOLUME)
    return _Mesh(labels, np.asarray(x, dtype=float), volume, material, active,
                 np.asarray(pairs, dtype=np.int64), np.asarray(d, dtype=float),
                 np.asarray(area, dtype=float))


def grid_of_mesh(mesh: _Mesh):
    """A :class:`geometry.Grid` of the active elements; each connection to a fixed
    element becomes a boundary facet of surface ``tough_LABEL``, its centroid D1 + D2
    from the active element towards the fixed one (the boundary state is held there,
    so the link spans what TOUGH's does)."""
    from geometry import Grid

    act = np.flatnonzero(mesh.active)
    new = np.full(len(mesh.labels), -1)
    new[act] = np.arange(act.size)
    a, b = mesh.pairs.T
    inner = mesh.active[a] & mesh.active[b]
    i, j, d = new[a[inner]], new[b[inner]], mesh.d[inner]
    swap = i > j
    i, j = np.where(swap, j, i), np.where(swap, i, j)
    d = np.where(swap[:, None], d[:, ::-1], d)
    xa = mesh.x[act]
    vec = xa[j] - xa[i]
    length = np.linalg.norm(vec, axis=1)
    if np.any(length <= 0):
        raise CaseError("DECK", "two connected elements share their coordinates")
    normal = vec / length[:, None]
    edge = mesh.active[a] ^ mesh.active[b]
    own = np.where(mesh.active[a[edge]], a[edge], b[edge])
    fixed = np.where(mesh.active[a[edge]], b[edge], a[edge])
    names = tuple(dict.fromkeys(f"tough_{mesh.labels[f].strip()}" for f in fixed))
    out = mesh.x[fixed] - mesh.x[own]
    out /= np.maximum(np.linalg.norm(out, axis=1), 1e-300)[:, None]
    span = mesh.d[edge].sum(axis=1)            # TOUGH's D1 + D2 of the link
    m = i.size
    return Grid(x=xa, volume=mesh.volume[act], centroid=xa.copy(),
                element_nodes=np.stack([i, j], 1), area=mesh.area[inner],
                facet_centroid=xa[i] + d[:, :1] * normal, normal=normal, length=length,
                d=d, facet_moments=np.zeros((m, 2)), facet_axes=_axes(normal),
                facet_vertex_offsets=np.zeros(m + 1, dtype=np.int64),
                facet_vertices=np.zeros((0, 3)), boundary_node=new[own],
                boundary_area=mesh.area[edge], boundary_normal=out,
                boundary_centroid=mesh.x[own] + span[:, None] * out,
                boundary_surface=np.array([names.index(f"tough_{mesh.labels[f].strip()}")
                                           for f in fixed], dtype=np.int64),
                surface_names=names, surface_aliases={"tough_fixed": names} if names else {},
                description="imported from a TOUGH mesh (ELEME, CONNE)")


def _eos(params, eos: str | None) -> str:
    if eos is not None:
        return eos
    nk = params.get("n_component")
    if nk is None:
        ic = (params.get("default") or {}).get("initial_condition") or []
        nk = 1 if len([v for v in ic if v is not None]) <= 1 else 2
    return "eos9" if nk == 1 else "eos3"


def _laws(rock: dict, default: dict, notes: list) -> tuple[dict, dict]:
    """Our capillary-pressure and relative-permeability sections of a rock (or the
    deck's defaults): TOUGH's van Genuchten ICP 7 and van Genuchten–Mualem IRP 7."""
    rp = rock.get("relative_permeability") or default.get("relative_permeability") or {}
    cp = rock.get("capillarity") or default.get("capillarity") or {}
    if rp.get("id") != 7 or cp.get("id") != 7:
        raise CaseError("DECK", f"relative permeability IRP {rp.get('id')} and capillary "
                                f"pressure ICP {cp.get('id')}: only van Genuchten (IRP 7, "
                                f"ICP 7) is imported")
    r, c = list(rp["parameters"]) + [0.0] * 4, list(cp["parameters"]) + [0.0] * 5
    lam, S_lr, alpha, P_max, S_ls = c[:5]
    if not alpha:
        raise CaseError("DECK", "ICP 7 needs 1/P0 (its third parameter)")
    capillary = {"model": "van_genuchten", "P0": 1.0 / alpha, "lambda": lam,
                 "S_lin": 1.0, "S_lr": S_lr, "S_ls": S_ls or 1.0, "P_max": P_max or 1e9}
    relperm = {"model": "van_genuchten_mualem", "lambda": r[0], "S_lr": r[1],
               "S_ls": r[2] or 1.0, "S_gr": r[3]}
    notes.append("van Genuchten ICP 7 taken without a linear part (S_lin: 1)")
    return capillary, relperm


def _initial(eos: str, values, notes) -> dict:
    if eos == "eos9":
        x1 = float(values[0])
        return {"saturation": x1} if x1 <= 1.0 else {"liquid_pressure": x1}
    p, x2 = float(values[0]), float(values[1])
    if x2 >= 10.0:
        return {"gas_pressure": p, "saturation": 1.0 - (x2 - 10.0)}
    notes.append("single-phase initial state read as liquid with the air mass fraction")
    return {"liquid_pressure": p, "air_mass_fraction": x2}


def _boundary(eos: str, values) -> dict:
    state = _initial(eos, values, [])
    if "liquid_pressure" in state:
        return {"type": "fixed", "liquid_pressure": state["liquid_pressure"]}
    return {"type": "fixed", "saturation": state["saturation"],
            **({"gas_pressure": state["gas_pressure"]} if "gas_pressure" in state else {})}


def _states(params, mesh: _Mesh, eos: str):
    """The deck's default initial state and each element's INCON values."""
    default = (params.get("default") or {}).get("initial_condition")
    incon = params.get("initial_conditions") or {}
    per = {lab: (incon.get(lab) or {}).get("values") for lab in mesh.labels}
    if default is None:
        given = [v for v in per.values() if v]
        if not given:
            raise CaseError("DECK", "no initial state (PARAM record 4 or INCON)")
        default = given[0]
    return default, {lab: v or default for lab, v in per.items()}


def _flow_section(params, mesh: _Mesh, grid, eos: str, notes: list) -> dict:
    rocks = params.get("rocks") or {}
    used = sorted({str(m).strip() for m, a in zip(mesh.material, mesh.active) if a})
    if not used or used[0] not in rocks:
        raise CaseError("DECK", f"the active elements' rock {used[:1]} is not in ROCKS")
    if len(used) > 1:
        notes.append(f"rocks {', '.join(used[1:])} dropped: one rock type per case; "
                     f"{used[0]} everywhere")
    rock = rocks[used[0]]
    k = rock["permeability"]
    if isinstance(k, (list, tuple)):
        if len(set(k)) > 1:
            notes.append(f"anisotropic permeability {k} dropped: {k[0]:g} m² everywhere")
        k = k[0]
    default, per = _states(params, mesh, eos)
    capillary, relperm = _laws(rock, params.get("default") or {}, notes)
    T = 25.0 if eos == "eos9" else float(default[2] if len(default) > 2 else 25.0)
    active = [lab for lab, a in zip(mesh.labels, mesh.active) if a]
    if any(per[lab] != default for lab in active):
        notes.append("element-by-element INCON of the active elements dropped: the "
                     "deck's default initial state everywhere")
    flow = {"model": "richards" if eos == "eos9" else "two-phase",
            "material": {"porosity": float(rock["porosity"]), "permeability": float(k),
                         "temperature": T + 273.15},
            "capillary_pressure": capillary, "relative_permeability": relperm,
            "initial": _initial(eos, default, notes),
            "gravity": float((params.get("options") or {}).get("gravity") or 0.0)}
    fixed = [f for f in range(len(mesh.labels)) if not mesh.active[f]]
    flow["boundaries"] = {f"tough_{mesh.labels[f].strip()}":
                          {"surface": f"tough_{mesh.labels[f].strip()}",
                           **_boundary(eos, per[mesh.labels[f]])}
                          for f in fixed
                          if f"tough_{mesh.labels[f].strip()}" in grid.surface_names}
    flow["sources"] = _sources(params, mesh, grid, notes)
    return flow


def _sources(params, mesh: _Mesh, grid, notes) -> dict:
    out = {}
    index = {lab: k for k, lab in enumerate(mesh.labels)}
    act = np.cumsum(mesh.active) - 1
    for g in params.get("generators") or []:
        kind = str(g.get("type", "")).strip().upper()
        lab = g["label"]
        if g.get("times") is not None or kind not in ("WATE", "COM1", "AIR", "COM2"):
            notes.append(f"generator {lab} ({kind}, time table or other kind) dropped")
            continue
        k = index.get(lab)
        if k is None or not mesh.active[k]:
            notes.append(f"generator {lab} on no active element dropped")
            continue
        out[f"tough_{lab.strip()}"] = {
            "position": [float(v) for v in grid.x[act[k]]],
            "component": "water" if kind in ("WATE", "COM1") else "air",
            "rate": float(g["rates"])}
    return out


def _time_section(params) -> dict:
    opts = params.get("options") or {}
    end = opts.get("t_max")
    if not end:
        raise CaseError("DECK", "PARAM gives no end time (TIMAX)")
    times = [float(t) for t in params.get("times") or [] if 0 < float(t) <= end]
    out = {"end": float(end), "step": float(end)}
    if times:
        out["output_times"] = times
    return out


def import_deck(deck: Path, case_path: Path, eos: str | None = None) -> ImportReport:
    """Write ``case_path`` and its grid file (``case_path`` with suffix ``.grid.nc``)
    for the flow part of the TOUGH deck ``deck``."""
    import yaml

    params = _deck(deck)
    eos = _eos(params, eos)
    notes: list[str] = []
    mesh = _read_mesh(params)
    grid = grid_of_mesh(mesh)
    flow = _flow_section(params, mesh, grid, eos, notes)
    grid_path = case_path.with_suffix(".grid.nc")
    grid.to_dataset().to_netcdf(grid_path, engine="h5netcdf")
    title = str(params.get("title") or deck.name).strip()
    case = {"case": {"name": case_path.stem, "description": f"imported from TOUGH: {title}"},
            "grid": {"type": "file", "path": grid_path.name},
            "time": _time_section(params), "flow": flow}
    header = [f"# Imported by `coupler import-tough` from {deck.name} ({eos.upper()}-like: "
              f"flow.model {flow['model']}).", "# Not carried over:"] + \
             [f"# - {n}" for n in notes or ["nothing"]]
    case_path.write_text("\n".join(header) + "\n\n"
                         + yaml.safe_dump(case, sort_keys=False, allow_unicode=True))
    return ImportReport(case_path, grid_path, flow["model"], notes)
