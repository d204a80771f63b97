"""One process's part of the flow under ``mpirun``: its own cells and one layer of ghosts.

Where the Newton systems go to PETSc on several processes, each process keeps the
flow's state on its own cells only (its contiguous block of the cells' order,
:func:`flow.linear.cell_order`, the rows PETSc takes from it) and on the cells one
connection away from them (its ghosts), with the connections that reach its own cells
and the boundary facets of its own cells. Its residual rows of its own cells are then
exact, those of the ghosts incomplete and never used; the ghosts' values come with
every Newton update (each process takes from the distributed solution the values of
its own cells and of its ghosts), and a ghost's phase-state switch is its owner's
(the same numbers, the same rule).

:class:`Region` says which cells, connections and facets those are, restricts the
flow's per-cell, per-connection and per-facet data to them, and puts the processes'
parts back together where the whole is asked for (outputs, restart files).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from coupler.parallel import gather_rows, my_share, summed

from .linear import Share

__all__ = ["Region"]


def _comm():
    from petsc4py import PETSc

    return PETSc.COMM_WORLD


@dataclass(frozen=True)
class Region:
    """One process's cells (its own, then its ghosts), connections and boundary facets.

    Local numbering: local cell ``k`` is the grid's cell ``cells[k]``; the first
    ``n_own`` are the process's own, in the order of :attr:`position` (its contiguous
    block of the cells' order), the ghosts follow.
    """

    #: (nl,) grid cell of each local cell
    cells: np.ndarray
    #: number of own cells (the first of ``cells``)
    n_own: int
    #: (ml,) grid connection of each local connection: those with an own cell at an end
    links: np.ndarray
    #: (ml,) whether this process answers for the connection in the whole (its cell a
    #: is its own: each connection is one process's)
    links_owned: np.ndarray
    #: (nbl,) grid boundary facet of each local facet: those of the own cells
    facets: np.ndarray
    #: (nl,) position of each local cell in the cells' order (its PETSc row block)
    position: np.ndarray
    #: (n,) the cells' order: ``order[k]`` is the k-th cell (every process alike)
    order: np.ndarray

    @classmethod
    def mine(cls, order: np.ndarray, conn) -> "Region":
        """This process's region of the grid whose connections are ``conn``
        (:class:`flow.fv.Connections`), for the cells' order ``order``."""
        n = order.size
        position = np.empty(n, dtype=np.int64)
        position[order] = np.arange(n)
        share = Share.mine(order, conn)        # its own cells, the connections to them
        own_cells = order[my_share(n)]         # (in the order)
        own = np.zeros(n, bool)
        own[own_cells] = True
        links = share.links
        near = np.zeros(n, bool)
        near[conn.a[links]] = near[conn.b[links]] = True
        ghosts = np.flatnonzero(near & ~own)
        ghosts = ghosts[np.argsort(position[ghosts])]
        cells = np.concatenate([own_cells, ghosts])
        links_owned = np.zeros(links.size, bool)
        links_owned[share.rows_at_a] = True
        return cls(cells=cells, n_own=own_cells.size, links=links, links_owned=links_owned,
                   facets=np.flatnonzero(own[conn.b_cell]), position=position[cells],
                   order=np.asarray(order))

    @property
    def n_cells(self) -> int:
        return self.cells.size

    def local_of(self) -> np.ndarray:
        """(n,) local index of each grid cell, -1 where not local."""
        out = np.full(self.order.size, -1, dtype=np.int64)
        out[self.cells] = np.arange(self.cells.size)
        return out

    def connections(self, conn):
        """``conn`` restricted to the region, in the local numbering."""
        local = self.local_of()
        L, F = self.links, self.facets
        return type(conn)(a=local[conn.a[L]], b=local[conn.b[L]], area=conn.area[L],
                          d_a=conn.d_a[L], d_b=conn.d_b[L], grav=conn.grav[L],
                          b_cell=local[conn.b_cell[F]], b_area=conn.b_area[F],
                          b_d=conn.b_d[F], b_grav=conn.b_grav[F],
                          volume=conn.volume[self.cells])

    # -------------------------------------------------- the whole from the parts
    def whole_cells(self, values: np.ndarray) -> np.ndarray:
        """The whole (n, …) array of the grid's cells, on every process, from each
        process's ``values`` (nl, …) of its local cells (its own cells' rows)."""
        values = np.asarray(values)
        joined = gather_rows(_comm(), np.ascontiguousarray(values[:self.n_own]))
        out = np.empty((self.order.size,) + values.shape[1:], dtype=values.dtype)
        out[self.order] = joined
        return out

    def whole_links(self, values: np.ndarray, n_links: int) -> np.ndarray:
        """The whole (m,) array of the grid's connections from each process's values
        of its local connections (those it answers for)."""
        vals = gather_rows(_comm(), np.asarray(values, dtype=float)[self.links_owned])
        out = np.empty(n_links)
        out[self._whole_link_ids] = vals
        return out

    @cached_property
    def _whole_link_ids(self) -> np.ndarray:
        """The connections every process answers for, joined in the processes' order
        (gathered once: the same for every :meth:`whole_links`)."""
        return gather_rows(_comm(), self.links[self.links_owned])

    def total(self, partial) -> np.ndarray:
        """``partial`` (each process's sum over its own cells or facets) summed over
        the processes."""
        return summed(_comm(), partial)
