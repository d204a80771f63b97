"""Fields between a reduced flow grid and the mechanics grid (``coupling.flow_column``).

A laterally uniform scene (drying from the top, wetting from the base) needs no 3-D
flow: flow may run on a column spanning the mechanics grid's height, and the fields pass
by depth. Flow → mechanics: each nodal field is interpolated linearly in z between the
column's nodes (constant beyond the end nodes). Mechanics → flow: each column cell gets
the volume-weighted mean of the mechanics cells whose nodes lie in its z-range. Without
a column the mapping is the identity.
"""
from __future__ import annotations

import numpy as np

__all__ = ["Identity", "ColumnMap", "flow_grid_for"]


class Identity:
    """Flow and mechanics share the grid."""

    reduced = False

    def to_mechanics(self, values):
        return values

    def to_flow(self, values):
        return values


class ColumnMap:
    """A flow column under a 3-D (or 2-D) mechanics grid, matched by the last axis."""

    reduced = True

    def __init__(self, column, grid):
        zc = column.x[:, -1]
        self.order = np.argsort(zc)
        self.zc = zc[self.order]
        self.zm = grid.x[:, -1]
        # column cell z-ranges: midpoints between nodes, and the column's ends
        lo, hi = column.bounds[0, -1], column.bounds[1, -1]
        edges = np.concatenate([[lo], 0.5 * (self.zc[1:] + self.zc[:-1]), [hi]])
        cell = np.clip(np.searchsorted(edges, self.zm, side="right") - 1, 0, zc.size - 1)
        self.cell = self.order[cell]
        self.vol = grid.volume
        self.n = column.n_nodes
        w = np.bincount(self.cell, self.vol, self.n)
        #: every column cell has mechanics nodes in its depth range (needed only to map
        #: mechanics fields back to the column)
        self.complete = bool(np.all(w > 0))
        self.weight = w

    def to_mechanics(self, values):
        v = np.asarray(values)
        if v.ndim != 1 or v.shape[0] != self.n:
            return v                      # a global value passes unchanged
        return np.interp(self.zm, self.zc, v[self.order])

    def to_flow(self, values):
        if not self.complete:
            raise ValueError("a column cell has no mechanics node in its depth range: use "
                             "fewer column cells")
        v = np.asarray(values, dtype=float)
        return np.bincount(self.cell, self.vol * v, self.n) / self.weight


def flow_grid_for(cfg, grid):
    """The flow grid and mapping for the case's ``coupling.flow_column``."""
    fc = cfg["coupling"]["flow_column"]
    if not fc["cells"]:
        return grid, Identity()
    from geometry import column

    from .schema import CaseError

    if grid.dim != 3:
        raise CaseError("coupling.flow_column", "needs a 3-D mechanics grid")
    lo, hi = grid.bounds
    length = float(hi[2] - lo[2])
    col = column(length, fc["cells"], float(grid.volume.sum()) / length,
                 origin=[lo[0], lo[1], lo[2]], nodes=fc["nodes"])
    from .feedback import feeds_back

    cmap = ColumnMap(col, grid)
    if feeds_back(cfg["coupling"]) and not cmap.complete:
        raise CaseError("coupling.flow_column.cells", "a column cell has no mechanics node "
                                                      "in its depth range, so mechanics "
                                                      "cannot feed back to it: use fewer "
                                                      "column cells")
    return col, cmap
