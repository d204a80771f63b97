"""Crack-pattern measures in plan view: the line-intersection method of Colina and
Roux (2000) for the mean crack spacing.

The broken facets (lattice elements whose damage reached a threshold) are projected
onto the x–y plane and rasterised into a plan-view image; stacked facets of one crack
through the thickness project onto the same trace, so a crack counts once. Straight
lines are then laid across the sample in several directions, a fixed distance apart;
along each line every entry into a crack is one intersection. The mean crack spacing is
the total length of the lines inside the sample divided by the number of
intersections. For parallel straight cracks a distance ``s`` apart the result is
``n s / Σ|cos θ_k|`` over the ``n`` line directions ``θ_k`` measured from the cracks'
normal (``s`` for lines normal to the cracks alone).
"""
from __future__ import annotations

import numpy as np

from .interface import FractureEvents
from .schema import CaseError

__all__ = ["plan_view", "merge_cracks", "mean_crack_spacing", "crack_network", "surface_elements",
           "crack_summary", "run_settings", "CrackMonitor", "CRACK_SCALARS"]


def plan_view(grid, broken: np.ndarray, pixels: int = 800):
    """Rasterise the plan-view projection of the broken facets.

    Returns ``(crack, inside, extent)``: boolean images (pixels, pixels), indexed
    ``[x, y]``, of crack and of the sample's plan (the convex hull of the nodes and
    boundary-facet centroids in plan), and ``(x0, x1, y0, y1)`` [m]. Edge-on (vertical)
    facets are drawn as their traces, 1.5 pixels wide.
    """
    if grid.dim != 3:
        raise ValueError("plan views need a 3-D grid")
    lo, hi = grid.bounds
    size = max(hi[0] - lo[0], hi[1] - lo[1])
    h = size / pixels
    xs = lo[0] + (np.arange(pixels) + 0.5) * h
    ys = lo[1] + (np.arange(pixels) + 0.5) * h
    from matplotlib.path import Path as _Path

    crack = np.zeros((pixels, pixels), bool)
    o = grid.facet_vertex_offsets
    for e in np.flatnonzero(broken):
        poly = grid.facet_vertices[o[e]:o[e + 1], :2]
        a, b = poly.min(axis=0), poly.max(axis=0)
        i0, i1 = np.searchsorted(xs, a[0] - h), np.searchsorted(xs, b[0] + h)
        j0, j1 = np.searchsorted(ys, a[1] - h), np.searchsorted(ys, b[1] + h)
        if i1 <= i0 or j1 <= j0:
            continue
        X, Y = np.meshgrid(xs[i0:i1], ys[j0:j1], indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel()], 1)
        hit = _near_edges(pts, poly, 0.75 * h)
        if _area(poly) > h * h:            # a facet seen from above, not edge-on
            hit |= _Path(poly).contains_points(pts)
        crack[i0:i1, j0:j1] |= hit.reshape(X.shape)
    # the sample's plan: pixels covered by the projections of boundary-free cells' nodes
    from scipy.spatial import Delaunay

    tri = Delaunay(np.unique(np.round(np.vstack([grid.x[:, :2], grid.boundary_centroid[:, :2]])
                                      / h) * h, axis=0))
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    inside = tri.find_simplex(np.stack([X.ravel(), Y.ravel()], 1)).reshape(X.shape) >= 0
    return crack & inside, inside, (lo[0], lo[0] + size, lo[1], lo[1] + size)


def _area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _near_edges(pts: np.ndarray, poly: np.ndarray, r: float) -> np.ndarray:
    """Points within ``r`` of the polygon's boundary (edge-on facets are segments)."""
    hit = np.zeros(pts.shape[0], bool)
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        ab = b - a
        L2 = float(ab @ ab)
        t = np.clip(((pts - a) @ ab) / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(pts))
        d = pts - (a + t[:, None] * ab)
        hit |= np.einsum("kd,kd->k", d, d) <= r * r
    return hit


def merge_cracks(crack: np.ndarray, pixel: float, merge: float) -> np.ndarray:
    """A plan-view image with the cracks less than ``merge`` [m] apart joined (pixel
    ``pixel`` [m]): ``scipy.ndimage.binary_closing`` with a 4-connected cross,
    merge / (2 pixel) times, on the image padded by its edge (so that the image's edge
    does not cut its cracks); islands narrower than ``merge`` are filled."""
    from scipy import ndimage

    k = max(1, int(round(merge / (2 * pixel))))
    closed = ndimage.binary_closing(np.pad(crack, k + 1, "edge"),
                                    ndimage.generate_binary_structure(2, 1), k)
    return closed[k + 1:-k - 1, k + 1:-k - 1]


