"""Sample geometry, node sets and the Voronoi grid that flow and mechanics share."""
from .grid import Grid
from .structured import column, regular_grid

__all__ = ["Grid", "column", "regular_grid"]
