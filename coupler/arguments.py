"""The arguments of the ``coupler`` command (:mod:`coupler.cli`): its commands, their
options and the checks of their values."""
from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["parser"]


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, got {value}")
    return value


def _positive_float(text: str) -> float:
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def parser() -> argparse.ArgumentParser:
    """The ``coupler`` command's parser: its commands and their arguments."""
    from . import __version__

    p = argparse.ArgumentParser(prog="coupler", description="Coupled hydro-mechanics and "
                                "fracture: run YAML case files, inspect and plot results.")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add_set(q):
        q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="override a case key, e.g. --set flow.material.porosity=0.4")

    q = sub.add_parser("run", help="run a case file")
    q.add_argument("case", type=Path)
    q.add_argument("-o", "--output", type=Path, help="results file (.nc)")
    add_set(q)
    q.add_argument("--progress", choices=("auto", "bar", "plain", "none"), default="auto",
                   help="progress display (default: a bar on a terminal, lines otherwise)")
    q.add_argument("--resume", action="store_true",
                   help="go on from OUT.nc.restart, the restart file of a run of the same "
                        "case (and --set values) that was killed, stopped or failed")
    q.add_argument("--max-steps", type=_positive_int, default=None, metavar="N",
                   help="stop after N coupling steps (a trial run; exit 0, status "
                        "'stopped', --resume goes on)")
    q.add_argument("--max-wall", type=_positive_float, default=None, metavar="SECONDS",
                   help="stop after SECONDS of wall time, at the next point the run can "
                        "stop at (a batch job's limit; exit 0, status 'stopped', "
                        "--resume goes on)")

    q = sub.add_parser("validate", help="check a case file without running it")
    q.add_argument("case", type=Path)
    q.add_argument("--resolved", action="store_true",
                   help="print the case as it runs (extends, --set and defaults applied) "
                        "as YAML")
    add_set(q)

    q = sub.add_parser("info", help="summarise a results or grid file")
    q.add_argument("file", type=Path)

    q = sub.add_parser("plot", help="plot results or grid files to PNG")
    q.add_argument("file", type=Path, nargs="+", help="one file, or several for load curves")
    q.add_argument("-o", "--output", type=Path, help="PNG file (default: FILE.png)")
    q.add_argument("--kind", choices=("auto", "fields", "cracks", "load"), default="auto",
                   help="fields (probes or profiles), cracks (broken facets), load "
                        "(load–displacement, one curve per file); auto picks")
    q.add_argument("--var", action="append", default=[], help="variable(s) to plot")
    q.add_argument("--probe", action="append", default=[], help="probe(s) to plot")

    q = sub.add_parser("check", help="check results or grid files against the results "
                                     "contract (names, dimensions, units, ranges)")
    q.add_argument("file", type=Path, nargs="+")

    q = sub.add_parser("export", help="export a results or grid file for ParaView (XDMF) "
                                      "or TOUGH (MESH, INCON)")
    q.add_argument("file", type=Path)
    q.add_argument("-o", "--output", type=Path, required=True,
                   help="output .xdmf file, or the TOUGH MESH file")
    q.add_argument("--format", choices=("xdmf", "tough"), default="xdmf")
    q.add_argument("--time", type=float, default=None,
                   help="tough: also write OUTPUT.incon from the results at this time [s] "
                        "(the nearest output time)")

    q = sub.add_parser("import-tough", help="a case file and a grid file from the flow "
                                            "part of a TOUGH deck")
    q.add_argument("deck", type=Path, help="TOUGH input file (with ELEME/CONNE, or a MESH "
                                           "file beside it)")
    q.add_argument("-o", "--output", type=Path, required=True, help="the case file to write")
    q.add_argument("--eos", choices=("eos9", "eos3", "eos4"), default=None,
                   help="the deck's equation of state (default: from MULTI)")

    q = sub.add_parser("grid", help="build a case's grid and write it (.nc or .xdmf)")
    q.add_argument("case", type=Path)
    q.add_argument("-o", "--output", type=Path, required=True)
    add_set(q)

    q = sub.add_parser("study", help="run an accuracy–cost study (dataset and chart)")
    q.add_argument("case", type=Path, metavar="STUDY", help="study file (.yaml)")
    q.add_argument("--resume", action="store_true",
                   help="keep the runs already in the study's dataset")
    q.add_argument("--check", action="store_true",
                   help="validate the study and every run's case, list the runs, run none")

    q = sub.add_parser("schema", help="print the case-file reference")
    q.add_argument("--markdown", action="store_true", help="as Markdown (docs/cases.md)")
    return p
