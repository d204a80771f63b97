"""The ``coupler`` command.

::

    coupler run CASE.yaml [-o OUT.nc] [--set key=value ...] [--resume] [--max-steps N]
                 [--max-wall SECONDS]
    coupler validate CASE.yaml [--set key=value ...]
    coupler info OUT.nc
    coupler check OUT.nc [OUT2.nc ...]
    coupler plot OUT.nc [OUT2.nc ...] [-o OUT.png] [--kind auto|fields|cracks|load]
                 [--var NAME ...] [--probe NAME ...]
    coupler export OUT.nc -o OUT.xdmf
    coupler grid CASE.yaml -o GRID.nc|GRID.xdmf
    coupler schema [--markdown]
    coupler study STUDY.yaml [--resume] [--check]

Exit codes: 0 success; 2 bad input (the message names the dotted key, or the file);
1 a run that failed (the message says why; results up to the failure are kept); 130
interrupted by Ctrl-C or SIGTERM, from the moment the command starts (during a run the
results up to then are kept, with a restart file that ``--resume`` goes on from; during
set-up nothing has been written). ``docs/errors.md`` lists what each failure prints.
"""
from __future__ import annotations

import signal
import sys
import time as _time
from pathlib import Path

from .arguments import parser

__all__ = ["main"]

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


_SIGNALLED: list[int] = []


def _terminate(signum, frame):
    _SIGNALLED.append(signum)
    raise KeyboardInterrupt


def _check_signalled() -> None:
    """Raise the interruption a signal asked for during the set-up: raised inside a C
    callback (numba's compilation, gmsh), KeyboardInterrupt is printed as "ignored" and
    lost, and the command would go on as if nothing had been asked."""
    if _SIGNALLED:
        raise KeyboardInterrupt


