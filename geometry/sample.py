"""Sample geometry from gmsh (OpenCASCADE): boxes, cylinders and disks, rectangles, or a
``.geo`` / ``.step`` / ``.brep`` file.

gmsh answers the geometric questions: the faces bounding the sample, their types, the
closest point on a curved face and its normal, the volume. A :class:`Sample` turns them
into what the node sampler and the tessellation need: a signed distance to the
boundary (positive inside) and mirror images of nodes across each face.

Samples must be convex (a box, a cylinder, a convex CAD solid): inside a convex body the
distance to the boundary is the smallest distance to the faces' tangent planes, and
mirror images across the faces clip every Voronoi cell exactly (planar faces) or nearly
(curved faces).

>>> s = Sample.box([0.02, 0.02, 0.02])
>>> round(s.volume, 12), s.surface_names
(8e-06, ('xmin', 'xmax', 'ymin', 'ymax', 'zmin', 'zmax'))
"""
from __future__ import annotations

import contextlib
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .voronoi import Images

__all__ = ["Sample", "Face"]

_LOCK = threading.Lock()  # gmsh keeps one global model


@contextlib.contextmanager
def _gmsh():
    with _LOCK, _python_signal_handlers():
        gmsh = _import_gmsh()
        gmsh.initialize(readConfigFiles=False)
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("sample")
        try:
            yield gmsh
        finally:
            gmsh.finalize()


def _import_gmsh():
    """``import gmsh``, which sets SIGINT to its default action (gmsh.py's first lines)
    and puts back at ``finalize`` the handler it found: during the import, some 0.15 s
    of loading its library, Ctrl-C killed the process. The import here leaves SIGINT's
    handler as it is."""
    import signal
    import sys

    if "gmsh" in sys.modules:
        return sys.modules["gmsh"]
    real = signal.signal

    def keep_sigint(signum, handler):
        if signum == signal.SIGINT:
            return signal.getsignal(signum)
        return real(signum, handler)

    signal.signal = keep_sigint
    try:
        import gmsh
    finally:
        signal.signal = real
    return gmsh


@contextlib.contextmanager
def _python_signal_handlers():
    """Put back the handlers of SIGINT and SIGTERM that were there before gmsh's
    session: ``gmsh.finalize`` reinstalls the one it found at its import, which may not
    be the run's."""
    import signal

    try:
        saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:            # pragma: no cover - not in the main thread
        saved = {}
    try:
        yield
    finally:
        for signum, handler in saved.items():
            if handler is not None:
                try:
                    signal.signal(signum, handler)
                except ValueError:    # pragma: no cover - not in the main thread
                    pass


@dataclass(frozen=True)
class Face:
    """One boundary face (3-D) or edge (2-D) of a sample."""

    name: str
    #: ``"plane"`` (a planar face or straight edge) or ``"curved"``
    kind: str
    #: a point of the plane or line [m]
    point: np.ndarray
    #: outward unit normal of a plane / line
    normal: np.ndarray
    #: for curved faces: centre and radius of the cylinder / circle, its axis (3-D)
    centre: np.ndarray | None = None
    radius: float | None = None
    axis: np.ndarray | None = None

    def signed_distance(self, p: np.ndarray) -> np.ndarray:
        """Distance inside the face's supporting surface (positive towards the inside)."""
        if self.kind == "plane":
            return (self.point - p) @ self.normal
        rel = p - self.centre
        if self.axis is not None:
            rel = rel - np.outer(rel @ self.axis, self.axis)
        return self.radius - np.linalg.norm(rel, axis=1)

    def outward(self, p: np.ndarray) -> np.ndarray:
        """Outward unit normal of the supporting surface at the point closest to ``p``."""
        if self.kind == "plane":
            return np.broadcast_to(self.normal, p.shape)
        rel = p - self.centre
        if self.axis is not None:
            rel = rel - np.outer(rel @ self.axis, self.axis)
        nrm = np.linalg.norm(rel, axis=1, keepdims=True)
        return rel / np.where(nrm > 0, nrm, 1.0)