def mean_crack_spacing(crack: np.ndarray, inside: np.ndarray, pixel: float,
                       directions=(0.0, 45.0, 90.0, 135.0), spacing: int = 8,
                       merge: float = 0.0) -> dict:
    """Colina–Roux mean crack spacing [m] on a plan-view image.

    Lines in each of ``directions`` [degrees from x], ``spacing`` pixels apart; returns
    the spacing, the total line length [m] and the number of intersections, per
    direction and together. With ``merge`` [m] > 0, cracks less than ``merge`` apart
    are joined first and count as one (:func:`merge_cracks`): a grid-scale check, e.g.
    ``merge = 2 l_m`` for two cracks one Voronoi cell apart.
    """
    if merge > 0.0:
        crack = merge_cracks(crack, pixel, merge)
    n = crack.shape[0]
    out = {"directions": {}, "length": 0.0, "crossings": 0}
    centre = (n - 1) / 2
    t = np.arange(-n, n + 1, 0.5)                   # half-pixel steps along a line
    for deg in directions:
        th = np.radians(deg)
        d, nrm = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
        length, crossings = 0.0, 0
        for off in np.arange(-n, n + 1, spacing):
            p = centre + off * nrm[None, :] + t[:, None] * d[None, :]
            ij = np.round(p).astype(int)
            ok = (ij >= 0).all(1) & (ij < n).all(1)
            ij = ij[ok]
            if ij.size == 0:
                continue
            ins = inside[ij[:, 0], ij[:, 1]]
            c = crack[ij[:, 0], ij[:, 1]] & ins
            length += ins.sum() * 0.5 * pixel
            crossings += int(np.count_nonzero(c[1:] & ~c[:-1]) + (c[0] if c.size else 0))
        out["directions"][deg] = {"length": length, "crossings": crossings,
                                  "spacing": length / crossings if crossings else np.inf}
        out["length"] += length
        out["crossings"] += crossings
    out["spacing"] = out["length"] / out["crossings"] if out["crossings"] else np.inf
    return out


def crack_network(grid, broken: np.ndarray) -> dict:
    """Connectivity of the broken facets.

    Two broken facets are joined when they share a Voronoi edge
    (:func:`geometry.dfn.facet_adjacency`). Returns the number of broken facets, the
    fraction of them in the largest connected network, and the number of triple
    junctions: Voronoi edges around which three broken facets meet (in 3-D a generic
    Voronoi edge bounds three facets, so a junction there is where three crack faces
    meet, seen in plan view as a Y).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from geometry.dfn import facet_adjacency

    ids = np.flatnonzero(broken)
    out = {"segments": int(ids.size), "largest_fraction": 0.0, "triple_junctions": 0}
    if ids.size == 0:
        return out
    pairs, _, edges = facet_adjacency(grid, ids, return_edges=True)
    _, per_edge = np.unique(edges, return_counts=True)
    out["triple_junctions"] = int(np.count_nonzero(per_edge >= 2))   # two pairs: 3 facets
    index = np.full(grid.n_elements, -1)
    index[ids] = np.arange(ids.size)
    G = coo_matrix((np.ones(len(pairs)), (index[pairs[:, 0]], index[pairs[:, 1]])),
                   shape=(ids.size,) * 2)
    _, label = connected_components(G, directed=False)
    out["largest_fraction"] = float(np.bincount(label).max() / ids.size)
    return out


def surface_elements(grid, surface: str) -> np.ndarray:
    """Elements between two cells that both have a facet on ``surface``: their facets
    reach that face, so their cracks are the ones seen on it."""
    on = np.zeros(grid.n_nodes, bool)
    on[grid.boundary_nodes(surface)] = True
    return on[grid.element_nodes].all(axis=1)


def crack_summary(grid, broken: np.ndarray, pixels: int = 800, line_spacing: int = 8,
                  surface: str | None = None) -> dict:
    """Plan-view image, Colina–Roux spacing and connectivity of a crack pattern.

    With ``surface``, the image and the spacing use the cracks seen on that face
    (:func:`surface_elements`); the connectivity always uses every broken facet. Returns
    the image (``crack``, ``inside``, its ``extent`` and ``pixel`` [m]), the spacing
    [m] with its crossings and line length, and :func:`crack_network`'s measures.
    """
    seen = broken if surface is None else broken & surface_elements(grid, surface)
    crack, inside, extent = plan_view(grid, seen, pixels)
    pix = (extent[1] - extent[0]) / pixels
    cs = mean_crack_spacing(crack, inside, pix, spacing=line_spacing)
    return {"crack": crack, "inside": inside, "extent": extent, "pixel": pix,
            "spacing": cs["spacing"],
            "crossings": cs["crossings"], "line_length": cs["length"],
            **crack_network(grid, broken)}


def _number(value):
    """A YAML scalar as a float where it is one (PyYAML reads ``5.0e3`` as a string), an
    expression's text as it is."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return value


