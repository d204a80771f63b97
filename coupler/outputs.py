"""Where a run writes: the output location checked before set-up, and its lock.

A run's results file is checked before anything is built (:func:`check_output`): not a
directory, not under a file, not one of the case's own input files, not an existing file
that is not a results file, on a device that takes a write. Then the run takes its lock
(:class:`OutputLock`, ``<results>.lock`` beside the results file) before it touches
anything: a second run pointed at the same results file is refused while the first
holds it, and leaves every file as it was.
"""
from __future__ import annotations

import errno
import fcntl
import os
import socket
from pathlib import Path
from typing import Iterable

from .schema import CaseError

__all__ = ["check_output", "OutputLock", "lock_path", "HDF5_SIGNATURE", "SIGNATURES"]

#: The first bytes of an HDF5 (NetCDF-4) file.
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"

#: Bytes written (and removed) to check that the output's device takes a write.
_PROBE_BYTES = 1 << 16


def lock_path(results) -> Path:
    """The lock file of a results file: ``<results>.lock`` beside it."""
    results = Path(results)
    return results.with_name(results.name + ".lock")


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and a.samefile(b))
    except OSError:
        return False


#: The first bytes of the kinds of file a command may replace.
SIGNATURES = {"NetCDF/HDF5": (HDF5_SIGNATURE,), "PNG": (b"\x89PNG",), "PDF": (b"%PDF",),
              "XML": (b"<?xml", b"<Xdmf", b"<svg"), "TOUGH": (b"ELEME", b"INCON"),
              "imported case": (b"# Imported by `c",)}


def check_output(path, inputs: Iterable[Path] = (), key: str = "-o",
                 replaces: tuple[str, ...] = ("NetCDF/HDF5",)) -> Path:
    """Check that a file can be written at ``path`` before anything is built.

    Parameters
    ----------
    path : path
        The file to write (a results file, a figure, an export).
    inputs : paths
        Files the command reads (the case file, a grid or geometry file, the results
        file plotted): never overwritten.
    key : str
        What the message names (``-o`` or ``output.file``).
    replaces : tuple of str
        The kinds of existing file (keys of :data:`SIGNATURES`) the command may replace:
        any other existing file is kept and the command refused.

    Raises
    ------
    CaseError
        Naming ``key`` and saying what is wrong with the location.
    """
    text = str(path)
    if not text.strip():
        raise CaseError(key, "the results file name is empty")
    path = Path(path)
    if path.is_dir():
        raise CaseError(key, f"{path} is a directory; give a results file, e.g. "
                             f"{path / 'results.nc'}")
    for source in inputs:
        if source is not None and _same(path, Path(source)):
            raise CaseError(key, f"{path} is an input of this case ({source}); writing "
                                 f"results there would destroy it")
    if path.exists():
        if not path.is_file():
            raise CaseError(key, f"{path} exists and is not a regular file")
        if not _is_kind(path, replaces):
            raise CaseError(key, f"{path} exists and is not a {' or '.join(replaces)} "
                                 f"file: this command replaces only such a file (remove "
                                 f"it, or choose another name)")
    if path.exists() and "NetCDF/HDF5" in replaces:
        holder = OutputLock(path).holder()
        if holder is not None:
            raise CaseError(key, f"{path} is being written by another run ({holder}); "
                                 f"wait for it to end, or write elsewhere")
        _not_being_written(path, key)
    parent = path.parent
    ancestor = parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise CaseError(key, f"cannot write {path}: {ancestor} is a file, not a directory")
    _probe_write(ancestor, path, key)
    return path


def _is_kind(path: Path, kinds: tuple[str, ...]) -> bool:
    try:
        with open(path, "rb") as f:
            head = f.read(16)
    except OSError:
        return False
    if head == b"":                                  # an empty file holds nothing
        return True
    return any(head.lstrip().startswith(sig) for kind in kinds for sig in SIGNATURES[kind])


def _not_being_written(path: Path, key: str) -> None:
    """Refuse a results file that some process holds open for writing (HDF5's own
    file lock; a run of this version also holds :class:`OutputLock`)."""
    if path.stat().st_size == 0:
        return
    import h5py

    try:
        h5py.File(path, "r").close()
    except BlockingIOError:
        raise CaseError(key, f"{path} is open for writing by another process; wait for "
                             f"it to end, or write elsewhere") from None
    except OSError:
        pass        # a damaged results file: a new run may replace it


def _probe_write(directory: Path, path: Path, key: str) -> None:
    """Write and remove a small file in ``directory``: a read-only or full device
    fails here, before set-up, rather than at the first output time."""
    probe = directory / f".{path.name}.probe-{os.getpid()}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        try:
            left = _PROBE_BYTES
            while left > 0:              # a write may take part of it: the rest fails
                left -= os.write(fd, b"\0" * left)
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        why = {errno.ENOSPC: "the device is full", errno.EDQUOT: "the disk quota is full",
               errno.EROFS: "the file system is read-only",
               errno.EACCES: "permission denied",
               errno.EPERM: "permission denied"}.get(exc.errno, exc.strerror)
        raise CaseError(key, f"cannot write {path}: {why} ({directory})") from None
    finally:
        try:
            probe.unlink()
        except OSError:
            pass


class OutputLock:
    """An exclusive lock on a results file, held from before a run touches anything
    until it has closed its files.

    The lock is ``flock`` on ``<results>.lock``, which holds the pid and host of the
    run; the file is removed when the lock is released. A second :meth:`acquire` on the
    same results file, from any process, raises a CaseError (``-o``) naming the run
    that holds it.

    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "out.nc"
    >>> with OutputLock(out):
    ...     OutputLock(out).acquire()  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    coupler.schema.CaseError: -o: ... is being written by another run (pid ...); ...
    """

    def __init__(self, results):
        self.results = Path(results)
        self.path = lock_path(self.results)
        self._fd: int | None = None

    def acquire(self) -> "OutputLock":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    raise
                raise CaseError("-o", f"{self.results} is being written by another run "
                                      f"({self._holder()}); wait for it to end, or "
                                      f"write elsewhere") from None
            # the holder may have removed the file between our open and our lock
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode())
        self._fd = fd
        return self

    def holder(self) -> str | None:
        """Who holds the lock (``pid N on HOST``), or None if nobody does."""
        try:
            fd = os.open(self.path, os.O_RDONLY)
        except OSError:
            return None
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return self._holder()
        else:
            fcntl.flock(fd, fcntl.LOCK_UN)
            return None
        finally:
            os.close(fd)

    def _holder(self) -> str:
        try:
            return self.path.read_text().strip() or "pid unknown"
        except OSError:
            return "pid unknown"

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass
        os.close(self._fd)           # closing the descriptor releases the flock
        self._fd = None

    def __enter__(self) -> "OutputLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