@dataclass(frozen=True)
class Sample:
    """A convex sample: its faces, bounding box and volume (from gmsh)."""

    #: 2 or 3
    dim: int
    faces: tuple[Face, ...]
    #: (2, dim) bounding box [m]
    bbox: np.ndarray
    #: volume [m³] (area [m²] in 2-D)
    volume: float
    description: str = ""

    @property
    def surface_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.faces)

    # --------------------------------------------------------------- queries
    def signed_distance(self, points) -> np.ndarray:
        """Distance to the boundary, positive inside, negative outside [m]."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        return np.min([f.signed_distance(p) for f in self.faces], axis=0)

    def inside(self, points, margin: float = 0.0) -> np.ndarray:
        return self.signed_distance(points) >= margin

    def images(self, nodes: np.ndarray, reach: float, prune: bool = True) -> Images:
        """Mirror images across each face of the nodes whose Voronoi cells reach it.

        Candidates are the nodes within ``reach`` of the face. On a planar face,
        ``prune`` keeps only those whose cell meets the face's plane: the Voronoi
        diagram restricted to a plane is the power diagram of the nodes' projections
        with weights ``−d²``, whose non-empty cells are the lower convex hull of the
        lifted points ``(c, |c|² + d²)``. An image of any other node would border no
        cell inside the sample, so the grid is the same, from fewer points.
        """
        pts, owner, surf = [], [], []
        for k, f in enumerate(self.faces):
            d = f.signed_distance(nodes)
            sel = np.flatnonzero(d < reach)
            if prune and f.kind == "plane" and sel.size > self.dim + 2:
                sel = sel[_touching(nodes[sel], d[sel], f)]
            if sel.size == 0:
                continue
            q = nodes[sel] + 2.0 * d[sel, None] * f.outward(nodes[sel])
            pts.append(q)
            owner.append(sel)
            surf.append(np.full(sel.size, k))
        if not pts:
            raise ValueError("no node is near the boundary: reach too small")
        return Images(np.vstack(pts), np.concatenate(owner), np.concatenate(surf))

    # ----------------------------------------------------------- factories
    @classmethod
    def box(cls, size, origin=None) -> "Sample":
        """A box (3-D) or rectangle (2-D) of edge lengths ``size`` [m]."""
        size = np.asarray(size, dtype=float)
        origin = np.zeros(size.size) if origin is None else np.asarray(origin, dtype=float)
        with _gmsh() as gmsh:
            if size.size == 3:
                gmsh.model.occ.addBox(*origin, *size)
            elif size.size == 2:
                gmsh.model.occ.addRectangle(*origin, 0.0, *size)
            else:
                raise ValueError(f"size must have 2 or 3 entries, got {size.tolist()}")
            gmsh.model.occ.synchronize()
            return cls._from_model(gmsh, size.size, f"box {'x'.join(f'{v:g}' for v in size)} m")

    @classmethod
    def cylinder(cls, radius: float, height: float, base=(0.0, 0.0, 0.0)) -> "Sample":
        """A vertical cylinder (a disk specimen) of ``radius`` and ``height`` [m]."""
        with _gmsh() as gmsh:
            gmsh.model.occ.addCylinder(*base, 0.0, 0.0, float(height), float(radius))
            gmsh.model.occ.synchronize()
            return cls._from_model(gmsh, 3, f"cylinder r = {radius:g} m, h = {height:g} m")

    @classmethod
    def disk(cls, radius: float, centre=(0.0, 0.0)) -> "Sample":
        """A 2-D disk of ``radius`` [m]."""
        with _gmsh() as gmsh:
            gmsh.model.occ.addDisk(centre[0], centre[1], 0.0, float(radius), float(radius))
            gmsh.model.occ.synchronize()
            return cls._from_model(gmsh, 2, f"disk r = {radius:g} m")

    @classmethod
    def from_file(cls, path) -> "Sample":
        """A sample from a ``.geo``, ``.step``/``.stp`` or ``.brep`` file (one convex solid
        or surface)."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"geometry file not found: {path}")
        with _gmsh() as gmsh:
            if path.suffix.lower() == ".geo":
                gmsh.open(str(path))
            else:
                gmsh.model.occ.importShapes(str(path))
                gmsh.model.occ.synchronize()
            dim = 3 if gmsh.model.getEntities(3) else 2
            return cls._from_model(gmsh, dim, f"from {path.name}")

    @classmethod
    def _from_model(cls, gmsh, dim: int, description: str) -> "Sample":
        ents = gmsh.model.getEntities(dim)
        if len(ents) != 1:
            raise ValueError(f"the geometry must hold one {'volume' if dim == 3 else 'surface'}, "
                             f"found {len(ents)}")
        tag = ents[0][1]
        volume = gmsh.model.occ.getMass(dim, tag)
        com = np.array(gmsh.model.occ.getCenterOfMass(dim, tag))[:dim]
        bb = np.array(gmsh.model.getBoundingBox(dim, tag)).reshape(2, 3)[:, :dim]
        bdim = dim - 1
        names = {}
        for pdim, ptag in gmsh.model.getPhysicalGroups(bdim):
            for t in gmsh.model.getEntitiesForPhysicalGroup(pdim, ptag):
                names[t] = gmsh.model.getPhysicalName(pdim, ptag)
        faces = []
        for _, t in gmsh.model.getBoundary([(dim, tag)], oriented=False):
            faces.append(cls._face(gmsh, bdim, abs(t), dim, com, names.get(abs(t))))
        # name planar faces of boxes by their normals, curved ones 'side'
        counts: dict[str, int] = {}
        for f in faces:
            counts[f.name] = counts.get(f.name, 0) + 1
        faces = [f if counts[f.name] == 1 else
                 Face(f"{f.name}_{k}", f.kind, f.point, f.normal, f.centre, f.radius, f.axis)
                 for k, f in enumerate(faces)]
        order = sorted(range(len(faces)), key=lambda k: _name_key(faces[k].name))
        sample = cls(dim=dim, faces=tuple(faces[k] for k in order), bbox=bb,
                     volume=float(volume), description=description)
        if np.any(sample.signed_distance(com[None]) <= 0):
            raise ValueError("the sample is not convex (its centre of mass lies outside)")
        return sample

    @staticmethod
    def _face(gmsh, bdim, tag, dim, com, name):
        # sample points of the face to fit a plane or a circle/cylinder
        lo, hi = gmsh.model.getParametrizationBounds(bdim, tag)
        k = 7
        if bdim == 2:
            u, v = np.meshgrid(np.linspace(lo[0], hi[0], k), np.linspace(lo[1], hi[1], k))
            par = np.stack([u.ravel(), v.ravel()], 1)
        else:
            par = np.linspace(lo[0], hi[0], k)[:, None]
        xyz = np.array(gmsh.model.getValue(bdim, tag, par.ravel().tolist())).reshape(-1, 3)
        xyz = xyz[:, :dim]
        kind = gmsh.model.getType(bdim, tag)
        centre = xyz.mean(axis=0)
        _, sv, vt = np.linalg.svd(xyz - centre)
        flat = sv[-1] <= 1e-9 * max(sv[0], 1e-300)
        if flat and dim == 3 or (dim == 2 and kind in ("Line",)):
            normal = vt[-1]
            if (centre - com) @ normal < 0:
                normal = -normal
            return Face(name or _plane_name(normal), "plane", centre, normal)
        if dim == 3 and kind == "Cylinder":
            # OCC cylinders: u is the angle, v runs along the axis
            der = np.array(gmsh.model.getDerivative(bdim, tag, par.ravel().tolist())).reshape(-1, 6)
            axis = der[:, 3:].mean(axis=0)
            axis /= np.linalg.norm(axis)
            u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
            u /= np.linalg.norm(u)
            w = np.cross(axis, u)
            c2, radius = _fit_circle(np.stack([xyz @ u, xyz @ w], 1))
            c0 = c2[0] * u + c2[1] * w
            return Face(name or "side", "curved", c0, axis, centre=c0, radius=radius, axis=axis)
        if dim == 2 and kind in ("Circle", "Ellipse"):
            c, r = _fit_circle(xyz)
            return Face(name or "side", "curved", c, np.zeros(2), centre=c, radius=r)
        raise ValueError(f"boundary {'face' if bdim == 2 else 'curve'} {tag} of type {kind} is "
                         f"not supported (planes, cylinders, circles)")