def run_settings(ds) -> dict:
    """What a cracking run of a sample was: from a results dataset's case text (as run,
    overrides included) its ``case`` name, ``status``, the sample's ``thickness``
    (height) and ``diameter`` (2 × radius, NaN for a sample without one) [m], the node
    spacing ``l_m`` [m], the random grid's ``grid_seed`` (None where the grid has none),
    ``stopped_at_initiation`` (``post.stop_at_initiation``),
    ``crack_surface`` and ``crack_damage`` (``post``), ``slip_check_every`` and
    ``slip_check_tolerance`` (``mechanics.solver``), the sliding base's ``base_law``
    (``interface_law``, with ``/nodes`` for a contact at the nodes), ``base_yield`` [Pa]
    (``interface_yield``; both None without a sliding base), the ``base_stiffness``
    [Pa/m] (``interface_stiffness`` of the first support that sets one, None: none
    does) and where it is, ``base_contact`` (``elements`` or ``nodes``), the
    ``base_bond`` of the first support that sets one (None: none does) and, for ``bond: interface``, its ``interface_slip``
    [m] (None where the case leaves it to the default), the material's
    ``fracture_energy`` [J/m²] (a number, or an expression's text; None: no fracture)
    and its ``strength_cap`` (``mechanics.material``), the grid's ``nodes`` and
    ``elements``, and the MPI ``processes`` of the run that wrote the file (of its last
    part if resumed; None in files written before they were recorded)."""
    import yaml

    from .case import case_schema
    from .schema import default_at

    case = yaml.safe_load(ds.attrs["case"])
    schema = case_schema()

    def setting(section: dict, path: str):
        """``section``'s value of the key at ``path``; the schema's default where the
        file was written before the key existed."""
        name = path.rsplit(".", 1)[1]
        return section[name] if name in section else default_at(schema, path, case)

    sample, post = case["grid"].get("sample") or {}, case.get("post") or {}
    mechanics = case.get("mechanics") or {}
    solver, material = mechanics.get("solver") or {}, mechanics.get("material") or {}
    supports = [b for b in (mechanics.get("supports") or {}).values() if isinstance(b, dict)]
    sliding = [b for b in supports if b.get("interface_yield") is not None]
    base = sliding[0] if sliding else {}
    bonded = next((b for b in supports if b.get("bond") is not None), {})
    compliant = next((b for b in supports if b.get("interface_stiffness") is not None), {})
    support = "mechanics.supports.base."
    law = (setting(base, support + "interface_law")
           + ("/nodes" if base.get("interface_contact") == "nodes" else "")) if base else None
    return {"case": ds.attrs.get("case_name"), "status": ds.attrs.get("status"),
            "processes": int(ds.attrs["processes"]) if "processes" in ds.attrs else None,
            "thickness": float(sample.get("height", np.nan)),
            "diameter": 2.0 * float(sample.get("radius", np.nan)),
            "l_m": float(case["grid"].get("l_m", np.nan)),
            "grid_seed": case["grid"].get("seed"),
            "stopped_at_initiation": bool(setting(post, "post.stop_at_initiation")),
            "crack_surface": post.get("crack_surface"),
            "crack_damage": float(setting(post, "post.crack_damage")),
            "slip_check_every": int(setting(solver, "mechanics.solver.slip_check_every")),
            "slip_check_tolerance": float(setting(solver,
                                                  "mechanics.solver.slip_check_tolerance")),
            "base_law": law, "base_yield": _number(base.get("interface_yield")),
            "base_stiffness": _number(compliant.get("interface_stiffness")),
            "base_contact": (setting(compliant, support + "interface_contact")
                             if compliant else None),
            "base_bond": bonded.get("bond"),
            "interface_slip": (_number(bonded.get("interface_slip"))
                               if bonded.get("bond") == "interface" else None),
            "fracture_energy": _number(material.get("fracture_energy")),
            "strength_cap": setting(material, "mechanics.material.strength_cap"),
            "nodes": int(ds.sizes["node"]), "elements": int(ds.sizes["element"])}