def _quiet_interrupts(previous):
    """A ``sys.unraisablehook`` that stays silent about the interruption a signal raised
    inside a C callback (numba's compilation cache, gmsh): the interpreter would print
    it, traceback and all, as "ignored"; :func:`_check_signalled` raises it again.
    Everything else goes to ``previous``."""
    def hook(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and _SIGNALLED:
            return
        previous(unraisable)
    return hook


def main(argv=None) -> int:
    """Entry point of the ``coupler`` command; returns the exit code.

    SIGTERM is Ctrl-C from the first instant: during set-up either ends the command with
    exit 130 and a message (a run in progress has its own handling,
    :func:`coupler.progress.signals_as_interrupt`)."""
    from . import parallel

    _SIGNALLED.clear()
    try:
        previous = {s: signal.signal(s, _terminate) for s in (signal.SIGTERM, signal.SIGINT)}
    except ValueError:                   # not in the main thread
        previous = None
    hook, sys.unraisablehook = sys.unraisablehook, _quiet_interrupts(sys.unraisablehook)
    try:
        if parallel.size() == 1:
            return _main(argv)
        return _main_of_many(argv)
    except BrokenPipeError:              # `coupler info OUT.nc | head`: the reader is done
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except (KeyboardInterrupt, Exception) as exc:
        # an interruption raised inside an extension module's initialisation comes out
        # as that import's failure ("numba._devicearray failed to import")
        if not (isinstance(exc, KeyboardInterrupt) or _SIGNALLED):
            raise
        if parallel.is_first():
            print("interrupted before the run started: nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        for s, handler in (previous or {}).items():
            signal.signal(s, handler)
        sys.unraisablehook = hook
        _forget_interrupts_caught_in_exec()


def _main_of_many(argv) -> int:
    """The command on one of several processes (``mpirun -n N coupler run``): only the
    first prints; a failure that escapes on one process ends them all (the others would
    wait for it in their next collective operation)."""
    import contextlib
    import io
    import os
    import traceback

    from . import parallel

    first = parallel.is_first()
    quiet = contextlib.ExitStack()
    if not first:
        sink = quiet.enter_context(open(os.devnull, "w"))
        quiet.enter_context(contextlib.redirect_stdout(sink))
        quiet.enter_context(contextlib.redirect_stderr(io.StringIO()))
    try:
        with quiet:
            return _main(argv)
    except (KeyboardInterrupt, BrokenPipeError):
        raise
    except Exception:
        print(f"process {parallel.rank()} of {parallel.size()} failed:\n"
              f"{traceback.format_exc()}", file=sys.stderr, flush=True)
        parallel.abort(EXIT_FAILED)
        raise


def _forget_interrupts_caught_in_exec() -> None:
    """Keep the exit code the command returns after an interruption it handled.

    CPython 3.11 marks an interpreter to die by SIGINT at exit when a KeyboardInterrupt
    leaves code run by ``exec`` or ``eval`` of a string (``PyRun_String``: the
    ``__init__`` that :mod:`dataclasses` writes while a module is imported), even if
    the program catches it further up: a signal in such an instant of the set-up turned
    exit 130 into a death by SIGINT. Each such evaluation clears the mark as it begins,
    so one that ends normally puts it right."""
    exec("pass", {})


def _main(argv) -> int:
    import warnings

    from .schema import CaseError

    try:
        args = parser().parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    from . import parallel

    if parallel.size() > 1 and args.command != "run":
        print(f"error: coupler {args.command} runs on one process; of the commands, only "
              f"`coupler run` runs under mpirun", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        with warnings.catch_warnings():
            # numpy's warnings on bad input (inf, nan) would be printed beside the one
            # message; every such input is refused with its own
            warnings.simplefilter("ignore", RuntimeWarning)
            return _COMMANDS[args.command](args)
    except CaseError as exc:
        where = f"{args.case}: " if getattr(args, "case", None) else ""
        print(f"error: {where}{exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (FileNotFoundError, BlockingIOError) as exc:   # no such file, or one that
        print(f"error: {exc}", file=sys.stderr)         # a run is writing (its lock)
        return EXIT_BAD_INPUT


# ------------------------------------------------------------------ commands
def _cmd_validate(args) -> int:
    from .case import load_case
    from .runner import prepare

    case = load_case(args.case, args.set)
    setup = prepare(case)
    _check_signalled()
    if args.resolved:
        print(case.resolved_text, end="")
    comps = ", ".join(f"{c.kind}: {c.model}" for c in setup.components) or "none"
    print(f"{'# ' if args.resolved else ''}{args.case}: ok ({setup.grid.n_nodes} nodes, "
          f"{setup.grid.n_elements} elements; "
          f"{comps}; {len(case.output_times())} output times to t = "
          f"{case.config['time']['end']:g} s)")
    for comp in setup.components:
        comp.finalize()
    return EXIT_OK


def _output_path(case, given: Path | None) -> Path:
    if given is not None:
        return given
    name = case.config["output"]["file"] or f"{case.name}.nc"
    return (case.base_dir / name) if not Path(name).is_absolute() else Path(name)


def _cmd_run(args) -> int:
    from .case import load_case
    from .outputs import OutputLock, check_output
    from .restart import load, restart_path
    from .runloop import case_inputs

    from .parallel import OnFirst, on_first

    case = load_case(args.case, args.set)
    out = _output_path(case, args.output)
    # the output is checked, and locked, before anything is built or touched (by the
    # first process of several)
    on_first(check_output, out, case_inputs(case), key="-o" if args.output else "output.file")
    lock = OnFirst(lambda: OutputLock(out).acquire())
    try:
        if args.resume:          # the restart file checked before the set-up, not after
            load(restart_path(out), case)
        return _run_locked(args, case, out, lock)
    finally:
        lock.release()


def _run_locked(args, case, out, lock) -> int:
    from .restart import restart_path
    from .runloop import RunFailed, StopToken, run
    from .runner import SilentProgress, prepare

    from .parallel import first_says, is_first

    mode = args.progress if is_first() else "none"
    if mode == "auto":
        mode = "bar" if sys.stderr.isatty() else "plain"
    t0 = _time.perf_counter()
    if mode != "none":
        print(f"setting up {case.name}: grid ({case.config['grid']['type']}), "
              f"{case.config['flow']['model']} flow, {case.config['mechanics']['model']} "
              f"mechanics …", file=sys.stderr, flush=True)
    setup = prepare(case)
    _check_signalled()
    if mode != "none":
        print(f"set up in {_time.perf_counter() - t0:.1f} s: {setup.grid.n_nodes} nodes, "
              f"{setup.grid.n_elements} elements", file=sys.stderr, flush=True)
    if args.resume and mode != "none":
        print(f"resuming from {restart_path(out)}", file=sys.stderr, flush=True)
    elif first_says(restart_path(out).exists()) and mode != "none":
        print(f"note: {restart_path(out)} of an earlier run is replaced (--resume goes on "
              f"from it instead)", file=sys.stderr, flush=True)
    from .progress import BarProgress, PlainProgress, signals_as_interrupt

    progress = {"bar": BarProgress, "plain": PlainProgress, "none": SilentProgress}[mode]()
    stop = StopToken()
    try:
        with signals_as_interrupt(stop):
            outcome = run(case, out, progress=progress, setup=setup, resume=args.resume,
                          lock=lock, max_steps=args.max_steps, max_wall=args.max_wall,
                          stop=stop)
    except RunFailed as exc:     # the component's failure: results kept, exit 1
        outcome = exc.outcome
    done = outcome.status in ("completed", "stopped")
    print(f"{outcome.status}: {outcome.message}; results: {out}",
          file=sys.stdout if done else sys.stderr)
    return {"completed": EXIT_OK, "stopped": EXIT_OK,
            "interrupted": EXIT_INTERRUPTED}.get(outcome.status, EXIT_FAILED)


def _cmd_info(args) -> int:
    from .post import describe

    print(describe(args.file))
    return EXIT_OK


def _cmd_plot(args) -> int:
    from .outputs import check_output
    from .plotting import plot_files
    from .schema import CaseError

    out = args.output or args.file[0].with_suffix(".png")
    kinds = {".png": "PNG", ".pdf": "PDF", ".svg": "XML"}
    if out.suffix.lower() not in kinds:
        raise CaseError("-o", f"plot writes PNG, PDF or SVG: give a .png, .pdf or .svg "
                              f"file, not {out}")
    check_output(out, args.file, replaces=(kinds[out.suffix.lower()],))
    plot_files(args.file, out, variables=args.var, probes=args.probe, kind=args.kind)
    print(f"wrote {out}")
    return EXIT_OK


def _cmd_check(args) -> int:
    from .contract import check_file

    bad = 0
    for path in args.file:
        problems = check_file(path)
        for p in problems:
            print(f"{path}: {p}")
        bad += len(problems)
        print(f"{path}: {'ok' if not problems else f'{len(problems)} problem(s)'}")
    return EXIT_FAILED if bad else EXIT_OK


def _cmd_export(args) -> int:
    from .export import export_xdmf
    from .outputs import check_output
    from .schema import CaseError

    if args.format == "tough":
        return _export_tough(args)
    if args.output.suffix.lower() != ".xdmf":
        raise CaseError("-o", f"export writes XDMF: give a .xdmf file, not {args.output}")
    check_output(args.output, [args.file], replaces=("XML",))
    check_output(args.output.with_suffix(".h5"), [args.file])
    export_xdmf(args.file, args.output)
    print(f"wrote {args.output} (+ {args.output.with_suffix('.h5').name})")
    return EXIT_OK


def _export_tough(args) -> int:
    from .outputs import check_output
    from .results import open_results
    from .tough import export_mesh

    open_results(args.file).close()          # a clear message for a file that is not one
    check_output(args.output, [args.file], replaces=("TOUGH",))
    if args.time is not None:
        check_output(args.output.with_suffix(".incon"), [args.file], replaces=("TOUGH",))
    written = export_mesh(args.file, args.output, args.time)
    print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_OK


def _cmd_import_tough(args) -> int:
    from .outputs import check_output
    from .schema import CaseError
    from .tough import import_deck

    if not args.deck.is_file():
        raise CaseError("DECK", f"{args.deck} is not a regular file" if args.deck.exists()
                        else f"file not found: {args.deck}")
    check_output(args.output, [args.deck], replaces=("imported case",))
    check_output(args.output.with_suffix(".grid.nc"), [args.deck])
    report = import_deck(args.deck, args.output, args.eos)
    print(f"wrote {report.case} and {report.grid} (flow.model {report.model})")
    for note in report.notes:
        print(f"  not carried over: {note}")
    return EXIT_OK


def _cmd_grid(args) -> int:
    from .case import load_case
    from .grids import build_grid
    from .outputs import check_output
    from .runloop import case_inputs
    from .schema import CaseError

    case = load_case(args.case, args.set)
    suffix = args.output.suffix.lower()
    if suffix not in (".nc", ".xdmf"):
        raise CaseError("-o", f"give a .nc or .xdmf file, not {args.output}")
    inputs = case_inputs(case)
    check_output(args.output, inputs, replaces=("NetCDF/HDF5",) if suffix == ".nc"
                 else ("XML",))
    if suffix == ".xdmf":
        check_output(args.output.with_suffix(".h5"), inputs)
    grid = build_grid(case.config["grid"])
    _check_signalled()
    args.output.parent.mkdir(parents=True, exist_ok=True)
    ds = grid.to_dataset()
    ds.attrs["case"] = case.resolved_text
    if suffix == ".nc":
        ds.to_netcdf(args.output, engine="h5netcdf")
    else:
        from .export import export_xdmf

        tmp = args.output.with_suffix(".grid.nc")
        ds.to_netcdf(tmp, engine="h5netcdf")
        try:
            export_xdmf(tmp, args.output)
        finally:
            tmp.unlink()
    print(f"wrote {args.output}: {grid.n_nodes} nodes, {grid.n_elements} connections, "
          f"{grid.boundary_node.size} boundary facets")
    return EXIT_OK


def _cmd_schema(args) -> int:
    from .case import schema_markdown

    sys.stdout.write(schema_markdown())
    return EXIT_OK


def _cmd_study(args) -> int:
    from .study import load_study, run_study

    study = load_study(args.case)
    if args.check:
        for r in study.runs:
            print(f"{r.key}: {r.case.name} {' '.join(r.overrides)}")
        print(f"{args.case}: ok ({len(study.runs)} runs; dataset "
              f"{study.directory / (study.name + '.nc')}, chart {study.chart})")
        return EXIT_OK
    from .runloop import StopToken

    stop = StopToken()
    from .progress import signals_as_interrupt

    with signals_as_interrupt(stop):
        try:
            ds = run_study(study, progress=lambda m: print(m, file=sys.stderr, flush=True),
                           resume=args.resume, stop=stop)
        except KeyboardInterrupt:
            print(f"interrupted; the runs done are in {study.directory} (go on with "
                  f"--resume)", file=sys.stderr)
            return EXIT_INTERRUPTED
    bad = int((ds["status"].values != "completed").sum())
    print(f"wrote {study.directory / (study.name + '.nc')} and {study.chart}: "
          f"{ds.sizes['run']} runs" + (f", {bad} not completed" if bad else ""))
    return EXIT_FAILED if bad else EXIT_OK


_COMMANDS = {"study": _cmd_study, "run": _cmd_run, "validate": _cmd_validate, "info": _cmd_info,
             "plot": _cmd_plot, "export": _cmd_export, "grid": _cmd_grid, "check": _cmd_check,
             "import-tough": _cmd_import_tough,
             "schema": _cmd_schema}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
