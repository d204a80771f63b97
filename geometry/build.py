"""From a sample and a node density to the shared grid, in one call."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from .dfn import map_fractures
from .grid import Grid
from .nodes import NodeSet, saturated_nodes, sheet_nodes
from .voronoi import TessellationInfo, voronoi_grid

__all__ = ["GridReport", "random_grid"]


@dataclass(frozen=True)
class GridReport:
    """How a random grid was made, and how well it tiles its sample."""

    nodes: NodeSet
    tessellation: TessellationInfo
    #: volume of the sample from gmsh [m³]
    sample_volume: float
    #: (Σ cell volumes − sample volume) / sample volume
    volume_error: float


def random_grid(sample, l_m, seed: int = 0, margin: float = 0.3,
                fractures: Sequence = (), thickness: float = 1.0,
                sheets: Sequence = (), conforming=None) -> tuple[Grid, GridReport]:
    """A saturated random node set in ``sample``, its clipped Voronoi grid, and the DFN.

    Parameters
    ----------
    sample : geometry.sample.Sample
    l_m : float or callable
        Minimum node distance [m], or a function of positions for graded density.
    seed : int
        Random seed of the node set.
    margin : float
        Nodes keep ``margin * l_m`` from the boundary.
    fractures : sequence of Segment, Polygon or Disk
        Reference fractures to map onto the grid.
    thickness : float
        Out-of-plane thickness of a 2-D grid [m].
    sheets : sequence of (str, float)
        Sheets of nodes ``(surface, offset)``: a saturated 2-D node set in the plane
        ``offset`` [m] inside each named planar face (:func:`geometry.nodes.sheet_nodes`),
        added to the volume's nodes. The offset must be below half the volume nodes'
        ``margin * l_m``, so that the sheet's cells are thin slabs along the face.
    conforming : (names, offset) or None
        Fracture-conforming nodes (the seed's Case 2, :mod:`geometry.conforming`): node
        pairs ``offset × l_m`` on either side of each fracture (named ``names``), the
        volume nodes kept out of a slab about them.
    """
    slab = 0.0
    if conforming is not None:
        from .conforming import conforming_pairs

        names, offset = conforming
        pairs = conforming_pairs(sample, fractures, names, l_m, offset, seed=seed,
                                 margin=margin)
        nodes = saturated_nodes(pairs.region, l_m, seed=seed, margin=margin)
        nodes = replace(nodes, x=np.vstack([nodes.x, pairs.pairs]))
        slab = max(pairs.half_widths)      # the cells about a fracture reach this far
    else:
        nodes = saturated_nodes(sample, l_m, seed=seed, margin=margin)
    lmax = float(np.max(l_m(nodes.x))) if callable(l_m) else float(l_m)
    if sheets:
        extra = []
        for k, (surface, offset) in enumerate(sheets):
            if not 0.0 < offset <= 0.5 * margin * nodes.l_m:
                raise ValueError(f"sheet on {surface!r}: offset {offset:g} m must lie in "
                                 f"(0, margin × l_m / 2 = {0.5 * margin * nodes.l_m:g} m]")
            try:
                extra.append(sheet_nodes(sample, surface, offset, l_m,
                                         seed=seed + 7919 * (k + 1), margin=margin))
            except ValueError as exc:
                raise ValueError(f"sheet on {surface!r}: {exc}") from None
        nodes = replace(nodes, x=np.vstack([nodes.x, *extra]))   # spacing figures: volume
    # a cell reaches at most the covering radius of the whole sample from its node:
    # below (1 + margin) l_m for a saturated set; images within that reach close it
    reach = max((1.0 + margin) * lmax, slab + 2.0 * margin * lmax) * 1.05
    images = sample.images(nodes.x, reach)
    scale = thickness if sample.dim == 2 else 1.0
    grid, info = voronoi_grid(nodes.x, images, sample.surface_names, thickness=thickness,
                              description=f"Voronoi grid of {nodes.x.shape[0]} saturated random "
                                          f"nodes, l_m = {nodes.l_m:g} m, seed {seed}, in a "
                                          f"{sample.description}")
    if fractures:
        marks = map_fractures(grid, fractures)
        grid = replace(grid, fracture=marks.fracture, fracture_crossings=marks.crossings)
    sample_volume = sample.volume * scale
    err = (grid.volume.sum() - sample_volume) / sample_volume
    return grid, GridReport(nodes=nodes, tessellation=info, sample_volume=sample_volume,
                            volume_error=float(err))