class CrackMonitor:
    """Crack initiation and the final pattern of a run (the case's ``post`` section).

    Initiation is the first fracture event of the run (the first element whose stress
    reaches its strength, Eqs. 3–4), contact-layer elements (``bond: interface``) left
    out: their slip is not a crack, and they are left out of the pattern as well. With
    ``crack_surface``, it is the first event on that surface (:func:`surface_elements`),
    the first crack an observer of the face sees, as in a drying test. At
    that moment: the volume-mean saturation of the flow grid (interpolated linearly in time over the coupling step in which it falls),
    and the mean vertical strain (:meth:`vertical_strain`, shrinkage positive). At the
    end: the mean crack spacing of the elements whose damage reached ``crack_damage``, by
    :func:`mean_crack_spacing` on a plan view.
    """

    def __init__(self, cfg: dict, setup):
        self.cfg = cfg
        self.setup = setup
        self.result: dict[str, float] = {}
        self._sat_a = self._mean_saturation()
        if not isinstance(setup.mechanics, FractureEvents):
            raise CaseError("post.cracks", f"mechanics model {setup.mechanics.model!r} "
                                           f"has no fracture events")
        surface = None if cfg["crack_surface"] is None else \
            surface_elements(setup.grid, cfg["crack_surface"])
        setup.mechanics.watch_initiation(surface, bool(cfg.get("stop_at_initiation")))

    def _mean_saturation(self) -> float:
        flow = self.setup.flow
        S = np.asarray(flow.get_value("saturation"), dtype=float)
        V = flow.grid.volume
        return float(np.sum(V * S) / V.sum())

    def vertical_strain(self, u: np.ndarray) -> float:
        """Mean vertical shrinkage strain of the material (positive when shrinking).

        The uniform strain tensor that best fits the elements' total normal strains
        ``δ_n/h = n·ε·n`` (least squares weighted by the element volume ``A h``, elements
        between held nodes left out) gives ``−ε_zz``. Unlike the top nodes' settlement
        over their height, it does not depend on where the held bottom nodes sit.
        """
        mech, g = self.setup.mechanics, self.setup.grid
        eps = mech.normal_strain(u)
        use = mech.measured_elements()
        n = g.normal[use]
        w = np.sqrt(g.area[use] * g.length[use])
        pairs = [(a, b) for a in range(g.dim) for b in range(a, g.dim)]
        M = np.column_stack([n[:, a] * n[:, b] * (1.0 if a == b else 2.0) for a, b in pairs])
        sol, *_ = np.linalg.lstsq(M * w[:, None], eps[use] * w, rcond=None)
        return float(-sol[pairs.index((g.dim - 1, g.dim - 1))])

    def after_step(self, t_a: float, dt: float) -> None:
        """Call after each coupling step from ``t_a`` to ``t_a + dt``."""
        sat_b = self._mean_saturation()
        first = self.setup.mechanics.first_crack()
        if first is not None and "crack_initiation_time" not in self.result:
            t_e, u_e = first
            lam = min(max((t_e - t_a) / dt, 0.0), 1.0) if dt > 0 else 1.0
            self.result.update({
                "crack_initiation_time": t_e,
                "saturation_at_initiation": self._sat_a + lam * (sat_b - self._sat_a),
                "vertical_strain_at_initiation": self.vertical_strain(u_e)})
        self._sat_a = sat_b

    def state(self) -> dict:
        """What a restart file keeps of the monitor (:mod:`coupler.restart`)."""
        return {"result": dict(self.result), "sat_a": self._sat_a}

    def restore(self, state: dict) -> None:
        self.result, self._sat_a = dict(state["result"]), state["sat_a"]

    @property
    def stopped(self) -> bool:
        """Whether the run ends here (``stop_at_initiation`` and the first crack seen)."""
        return bool(self.cfg.get("stop_at_initiation")) and \
            "crack_initiation_time" in self.result

    def finish(self) -> tuple[dict, dict]:
        """The scalars, and the :func:`crack_summary` of the final pattern."""
        mech, g = self.setup.mechanics, self.setup.grid
        # a slipped contact layer is not a crack
        broken = (mech.get_value("damage") >= self.cfg["crack_damage"]) & mech.crack_elements()
        summary = crack_summary(g, broken, self.cfg["pixels"], self.cfg["line_spacing"],
                                self.cfg["crack_surface"])
        out = dict(self.result)
        out.update({"fracture_events": mech.fracture_event_count(),
                    "mean_crack_spacing": summary["spacing"],
                    "crack_segments": summary["segments"],
                    "crack_network_fraction": summary["largest_fraction"],
                    "crack_triple_junctions": summary["triple_junctions"]})
        return out, summary


#: units and long names of the scalars a :class:`CrackMonitor` writes
CRACK_SCALARS = {
    "crack_initiation_time": ("s", "time of the first fracture event (on the "
                                   "crack_surface, when one is given)"),
    "saturation_at_initiation": ("1", "volume-mean saturation at crack initiation"),
    "vertical_strain_at_initiation": ("1", "mean vertical shrinkage strain at crack "
                                           "initiation"),
    "mean_crack_spacing": ("m", "mean crack spacing, line-intersection method (Colina "
                                "and Roux 2000) on the plan view"),
    "crack_segments": ("1", "broken facets in the final pattern"),
    "crack_network_fraction": ("1", "fraction of the broken facets in the largest "
                                    "connected crack network"),
    "crack_triple_junctions": ("1", "Voronoi edges where three broken facets meet"),
    "fracture_events": ("1", "fracture events (saw-teeth) of the run"),
    "wall_time": ("s", "wall time of the run loop"),
}