def _touching(x: np.ndarray, d: np.ndarray, face: Face) -> np.ndarray:
    """Which nodes have a non-empty power cell on the face's plane (lower hull test)."""
    from scipy.spatial import ConvexHull, QhullError

    n = face.normal
    dim = x.shape[1]
    foot = x + d[:, None] * n                          # projection onto the plane
    # in-plane coordinates
    if dim == 3:
        u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        w = np.cross(n, u)
        c = np.stack([foot @ u, foot @ w], axis=1)
    else:
        c = (foot @ np.array([-n[1], n[0]]))[:, None]
    c = c - c.mean(axis=0)
    lifted = np.column_stack([c, (c ** 2).sum(axis=1) + d ** 2])
    try:
        hull = ConvexHull(lifted, qhull_options="Qc")
    except QhullError:
        return np.ones(x.shape[0], bool)
    lower = hull.equations[:, -2] < 0                  # facets facing down
    keep = np.zeros(x.shape[0], bool)
    keep[np.unique(hull.simplices[lower])] = True
    if hull.coplanar.size:                             # on a lower facet: keep, it costs nothing
        keep[hull.coplanar[:, 0]] = True
    return keep


def _fit_circle(xy):
    a = np.column_stack([2 * xy, np.ones(len(xy))])
    b = (xy ** 2).sum(1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    c = sol[:2]
    return c, float(np.sqrt(sol[2] + c @ c))


def _plane_name(normal) -> str:
    a = int(np.argmax(np.abs(normal)))
    if abs(abs(normal[a]) - 1.0) > 1e-9:
        return "face"
    return f"{'xyz'[a]}{'min' if normal[a] < 0 else 'max'}"


def _name_key(name: str):
    order = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax", "bottom", "top", "side"]
    return (order.index(name) if name in order else len(order), name)
