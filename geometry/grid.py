"""The one grid shared by flow and mechanics (docs/theory.md §1).

A :class:`Grid` is a set of nodes, each owning a cell (a Voronoi cell, or a box for a
structured grid), and a set of connections: node pairs ``i–j`` with their common facet.
A connection is at once a flow connection (TOUGH's CONNE record: ``d_i``, ``d_j``, area,
direction) and a lattice element (RBSN Eq. 1: facet area, centroid, moments, axes).

In 2-D the grid has a thickness ``b`` [m] (default 1 m): volumes are cell areas times
``b`` [m³] and facet areas are facet lengths times ``b`` [m²], so units are the same in
2-D and 3-D.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Mapping

import numpy as np

__all__ = ["Grid"]

_DEFAULT_ALIASES_3D = {"bottom": ("zmin",), "top": ("zmax",),
                       "side": ("xmin", "xmax", "ymin", "ymax")}
_DEFAULT_ALIASES_2D = {"bottom": ("ymin",), "top": ("ymax",), "side": ("xmin", "xmax")}


@dataclass(frozen=True, eq=False)
class Grid:
    """Nodes, cells and connections of a 2-D or 3-D grid.

    ``n`` nodes, ``m`` connections, ``b`` boundary facets, ``dim`` 2 or 3.
    """

    #: (n, dim) node positions [m]
    x: np.ndarray
    #: (n,) cell volumes [m³]
    volume: np.ndarray
    #: (n, dim) cell centroids [m]
    centroid: np.ndarray
    #: (m, 2) node indices i, j of each connection (i < j)
    element_nodes: np.ndarray
    #: (m,) facet area A_ij [m²]
    area: np.ndarray
    #: (m, dim) facet centroid C [m]
    facet_centroid: np.ndarray
    #: (m, dim) unit vector from node i to node j
    normal: np.ndarray
    #: (m,) node distance h_ij [m]
    length: np.ndarray
    #: (m, 2) distances d_i, d_j from nodes i and j to the facet plane [m] (TOUGH D1, D2)
    d: np.ndarray
    #: (m, dim-1) principal second moments of the facet about its centroid [m⁴]:
    #: I_ss, I_tt in 3-D (J_p = I_ss + I_tt); the single in-plane moment in 2-D
    facet_moments: np.ndarray
    #: (m, dim-1, dim) principal axes of the facet (s, t in 3-D; s in 2-D), unit vectors
    facet_axes: np.ndarray
    #: (m + 1,) offsets into ``facet_vertices``: facet k has vertices
    #: ``facet_vertices[facet_vertex_offsets[k]:facet_vertex_offsets[k + 1]]`` in order
    facet_vertex_offsets: np.ndarray
    #: (nv, dim) facet polygon vertices [m] (segment end points in 2-D)
    facet_vertices: np.ndarray
    #: (b,) node owning each boundary facet
    boundary_node: np.ndarray
    #: (b,) boundary facet area [m²]
    boundary_area: np.ndarray
    #: (b, dim) outward unit normal of each boundary facet
    boundary_normal: np.ndarray
    #: (b, dim) boundary facet centroid [m]
    boundary_centroid: np.ndarray
    #: (b,) index into ``surface_names`` of each boundary facet
    boundary_surface: np.ndarray
    #: names of the boundary surfaces (e.g. ``xmin`` … ``zmax``, or gmsh physical groups)
    surface_names: tuple[str, ...]
    #: (m,) fracture id per connection from the DFN mapper, -1 where none (the lowest id
    #: where a connection crosses several fractures)
    fracture: np.ndarray | None = None
    #: (k, 2) every (connection, fracture id) crossing
    fracture_crossings: np.ndarray | None = None
    #: other names for groups of surfaces: ``bottom``, ``top``, ``side``
    surface_aliases: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    #: out-of-plane thickness [m] of a 2-D grid (1 for 3-D)
    thickness: float = 1.0
    #: short description of how the grid was made
    description: str = ""

    def __post_init__(self):
        n, dim = np.shape(self.x)
        m = np.shape(self.element_nodes)[0]
        if dim not in (2, 3):
            raise ValueError(f"grid dimension must be 2 or 3, got {dim}")
        expect = {
            "volume": (n,), "centroid": (n, dim), "element_nodes": (m, 2), "area": (m,),
            "facet_centroid": (m, dim), "normal": (m, dim), "length": (m,), "d": (m, 2),
            "facet_moments": (m, dim - 1), "facet_axes": (m, dim - 1, dim),
            "facet_vertex_offsets": (m + 1,),
        }
        for name, shape in expect.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                raise ValueError(f"Grid.{name} has shape {got}, expected {shape}")
        nb = np.shape(self.boundary_node)[0]
        for name, shape in {"boundary_area": (nb,), "boundary_normal": (nb, dim),
                            "boundary_centroid": (nb, dim), "boundary_surface": (nb,)}.items():
            got = np.shape(getattr(self, name))
            if got != shape:
                raise ValueError(f"Grid.{name} has shape {got}, expected {shape}")
        if self.fracture is None:
            object.__setattr__(self, "fracture", np.full(m, -1, dtype=np.int64))
        if self.fracture_crossings is None:
            crossed = np.flatnonzero(np.asarray(self.fracture) >= 0)
            object.__setattr__(self, "fracture_crossings",
                               np.stack([crossed, np.asarray(self.fracture)[crossed]], 1)
                               .astype(np.int64))
        if not self.surface_aliases:
            aliases = _DEFAULT_ALIASES_3D if dim == 3 else _DEFAULT_ALIASES_2D
            aliases = {k: tuple(s for s in v if s in self.surface_names)
                       for k, v in aliases.items()}
            object.__setattr__(self, "surface_aliases",
                               {k: v for k, v in aliases.items() if v})
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    # ------------------------------------------------------------------ sizes
    @property
    def dim(self) -> int:
        return self.x.shape[1]

    @property
    def n_nodes(self) -> int:
        return self.x.shape[0]

    @property
    def n_elements(self) -> int:
        return self.element_nodes.shape[0]

    @property
    def bounds(self) -> np.ndarray:
        """(2, dim) lower and upper corner of the box around all facets [m]."""
        pts = np.vstack([self.x, self.facet_vertices, self.boundary_centroid])
        return np.stack([pts.min(axis=0), pts.max(axis=0)])

    # ------------------------------------------------------------- boundaries
    def surfaces(self) -> tuple[str, ...]:
        """All names accepted by :meth:`boundary_facets`: surfaces and aliases."""
        return tuple(self.surface_names) + tuple(self.surface_aliases)

    def boundary_facets(self, name: str) -> np.ndarray:
        """Indices of the boundary facets on surface ``name`` (a surface or an alias)."""
        names = self.surface_aliases.get(name, (name,))
        ids = []
        for s in names:
            if s not in self.surface_names:
                raise KeyError(f"unknown boundary surface {name!r}; "
                               f"known: {', '.join(self.surfaces())}")
            ids.append(self.surface_names.index(s))
        return np.flatnonzero(np.isin(self.boundary_surface, ids))

    def boundary_nodes(self, name: str) -> np.ndarray:
        """Unique nodes with a facet on surface ``name``."""
        return np.unique(self.boundary_node[self.boundary_facets(name)])

    def closure(self) -> tuple[np.ndarray, np.ndarray]:
        """Per cell, ``Σ_f A_f n_f`` over its facets (outward) and ``Σ_f A_f``.

        A closed cell has a zero vector sum (divergence theorem); returns
        ``(n, dim)`` sums and ``(n,)`` total facet areas [m²].
        """
        i, j = self.element_nodes.T
        an = self.area[:, None] * self.normal
        acc = np.zeros((self.n_nodes, self.dim))
        tot = np.bincount(i, self.area, self.n_nodes) + np.bincount(j, self.area, self.n_nodes)
        tot += np.bincount(self.boundary_node, self.boundary_area, self.n_nodes)
        ban = self.boundary_area[:, None] * self.boundary_normal
        for k in range(self.dim):
            acc[:, k] = (np.bincount(i, an[:, k], self.n_nodes)
                         - np.bincount(j, an[:, k], self.n_nodes)
                         + np.bincount(self.boundary_node, ban[:, k], self.n_nodes))
        return acc, tot

    def nearest_node(self, points) -> np.ndarray:
        """Index of the node nearest to each of ``points`` (k, dim)."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        d2 = ((points[:, None, :] - self.x[None, :, :]) ** 2).sum(axis=2)
        return np.argmin(d2, axis=1)

    def facet_polygon(self, k: int) -> np.ndarray:
        """Vertices (nv_k, dim) of facet ``k`` in order."""
        o = self.facet_vertex_offsets
        return self.facet_vertices[o[k]:o[k + 1]]

    # ------------------------------------------------------------------- I/O
    def to_dataset(self):
        """The grid as an :class:`xarray.Dataset` with the results contract's names."""
        import xarray as xr

        nb = self.boundary_node.shape[0]
        data = {
            "x": (("node", "dim"), self.x, "m", "node position"),
            "volume": (("node",), self.volume, "m3", "cell volume"),
            "centroid": (("node", "dim"), self.centroid, "m", "cell centroid"),
            "element_nodes": (("element", "two"), self.element_nodes, None,
                              "node indices of each connection"),
            "area": (("element",), self.area, "m2", "facet area"),
            "facet_centroid": (("element", "dim"), self.facet_centroid, "m",
                               "facet centroid"),
            "normal": (("element", "dim"), self.normal, "1", "unit vector from node i to j"),
            "length": (("element",), self.length, "m", "node distance h_ij"),
            "d": (("element", "two"), self.d, "m", "distance of nodes i, j to the facet plane"),
            "facet_moments": (("element", "axis"), self.facet_moments, "m4",
                              "principal second moments of area of the facet"),
            "facet_axes": (("element", "axis", "dim"), self.facet_axes, "1",
                           "principal axes of the facet"),
            "facet_vertex_offsets": (("element_p1",), self.facet_vertex_offsets, None,
                                     "offsets of each facet's vertices"),
            "facet_vertices": (("facet_vertex", "dim"), self.facet_vertices, "m",
                               "facet polygon vertices"),
            "boundary_node": (("boundary_facet",), self.boundary_node, None,
                              "node owning each boundary facet"),
            "boundary_area": (("boundary_facet",), self.boundary_area, "m2",
                              "boundary facet area"),
            "boundary_normal": (("boundary_facet", "dim"), self.boundary_normal, "1",
                                "outward unit normal of each boundary facet"),
            "boundary_centroid": (("boundary_facet", "dim"), self.boundary_centroid, "m",
                                  "boundary facet centroid"),
            "boundary_surface": (("boundary_facet",), self.boundary_surface, None,
                                 "surface index of each boundary facet"),
            "fracture": (("element",), self.fracture, None,
                         "fracture id of each connection, -1 where none"),
            "fracture_crossings": (("crossing", "two"), self.fracture_crossings, None,
                                   "(connection, fracture id) of every crossing"),
        }
        ds = xr.Dataset()
        for name, (dims, values, units, long_name) in data.items():
            attrs = {"long_name": long_name}
            if units is not None:
                attrs["units"] = units
            if nb == 0 and "boundary_facet" in dims:
                values = np.zeros((0,) + np.shape(values)[1:], dtype=np.asarray(values).dtype)
            ds[name] = xr.Variable(dims, np.asarray(values), attrs)
        ds.attrs.update({
            "surface_names": ",".join(self.surface_names),
            "surface_aliases": ";".join(f"{k}={','.join(v)}"
                                        for k, v in self.surface_aliases.items()),
            "thickness": float(self.thickness),
            "grid_description": self.description,
        })
        return ds

    @classmethod
    def from_dataset(cls, ds) -> "Grid":
        """Inverse of :meth:`to_dataset`."""
        names = tuple(s for s in str(ds.attrs.get("surface_names", "")).split(",") if s)
        aliases = {}
        for item in str(ds.attrs.get("surface_aliases", "")).split(";"):
            if "=" in item:
                k, v = item.split("=", 1)
                aliases[k] = tuple(v.split(","))
        dim = ds.sizes["dim"]
        kwargs = {}
        for f in fields(cls):
            if f.name in ds.variables:
                kwargs[f.name] = np.array(ds[f.name].values)
        kwargs["element_nodes"] = kwargs["element_nodes"].astype(np.int64)
        kwargs["facet_moments"] = kwargs["facet_moments"].reshape(-1, dim - 1)
        kwargs["facet_axes"] = kwargs["facet_axes"].reshape(-1, dim - 1, dim)
        for k in ("boundary_normal", "boundary_centroid"):
            kwargs[k] = kwargs[k].reshape(-1, dim)
        for k in ("boundary_node", "boundary_surface", "facet_vertex_offsets", "fracture"):
            kwargs[k] = kwargs[k].astype(np.int64)
        if "fracture_crossings" in kwargs:
            kwargs["fracture_crossings"] = kwargs["fracture_crossings"].reshape(-1, 2).astype(np.int64)
        return cls(surface_names=names, surface_aliases=aliases,
                   thickness=float(ds.attrs.get("thickness", 1.0)),
                   description=str(ds.attrs.get("grid_description", "")), **kwargs)
