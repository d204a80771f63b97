"""Sample geometry, node sets and the Voronoi grid that flow and mechanics share.

- :class:`Sample` (gmsh): boxes, cylinders, rectangles, disks, CAD files;
- :func:`saturated_nodes`: random nodes with a minimum distance, to saturation;
- :func:`voronoi_grid`: the boundary-conforming Voronoi tessellation;
- :func:`random_grid`: all three in one call, with the DFN mapped;
- :func:`column`, :func:`regular_grid`: structured grids for scenes that need no more;
- :mod:`geometry.dfn`: reference fractures and the connections that cross them.
"""
from .build import GridReport, random_grid
from .dfn import Disk, Polygon, Segment, map_fractures, read_fractures
from .grid import Grid
from .nodes import NodeSet, saturated_nodes
from .sample import Sample
from .structured import column, regular_grid
from .voronoi import Images, voronoi_grid

__all__ = ["Grid", "column", "regular_grid", "Sample", "saturated_nodes", "NodeSet",
           "voronoi_grid", "Images", "random_grid", "GridReport", "Segment", "Polygon",
           "Disk", "map_fractures", "read_fractures"]
