"""Boundary conditions and point sources of the finite-volume flow, resolved to the
grid's boundary facets and cells.

Boundary conditions are TOUGH's: a ``fixed`` boundary is a boundary cell of infinite
volume (its state never changes) linked to each facet's cell over the node-to-facet
distance, the limit of TOUGH's huge-volume cell; ``evaporation`` is seed Eq. 15, vapour
leaving through a still-air layer of thickness δ; ``flux`` is a given mass flux. Facets
without a boundary condition are closed.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from coupler.expressions import Expression
from coupler.schema import CaseError

from .options import _KINDS, BoundaryKind

__all__ = ["BoundarySet", "Sources"]


class BoundarySet:
    """The boundary conditions of a case, resolved to boundary facets.

    ``kind`` (nb,) holds each facet's :class:`BoundaryKind` (CLOSED, FIXED, EVAPORATION,
    FLUX); ``index`` (nb,) the position of its condition in ``names`` (-1 where closed).
    """

    def __init__(self, config: Mapping[str, Mapping], grid, path: str,
                 n_matrix: int | None = None, growing: bool = False):
        nb = grid.boundary_node.shape[0]
        on_fracture = grid.boundary_node >= (grid.n_nodes if n_matrix is None else n_matrix)
        self.kind = np.zeros(nb, dtype=np.int64)
        self.index = np.full(nb, -1, dtype=np.int64)
        self.names = tuple(config)
        self.specs = [dict(config[n]) for n in self.names]
        for k, (name, spec) in enumerate(zip(self.names, self.specs)):
            try:
                facets = grid.boundary_facets(spec["surface"])
            except KeyError as exc:
                raise CaseError(f"{path}.{name}.surface", str(exc.args[0])) from None
            if spec["cells"] != "all":
                facets = facets[on_fracture[facets] == (spec["cells"] == "fracture")]
            if facets.size == 0 and not (growing and spec["cells"] == "fracture"):
                which = "" if spec["cells"] == "all" else f"{spec['cells']} "
                raise CaseError(f"{path}.{name}.surface",
                                f"surface {spec['surface']!r} has no {which}facets")
            free = facets[self.kind[facets] == BoundaryKind.CLOSED]
            self.kind[free] = _KINDS[spec["type"]]
            self.index[free] = k
            if spec["type"] == "flux":
                for c in ("water", "air"):
                    spec[f"_{c}"] = _time_function(spec[c], f"{path}.{name}.{c}")

    def restricted(self, facets: np.ndarray) -> "BoundarySet":
        """The conditions of the boundary facets ``facets`` only (one process's)."""
        part = object.__new__(BoundarySet)
        part.names, part.specs = self.names, self.specs
        part.kind, part.index = self.kind[facets], self.index[facets]
        return part

    def facets(self, kind: BoundaryKind) -> np.ndarray:
        return np.flatnonzero(self.kind == kind)

    def flux_rates(self, t: float, component: str) -> np.ndarray:
        """(nb,) given mass flux [kg m⁻² s⁻¹] on the ``flux`` facets (0 elsewhere)."""
        out = np.zeros(self.kind.shape[0])
        for k, spec in enumerate(self.specs):
            if spec["type"] == "flux":
                sel = self.index == k
                out[sel] = spec[f"_{component}"](t=t)
        return out


class Sources:
    """Point sources: (n, ncomp) rates at a time."""

    def __init__(self, config: Mapping[str, Mapping], grid, components: tuple[str, ...],
                 path: str, n_matrix: int | None = None, growing: bool = False):
        self.n, self.components = grid.n_nodes, components
        n_matrix = grid.n_nodes if n_matrix is None else n_matrix
        self.items = []
        for name, spec in config.items():
            if spec["component"] not in components:
                raise CaseError(f"{path}.{name}.component",
                                f"this model has only {', '.join(components)}")
            if len(spec["position"]) != grid.dim:
                raise CaseError(f"{path}.{name}.position",
                                f"needs {grid.dim} coordinates for a {grid.dim}-D grid")
            cells = {"all": np.arange(grid.n_nodes), "matrix": np.arange(n_matrix),
                     "fracture": np.arange(n_matrix, grid.n_nodes)}[spec["cells"]]
            if not cells.size:
                if growing:
                    continue             # no fracture cell yet: the source waits for one
                raise CaseError(f"{path}.{name}.cells", "there are no fracture cells "
                                                        "(flow.fractures)")
            d = np.linalg.norm(grid.x[cells] - np.asarray(spec["position"]), axis=1)
            node = int(cells[np.argmin(d)])
            self.items.append((node, components.index(spec["component"]),
                               _time_function(spec["rate"], f"{path}.{name}.rate")))

    def restricted(self, local: np.ndarray, n_own: int) -> "Sources":
        """The sources in one process's own cells, renumbered: ``local`` (n,) the local
        index of each grid cell (-1 elsewhere), the first ``n_own`` local cells its own."""
        part = object.__new__(Sources)
        part.components = self.components
        part.n = int(local.max()) + 1
        part.items = [(int(local[node]), comp, rate) for node, comp, rate in self.items
                      if 0 <= local[node] < n_own]
        return part

    def __call__(self, t: float) -> np.ndarray:
        q = np.zeros((self.n, len(self.components)))
        for node, comp, rate in self.items:
            q[node, comp] += rate(t=t)
        return q


def _time_function(text, path) -> Expression:
    e = Expression(text)
    if e.variables - {"t"}:
        raise CaseError(path, f"may depend on t only, not on {', '.join(sorted(e.variables - {'t'}))}")
    return e
