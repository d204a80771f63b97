"""Results files: NetCDF4 written as the run goes, read back with xarray.

The file is opened at the start of a run with an unlimited ``time`` dimension; every
output time is appended and flushed at once, so a crash or Ctrl-C loses no completed
output time. The ``status`` attribute, written when the file is closed, says how the
run ended: ``completed``, ``interrupted`` or ``failed: <why>``; a file without it was
not closed (the process was killed), and holds every output time flushed before that.

Attributes are written once and never rewritten: HDF5 cannot delete attributes from a
group that tracks creation order once it holds more than eight (h5py issue 1385).

Names follow the results contract (foundation issue): dimensions ``time``, ``node``,
``element``, ``dim``; coordinates ``time`` [s], ``x (node, dim)`` [m],
``element_nodes (element, two)``; probes as ``probe`` (names) and ``probe_x``.
"""
from __future__ import annotations

import datetime as _dt
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import h5py
import h5netcdf
import numpy as np

from . import __version__
from .interface import Variable
from .outputs import HDF5_SIGNATURE
from .schema import CaseError

__all__ = ["ResultsWriter", "ResultsFileError", "open_results", "differences"]


class ResultsWriter:
    """Append output times to a NetCDF4 file.

    Parameters
    ----------
    path : path
        File to create (overwritten if it exists).
    grid : geometry.Grid
        The shared grid; its geometry is written once.
    variables : sequence of Variable
        The time-dependent fields that :meth:`write` will receive.
    probes : (names, positions, nodes)
        From :func:`coupler.grids.probe_nodes`.
    attrs : mapping
        Global attributes (the case text, its name).
    """

    def __init__(self, path, grid, variables: Sequence[Variable],
                 probes=((), None, None), attrs: Mapping[str, str] | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.variables = {v.name: v for v in variables}
        self.n_times = 0
        self._f = h5netcdf.File(self.path, "w")
        f = self._f
        dims = {"time": None, "node": grid.n_nodes, "element": grid.n_elements,
                "dim": grid.dim, "two": 2}
        if any("dim2" in v.dims for v in variables):
            dims["dim2"] = grid.dim
        names, pts, nodes = probes
        if len(names):
            dims["probe"] = len(names)
        f.dimensions = dims
        self._static("x", ("node", "dim"), grid.x, "m", "node position")
        self._static("element_nodes", ("element", "two"), grid.element_nodes, None,
                     "node indices i, j of each element (connection)")
        self._static("volume", ("node",), grid.volume, "m3", "cell volume")
        self._static("area", ("element",), grid.area, "m2", "facet area")
        self._static("facet_centroid", ("element", "dim"), grid.facet_centroid, "m",
                     "facet centroid")
        if len(names):
            v = f.create_variable("probe", ("probe",), dtype=h5py.string_dtype())
            v[:] = np.array(list(names), dtype=object)
            v.attrs["long_name"] = "probe name"
            self._static("probe_x", ("probe", "dim"), pts, "m", "probe position")
            self._static("probe_node", ("probe",), np.asarray(nodes, dtype=np.int64), None,
                         "node nearest to each probe")
        t = f.create_variable("time", ("time",), dtype="f8")
        t.attrs.update({"units": "s", "long_name": "time", "standard_name": "time"})
        for v in variables:
            # one chunk per output time; fields (not scalars) deflated: damage, openings
            # and fracture-cell fields (NaN off the cells) shrink several times over
            packed = {"compression": "gzip", "compression_opts": 1, "shuffle": True} \
                if v.dims else {}
            var = f.create_variable(v.name, ("time", *v.dims), dtype="f8",
                                    chunks=(1, *[max(dims[d] or 1, 1) for d in v.dims]),
                                    **packed)
            var.attrs.update({"units": v.units, "long_name": v.long_name})
        coords = "x element_nodes" + (" probe_x" if len(names) else "")
        f.attrs.update({
            "title": "tough-rbsn-py results",
            "Conventions": "CF-1.8",
            "software": "tough-rbsn-py",
            "software_version": __version__,
            "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "coordinates": coords,
            **{k: str(val) for k, val in (attrs or {}).items()},
        })
        self._flush()

    def _flush(self):
        # h5py's flush, not h5netcdf's, which rewrites the _NCProperties attribute
        self._f._h5file.flush()

    def _static(self, name, dims, values, units, long_name):
        values = np.asarray(values)
        v = self._f.create_variable(name, dims, dtype=values.dtype)
        v[...] = values
        v.attrs["long_name"] = long_name
        if units is not None:
            v.attrs["units"] = units

    def write(self, time: float, values: Mapping[str, np.ndarray]) -> None:
        """Append one output time; ``values`` must hold every declared variable."""
        missing = set(self.variables) - set(values)
        if missing:
            raise KeyError(f"results: no value for {', '.join(sorted(missing))}")
        k = self.n_times
        self._f.resize_dimension("time", k + 1)
        self._f.variables["time"][k] = float(time)
        for name in self.variables:
            self._f.variables[name][k, ...] = np.asarray(values[name], dtype=float)
        self.n_times = k + 1
        self._flush()

    def copy_times(self, source, n: int) -> None:
        """Append the first ``n`` output times of the results file ``source`` (a run that
        resumes from its restart file starts a fresh file with what the old one held;
        :func:`coupler.restart.resumable` checks it first)."""
        with h5py.File(source, "r") as f:
            for k in range(n):
                self.write(float(f["time"][k]), {name: f[name][k] for name in self.variables})

    def write_scalar(self, name: str, value: float, units: str | None, long_name: str) -> None:
        """A time-independent result (e.g. ``crack_initiation_time``)."""
        if name in self._f.variables:
            self._f.variables[name][...] = value
        else:
            self._static(name, (), np.asarray(value, dtype=float), units, long_name)
        self._flush()

    def write_image(self, name: str, image: np.ndarray, extent, long_name: str) -> None:
        """A plan-view image ``[x, y]`` (``plan_x, plan_y`` pixels) over ``extent``
        ``(x0, x1, y0, y1)`` [m], with the pixel-centre coordinates."""
        nx, ny = image.shape
        f = self._f
        if name in f.variables:
            f.variables[name][...] = image.astype(np.uint8)
        else:
            f.dimensions.update({"plan_x": nx, "plan_y": ny})
            x0, x1, y0, y1 = extent
            self._static("plan_x", ("plan_x",), x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx,
                         "m", "plan-view pixel centre x")
            self._static("plan_y", ("plan_y",), y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny,
                         "m", "plan-view pixel centre y")
            self._static(name, ("plan_x", "plan_y"), image.astype(np.uint8), "1", long_name)
        self._flush()

    def close(self, status: str = "completed", statistics: dict | None = None) -> None:
        """Close the file with its ``status``; ``statistics`` (component kind → counts)
        are written as the attributes ``<kind>_statistics``, "name = value, …"."""
        if self._f is None:
            return
        self._f.attrs["status"] = status
        for kind, counts in (statistics or {}).items():
            if counts:
                self._f.attrs[f"{kind}_statistics"] = ", ".join(
                    f"{k} = {v:g}" for k, v in counts.items())
        self._f.close()
        self._f = None

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close("completed" if exc_type is None else f"failed: {exc_type.__name__}")


class ResultsFileError(CaseError):
    """A file given as a results file that is not one (empty, truncated, foreign)."""

    def __init__(self, path, message: str):
        super().__init__(str(path), message + _siblings(Path(path)))


def _siblings(path: Path) -> str:
    """Where the data of a results file are, when not (all) in it."""
    notes = []
    for suffix, what in ((".before-resume", "the output times before a --resume that "
                                            "was cut short (an older version's copy)"),
                         (".resuming", "a --resume's copy in progress"),
                         (".restart", "the restart file (`coupler run CASE -o "
                                      f"{path.name} --resume` goes on from it)")):
        other = path.with_name(path.name + suffix)
        if other.is_file():
            notes.append(f"{other.name}: {what}")
    return ("; beside it: " + "; ".join(notes)) if notes else ""


#: What each kind of file this project writes holds at least.
_KINDS = {"results": ("time", "x", "element_nodes"), "grid": ("x", "element_nodes"),
          "study": ("run",)}


def open_results(path):
    """Open a results (or grid, or study) file as an :class:`xarray.Dataset`, loaded in
    memory.

    Raises
    ------
    FileNotFoundError
        No such file.
    ResultsFileError
        A file that is empty, not HDF5, damaged or truncated, or a NetCDF file that none
        of this project's commands wrote (it names what is missing, and where the data
        of an interrupted or resumed run are).
    BlockingIOError
        A run is writing it.
    """
    import xarray as xr

    path = Path(path)
    if path.is_dir():
        raise ResultsFileError(path, "is a directory, not a results file")
    if not path.is_file():
        raise FileNotFoundError(f"results file not found: {path}" + _siblings(path))
    with open(path, "rb") as f:
        head = f.read(8)
    if not head:
        raise ResultsFileError(path, "is empty (0 bytes): not a results file")
    if head != HDF5_SIGNATURE:
        raise ResultsFileError(path, f"is not a NetCDF-4/HDF5 file (it begins with "
                                     f"{head!r}); `coupler run` writes NetCDF-4")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except BlockingIOError:      # HDF5's lock: a run is writing it
        raise BlockingIOError(f"{path} is open for writing (a run still going?); "
                              f"HDF5_USE_FILE_LOCKING=FALSE reads it meanwhile, as of its "
                              f"last output time") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ResultsFileError(path, f"is a damaged or truncated HDF5 file, or not one "
                                     f"xarray reads ({type(exc).__name__}: "
                                     f"{str(exc).splitlines()[0] if str(exc) else ''})") \
            from None
    names = set(ds.variables) | set(ds.dims)
    if not any(all(n in names for n in need) for need in _KINDS.values()):
        lacks = ", ".join(n for n in _KINDS["results"] if n not in names)
        raise ResultsFileError(path, f"is a NetCDF file, but not a results, grid or study "
                                     f"file of tough-rbsn-py: it has no {lacks}")
    return ds


def variables_for(components: Iterable, selected: Sequence[str] = ()) -> list[Variable]:
    """Output variables of the components (first component wins on a shared name)."""
    out: dict[str, Variable] = {}
    for comp in components:
        if comp is None:
            continue
        for name in comp.output_var_names:
            out.setdefault(name, comp.variable(name))
    if selected:
        unknown = [s for s in selected if s not in out]
        if unknown:
            raise CaseError("output.variables", f"unknown variable(s) {', '.join(unknown)}; "
                                                f"available: {', '.join(out)}")
        out = {k: out[k] for k in selected}
    return list(out.values())


def differences(a, b, skip=()) -> dict[str, float]:
    """How far results dataset ``b`` is from ``a``: per numeric variable (but those in
    ``skip``), ``max |a − b| / max |a|`` (absolute where a is all zero; equal values,
    infinities included, differ by 0), inf where their NaNs are not in the same places.
    Two runs of a case on different numbers of processes are compared so."""
    import numpy as np

    out = {}
    for name, var in a.data_vars.items():
        x, y = var.values, b[name].values
        if x.dtype.kind != "f" or not x.size or name in skip:
            continue
        if x.shape != y.shape or not np.array_equal(np.isnan(x), np.isnan(y)):
            out[name] = float("inf")
            continue
        x, y = x[~np.isnan(x)], y[~np.isnan(y)]
        if not x.size:
            out[name] = 0.0
            continue
        scale = np.abs(x).max()
        with np.errstate(invalid="ignore"):          # inf − inf: an unbounded measure
            diff = np.where(x == y, 0.0, np.abs(x - y)).max()
        out[name] = float(diff / (scale if np.isfinite(scale) and scale > 0 else 1.0))
    return out
