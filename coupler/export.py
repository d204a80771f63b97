"""Export results and grids to XDMF (with HDF5 heavy data) for ParaView, via meshio.

Nodes become points, connections become line cells; node fields are point data and
element fields are cell data at every output time. Vectors are padded to three
components and tensors flattened to nine, as ParaView expects.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .post import is_grid_file
from .results import open_results

__all__ = ["export_xdmf"]


def _pad3(a: np.ndarray) -> np.ndarray:
    """Pad a trailing dimension of size 2 to 3 (points and vectors in 2-D)."""
    if a.shape[-1] == 3:
        return a
    pad = [(0, 0)] * (a.ndim - 1) + [(0, 3 - a.shape[-1])]
    return np.pad(a, pad)


def _as_paraview(values: np.ndarray) -> np.ndarray:
    if values.ndim == 1:
        return values
    if values.ndim == 2:
        return _pad3(values)
    n, d1, d2 = values.shape
    full = np.zeros((n, 3, 3))
    full[:, :d1, :d2] = values
    return full.reshape(n, 9)


def _export_fracture_surface(ds, name: str) -> None:
    """The facets of fracture connections as triangles (seed Fig. 4c), by fracture id."""
    import meshio

    from geometry import Grid
    from geometry.dfn import fracture_surface

    grid = Grid.from_dataset(ds)
    verts, tris, elem = fracture_surface(grid)
    meshio.write_points_cells(name, verts, [("triangle", tris)],
                              cell_data={"fracture": [grid.fracture[elem].astype(float)],
                                         "element": [elem.astype(float)]},
                              file_format="xdmf")


def _export_cracks(ds, name: str) -> None:
    """The broken facets at the last output time as a surface, with their crack opening."""
    import meshio

    from geometry import Grid
    from geometry.dfn import fracture_surface

    from .plotting import _grid_part

    grid = Grid.from_dataset(_grid_part(ds, name))
    broken = np.flatnonzero(ds["damage"].values[-1] >= 1)
    verts, tris, elem = fracture_surface(grid, broken)
    meshio.write_points_cells(name, verts, [("triangle", tris)],
                              cell_data={"crack_opening": [ds["crack_opening"].values[-1][elem]],
                                         "element": [elem.astype(float)]},
                              file_format="xdmf")


def export_xdmf(path, out) -> Path:
    """Write ``out`` (.xdmf, and its .h5 beside it) from a results or grid file.

    For a 3-D grid file with fractures, ``<out>_fractures.xdmf`` holds the fracture
    facets as a surface; for a 3-D result with broken elements, ``<out>_cracks.xdmf``
    holds the broken facets at the last output time."""
    import meshio

    ds = open_results(path)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    points = _pad3(ds["x"].values.astype(float))
    cells = [("line", ds["element_nodes"].values.astype(np.int64))]
    cwd = os.getcwd()
    # meshio writes the .h5 next to the .xdmf using a relative name: write from there
    os.chdir(out.parent.resolve())
    try:
        if is_grid_file(ds):
            point_data = {n: _as_paraview(ds[n].values) for n in ("volume",)}
            cell_data = {n: [_as_paraview(ds[n].values.astype(float))]
                         for n in ("area", "length", "fracture") if n in ds}
            meshio.write_points_cells(out.name, points, cells, point_data=point_data,
                                      cell_data=cell_data, file_format="xdmf")
            if points.shape[0] and ds.sizes["dim"] == 3 and "fracture" in ds \
                    and (ds["fracture"].values >= 0).any():
                _export_fracture_surface(ds, out.with_name(out.stem + "_fractures.xdmf").name)
        else:
            node = [n for n, v in ds.data_vars.items()
                    if v.dims[:2] == ("time", "node")]
            elem = [n for n, v in ds.data_vars.items()
                    if v.dims[:2] == ("time", "element")]
            if "damage" in ds and ds.sizes["dim"] == 3 and (ds["damage"].values[-1] >= 1).any():
                _export_cracks(ds, out.with_name(out.stem + "_cracks.xdmf").name)
            with meshio.xdmf.TimeSeriesWriter(out.name) as w:
                w.write_points_cells(points, cells)
                for k, t in enumerate(ds["time"].values):
                    w.write_data(float(t),
                                 point_data={n: _as_paraview(ds[n].values[k]) for n in node},
                                 cell_data={n: [_as_paraview(ds[n].values[k])] for n in elem})
    finally:
        os.chdir(cwd)
    return out
