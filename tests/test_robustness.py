"""Bad input and faults: every one ends in one clear message and an exit code, and no
existing file changes.

Each test asserts the exit code (2 bad input, 1 a failed run, 130 interrupted), the
dotted key or the file in the message, no traceback, and that every file that was there
is unchanged (hashes before and after). ``docs/errors.md`` lists the same classes."""
from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from coupler import load_text, prepare, run
from coupler.results import ResultsWriter, open_results
from tests.conftest import CASES, MINIMAL_CASE, ROOT


def _hashes(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def refused(cli, tmp_path):
    """Call the CLI, assert exit ``code`` with ``words`` in one message and no
    traceback, and that no file in ``tmp_path`` changed (or appeared)."""
    def _check(*argv, code=2, words=()):
        before = _hashes(tmp_path)
        got, out, err = cli(*argv)
        assert got == code, (got, out, err)
        assert "Traceback" not in err + out
        for w in words:
            assert w in err, (w, err)
        assert "Warning" not in err, err
        after = _hashes(tmp_path)
        assert after == before, "a refused command changed files"
        return err
    return _check


# ---------------------------------------------------------------- numbers
@pytest.mark.parametrize("value", ["nan", "NaN", ".nan", "inf", "-inf", ".inf", "-.inf",
                                   "1e999"])
@pytest.mark.parametrize("key", ["flow.material.porosity", "time.step", "time.end",
                                 "grid.cells", "grid.length", "grid.origin[0]",
                                 "flow.fields.saturation"])
def test_non_finite_numbers_are_refused(write_case, refused, key, value):
    """NaN and infinities, however YAML spells them, at number, integer, list and
    expression keys: exit 2 naming the key (``time.step=nan`` used to hang)."""
    path = write_case()
    if "[" in key:       # a list entry: the whole list given
        base = key.split("[")[0]
        refused("validate", path, "--set", f"{base}=[{value}, 0, 0]", words=(f"{key}:",))
    else:
        refused("validate", path, "--set", f"{key}={value}", words=(f"{key}:",))


@pytest.mark.parametrize("value", ["1e300", "1e20", "2.5", "true", "ten"])
@pytest.mark.parametrize("key", ["grid.cells", "grid.seed"])
def test_bad_integers_are_refused(write_case, refused, key, value):
    path = write_case()
    if key == "grid.seed":
        path = CASES / "uniaxial_tension_2d.yaml"
    refused("validate", path, "--set", f"{key}={value}", words=(f"{key}:",))


def test_range_message_has_no_unit_one(write_case, refused):
    err = refused("validate", write_case(), "--set", "flow.material.porosity=1.5")
    assert "flow.material.porosity: 1.5 is outside (0, 1)" in err


def test_one_message_without_numpy_warnings(write_case, refused):
    err = refused("validate", write_case(), "--set", "grid.length=inf",
                  words=("grid.length:",))
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("key", ["time.end", "time.output_interval"])
def test_output_time_count_is_bounded(write_case, refused, key):
    """A huge end time or a tiny output interval: refused before any output time is
    built (validate used to allocate without bound)."""
    value = "1e300" if key == "time.end" else "1e-300"
    t0 = time.perf_counter()
    refused("validate", write_case(), "--set", f"{key}={value}", words=("time.",))
    assert time.perf_counter() - t0 < 5


# ------------------------------------------------------------ expressions
@pytest.mark.parametrize("text,words", [
    ("10**10**10", "not a finite number"), ("1/0", "not a finite number"),
    ("0**-1", "not a finite number"), ("(-1)**0.5", "not a finite number"),
    ("max(1)", "max takes 2 arguments"), ("clip(x)", "clip takes 3 arguments"),
    ("+".join(["0.001"] * 1000), "nested"), ("(" * 500 + "1" + ")" * 500, "cannot parse"),
    ("x" * 20000, "characters"), (".nan", "finite"), ("'nan'", "finite")])
def test_bad_expressions_are_refused(write_case, refused, text, words):
    refused("validate", write_case(), "--set", f"flow.fields.saturation={text}",
            words=("flow.fields.saturation:", words))


def test_expression_out_of_range_over_the_grid(refused):
    """A non-constant expression is checked over the grid at t = 0: a Young's modulus
    whose sign flips is refused (it used to run with the stress sign flipped)."""
    refused("validate", CASES / "swelling.yaml", "--set",
            "mechanics.material.youngs_modulus=-18e6 + 0*x",
            words=("mechanics.material.youngs_modulus:", "-1.8e+07 Pa", "outside > 0",
                   "t = 0 s"))


def test_expression_of_saturation_checked_over_0_1(refused):
    """An expression of S is checked for S in [0, 1]: E = 1e7 (1 - 2 S) is not positive
    from S = 0.5 on, although positive at the case's initial saturation (0.65 → ...)."""
    refused("validate", CASES / "swelling.yaml", "--set",
            "mechanics.material.youngs_modulus=1e7 * (1 - 2 * S)",
            words=("mechanics.material.youngs_modulus:", "gives 0 Pa", "S = 0.5,"))


def test_field_leaving_its_range_fails_the_run(cli, tmp_path):
    """A Young's modulus that reaches 0 at t = 43200 s: the run fails there, exit 1,
    naming the key, the time and the place; the output times before it are kept."""
    code, out, err = cli("run", CASES / "swelling_column.yaml", "-o", tmp_path / "r.nc",
                         "--progress", "none",
                         "--set", "mechanics.material.youngs_modulus=18e6 * (1 - t / 43200)")
    assert code == 1, err
    assert "Traceback" not in err
    assert "mechanics.material.youngs_modulus:" in err and "t = 43200 s" in err
    assert "(x, y, z) =" in err and "gives 0 Pa" in err
    ds = open_results(tmp_path / "r.nc")
    assert ds["time"].values.tolist() == [0.0, 21600.0]
    assert ds.attrs["status"].startswith("failed")


# ------------------------------------------------------------------ sizes
@pytest.mark.parametrize("case,key,value", [
    ("minimal", "grid.cells", "100000000"),
    ("desiccation_8mm.yaml", "grid.l_m", "1e-5"),
    ("desiccation_8mm.yaml", "grid.l_m", "1e-9")])
def test_grids_too_large_are_refused_before_building(write_case, refused, case, key, value):
    path = write_case() if case == "minimal" else CASES / case
    t0 = time.perf_counter()
    refused("validate", path, "--set", f"{key}={value}", words=(key, "GiB", "nodes"))
    assert time.perf_counter() - t0 < 10


@pytest.mark.parametrize("case,value", [("fractured_block.yaml", "[0.1, 1e300, 0.1]"),
                                        ("uniaxial_tension_2d.yaml", "[0.1, 1e300]")])
def test_sample_gmsh_cannot_build(refused, case, value):
    refused("validate", CASES / case, "--set", f"grid.sample.size={value}",
            words=("grid.sample", "grid.sample.size", "gmsh cannot build"))


# ---------------------------------------------------------- files, paths
def test_output_locations_are_checked_before_set_up(write_case, refused, tmp_path):
    path = write_case()
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "notes.txt").write_text("keep me")
    refused("run", path, "-o", tmp_path, words=("-o:", "is a directory"))
    refused("run", path, "-o", tmp_path / "a_file" / "out.nc", words=("-o:", "is a file"))
    refused("run", path, "-o", "", words=("-o:",))
    refused("run", path, "-o", path, words=("-o:", "input of this case"))
    refused("run", path, "-o", tmp_path / "notes.txt", words=("-o:", "not a NetCDF"))
    refused("run", path, "-o", "/dev/full", words=("-o:", "not a regular file"))


def test_other_outputs_are_checked_too(write_case, cli, refused, tmp_path):
    """``grid``, ``plot`` and ``export`` check their outputs as ``run`` does, and replace
    only a file of the kind they write (a plot never overwrites a results file)."""
    path = write_case()
    good = tmp_path / "good.nc"
    assert cli("run", path, "-o", good, "--progress", "none")[0] == 0
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "notes.png").write_text("not a figure")
    refused("grid", path, "-o", tmp_path / "a_file" / "g.nc", words=("-o:", "is a file"))
    refused("grid", path, "-o", path.with_suffix(".nc").with_name("notes.png"),
            words=("-o:",))
    refused("plot", good, "-o", good, words=("-o:", "PNG"))
    refused("plot", good, "-o", tmp_path, words=("-o:",))
    refused("plot", good, "-o", tmp_path / "notes.png", words=("-o:", "not a PNG file"))
    refused("export", good, "-o", tmp_path / "a_file" / "x.xdmf", words=("-o:", "is a file"))
    for _ in range(2):           # a file of its own kind is replaced
        assert cli("plot", good, "-o", tmp_path / "p.png")[0] == 0
        assert cli("export", good, "-o", tmp_path / "e.xdmf")[0] == 0


@pytest.fixture
def small_mount(tmp_path):
    """A 256 kB tmpfs (root may mount one: the CI machine is root); where mounting is
    not allowed the test is skipped, and the probe-write test above still covers the
    refusal."""
    where = tmp_path / "mnt"
    where.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(where)],
                          capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    yield where
    subprocess.run(["umount", "-l", str(where)], check=False)


def test_full_and_read_only_devices_refused(write_case, cli, small_mount):
    path = write_case()
    (small_mount / "filler").write_bytes(b"\0" * (256 * 1024 - 4096))
    code, _, err = cli("run", path, "-o", small_mount / "out.nc")
    assert code == 2 and "-o:" in err and "device is full" in err, err
    assert sorted(p.name for p in small_mount.iterdir()) == ["filler"]
    (small_mount / "filler").unlink()
    subprocess.run(["mount", "-o", "remount,ro", str(small_mount)], check=True)
    code, _, err = cli("run", path, "-o", small_mount / "out.nc")
    assert code == 2 and "read-only" in err, err


@pytest.mark.parametrize("err,words", [("ENOSPC", "device is full"),
                                       ("EROFS", "read-only"), ("EDQUOT", "quota")])
def test_a_device_that_refuses_the_probe_write(write_case, refused, monkeypatch, err, words):
    """The same check without a mount (which needs root): the probe write fails with
    each errno, and the run is refused before set-up, naming -o."""
    import errno

    real = os.write

    def failing(fd, data):
        if os.fstat(fd).st_size == 0 and len(data) == 1 << 16:   # the probe's write
            raise OSError(getattr(errno, err), os.strerror(getattr(errno, err)))
        return real(fd, data)
    path = write_case()
    monkeypatch.setattr(os, "write", failing)
    refused("run", path, "-o", path.parent / "out.nc", words=("-o:", words))


def test_non_utf8_case_file(refused, tmp_path):
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(MINIMAL_CASE.replace("model: prescribed", "model: prescribed # é")
                    .encode("latin-1"))
    refused("validate", bad, words=("not UTF-8",))


def test_duplicate_keys_are_refused(refused, tmp_path):
    dup = tmp_path / "dup.yaml"
    dup.write_text(MINIMAL_CASE + "time: {end: 10, step: 5}\n")
    refused("validate", dup, words=("'time' is given twice",))


@pytest.fixture
def damaged(tmp_path, write_case, cli):
    """A good results file and four bad ones: empty, truncated, random, foreign."""
    good = tmp_path / "good.nc"
    code, _, err = cli("run", write_case(), "-o", good, "--progress", "none")
    assert code == 0, err
    data = good.read_bytes()
    files = {"empty": b"", "truncated": data[: len(data) // 3],
             "random": np.random.default_rng(1).bytes(5000)}
    for name, content in files.items():
        (tmp_path / f"{name}.nc").write_bytes(content)
    import xarray as xr
    xr.Dataset({"a": ("q", np.arange(3.0))}).to_netcdf(tmp_path / "foreign.nc",
                                                       engine="h5netcdf")
    return tmp_path


@pytest.mark.parametrize("name,words", [("empty", "is empty"), ("truncated", "truncated"),
                                        ("random", "not a NetCDF-4/HDF5"),
                                        ("foreign", "not a results, grid or study")])
@pytest.mark.parametrize("command", ["info", "plot", "export"])
def test_bad_results_files(damaged, refused, name, words, command):
    f = damaged / f"{name}.nc"
    extra = ["-o", damaged / "x.xdmf"] if command == "export" else ["-o", damaged / "x.png"] \
        if command == "plot" else []
    refused(command, f, *extra, words=(f"{f}:", words))


@pytest.mark.parametrize("time", ["nan", "inf", "-1", "1e30"])
def test_a_tough_export_at_a_time_outside_the_results_is_refused(damaged, refused, time):
    """``export --format tough --time T``: T outside the results' output times (the
    good file's are 0 … 86400 s) or not finite is refused with exit 2, nothing written,
    instead of an INCON of the nearest end."""
    refused("export", damaged / "good.nc", "--format", "tough", "-o", damaged / "MESH",
            "--time", time, words=("--time:", "not within the output times", "0 … 86400 s"))


def test_a_tough_export_into_a_new_folder(damaged, cli):
    """The TOUGH MESH goes into a folder that does not exist yet, as XDMF does."""
    import toughio

    out = damaged / "new" / "MESH"
    code, text, err = cli("export", damaged / "good.nc", "--format", "tough", "-o", out)
    assert code == 0, err
    assert len(toughio.read_input(out, file_format="tough")["elements"]) \
        == open_results(damaged / "good.nc").sizes["node"]


@pytest.mark.parametrize("command", ["info", "plot", "export"])
def test_a_results_file_another_process_is_writing(damaged, refused, command):
    """A results file that another process holds open for writing (HDF5's lock, as a
    run holds its output): exit 2 with the reason and the way to read it meanwhile, as
    ``desiccation_figures.py`` and a second ``coupler run`` on it."""
    held = damaged / "held.nc"
    writer = subprocess.Popen(
        [sys.executable, "-c", "import sys, h5py; f = h5py.File(sys.argv[1], 'w'); "
                               "print('open', flush=True); sys.stdin.read()", held],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        env={k: v for k, v in os.environ.items() if k != "HDF5_USE_FILE_LOCKING"})
    try:
        assert writer.stdout.readline().strip() == "open"
        extra = ["-o", damaged / "x.xdmf"] if command == "export" else \
            ["-o", damaged / "x.png"] if command == "plot" else []
        refused(command, held, *extra,
                words=(f"{held} is open for writing", "HDF5_USE_FILE_LOCKING=FALSE"))
    finally:
        writer.communicate(timeout=60)


@pytest.mark.parametrize("content", ["empty", "truncated", "foreign", "pickle"])
def test_bad_restart_files(write_case, cli, refused, tmp_path, content):
    """``--resume`` from an empty, truncated, foreign or old (pickled) restart file:
    exit 2 naming --resume; the restart file is data read without pickle."""
    path = write_case()
    out = tmp_path / "r.nc"
    code, _, err = cli("run", path, "-o", out, "--max-steps", "1", "--progress", "none")
    assert code == 0, err
    rfile = tmp_path / "r.nc.restart"
    data = rfile.read_bytes()
    bad = {"empty": b"", "truncated": data[: len(data) // 2],
           "foreign": (tmp_path / "r.nc").read_bytes(),
           "pickle": b"\x80\x04\x95\x10\x00\x00\x00\x00\x00\x00\x00}\x94\x8c\x01a\x94K\x01s."}
    rfile.write_bytes(bad[content])
    refused("run", path, "-o", out, "--resume", words=("--resume:", "r.nc.restart"))


def test_resume_killed_while_copying_loses_nothing(write_case, cli, tmp_path, monkeypatch):
    """A resume killed in its first moments (while it copies the output times into its
    new file) leaves the results file as it was, every output time in it."""
    path = write_case()
    out = tmp_path / "r.nc"
    assert cli("run", path, "-o", out, "--max-steps", "2", "--progress", "none")[0] == 0
    before = open_results(out)

    def killed(self, source, n):
        raise KeyboardInterrupt
    monkeypatch.setattr(ResultsWriter, "copy_times", killed)
    code, _, err = cli("run", path, "-o", out, "--resume", "--progress", "none")
    assert code == 130, err
    after = open_results(out)
    assert after.sizes["time"] == before.sizes["time"] == 3
    np.testing.assert_array_equal(after["saturation"].values, before["saturation"].values)
    monkeypatch.undo()
    code, _, err = cli("run", path, "-o", out, "--resume", "--progress", "none")
    assert code == 0, err
    assert open_results(out).sizes["time"] == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.yaml", "r.nc"]


def test_max_steps_then_resume_equals_one_run(write_case, cli, tmp_path):
    path = write_case()
    assert cli("run", path, "-o", tmp_path / "a.nc", "--progress", "none")[0] == 0
    code, out, _ = cli("run", path, "-o", tmp_path / "b.nc", "--max-steps", "1",
                       "--progress", "none")
    assert code == 0 and "stopped" in out and "--resume" in out
    assert open_results(tmp_path / "b.nc").attrs["status"] == "stopped"
    assert cli("run", path, "-o", tmp_path / "b.nc", "--resume", "--progress", "none")[0] == 0
    a, b = open_results(tmp_path / "a.nc"), open_results(tmp_path / "b.nc")
    np.testing.assert_array_equal(a["saturation"].values, b["saturation"].values)
    np.testing.assert_array_equal(a["time"].values, b["time"].values)


# ------------------------------------------------------ signals, writers
def _cli_process(*argv, cwd):
    return subprocess.Popen([sys.executable, "-m", "coupler.cli", *map(str, argv)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=cwd, env={**os.environ, "PYTHONPATH": str(ROOT)})


_INTERRUPTED_COMMANDS = {
    # the interruption passes through code built by ``exec`` (a dataclass's __init__
    # written at an import): CPython 3.11 marks the process to die by SIGINT at exit
    "through exec": "    exec('raise KeyboardInterrupt')\n",
    # the interruption raised inside an extension module's initialisation comes out as
    # that import's failure
    "as an import error": ("    try:\n"
                           "        cli._terminate(signal.SIGTERM, None)\n"
                           "    except KeyboardInterrupt:\n"
                           "        raise ImportError('x._ext failed to import')\n"),
}


@pytest.mark.parametrize("body", _INTERRUPTED_COMMANDS.values(),
                         ids=_INTERRUPTED_COMMANDS.keys())
def test_interruption_in_awkward_places_exits_130(tmp_path, body):
    """A signal during the set-up whose KeyboardInterrupt does not come out plainly:
    the command exits 130 with its one message, run as ``python -m`` (runpy's is the
    path on which CPython's mark kills the process)."""
    (tmp_path / "interrupted_cli.py").write_text(
        "import signal, sys\n"
        "import coupler.cli as cli\n"
        f"def interrupted(args):\n{body}"
        "cli._COMMANDS['validate'] = interrupted\n"
        "sys.exit(cli.main(['validate', 'case.yaml']))\n")
    proc = subprocess.run([sys.executable, "-m", "interrupted_cli"], capture_output=True,
                          text=True, cwd=tmp_path, timeout=60,
                          env={**os.environ, "PYTHONPATH": f"{ROOT}:{tmp_path}"})
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr == "interrupted before the run started: nothing was written\n"


def test_an_interruption_raised_inside_a_c_callback_is_not_printed():
    """A signal during the set-up raises KeyboardInterrupt wherever Python runs; inside
    a C callback (numba's compilation cache) the interpreter reports it as "ignored",
    traceback and all (once seen in the SIGTERM test below, under load). During the
    command that report is silent while the signal is recorded (the command raises it
    again as it goes on); any other report is printed as before."""
    import ctypes

    from coupler import cli

    seen = []
    callback = ctypes.CFUNCTYPE(None)(lambda: (_ for _ in ()).throw(KeyboardInterrupt))
    boom = ctypes.CFUNCTYPE(None)(lambda: 1 / 0)
    previous = sys.unraisablehook
    sys.unraisablehook = cli._quiet_interrupts(lambda u: seen.append(type(u.exc_value)))
    try:
        cli._SIGNALLED.append(signal.SIGTERM)
        callback()
        boom()
        cli._SIGNALLED.clear()
        callback()
    finally:
        sys.unraisablehook = previous
        cli._SIGNALLED.clear()
    assert seen == [ZeroDivisionError, KeyboardInterrupt]


@pytest.mark.parametrize("delay", [0.0, 0.4, 0.8])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.slow
def test_signal_during_set_up(tmp_path, sig, delay):
    """Ctrl-C or SIGTERM while the grid is built (the 8 mm disk's set-up at l_m = 4 mm
    takes some 3 s; gmsh's import sets SIGINT to its default action, which killed the
    process): exit 130, one message, nothing written."""
    proc = _cli_process("run", CASES / "desiccation_8mm.yaml", "-o", tmp_path / "d.nc",
                        "--progress", "plain", "--set", "grid.l_m=0.004", cwd=tmp_path)
    for line in proc.stderr:                # the set-up has begun
        if line.startswith("setting up"):
            break
    time.sleep(delay)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted before the run started" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_two_writers(tmp_path):
    """A run writing, a second started on the same results file: the second exits 2 and
    says why, touching nothing; the first completes with every output time."""
    from tests.test_results import SLOW_CASE, _check_prefix

    case = tmp_path / "slow.yaml"
    case.write_text(SLOW_CASE)
    out = tmp_path / "slow.nc"
    first = _cli_process("run", case, "-o", out, "--progress", "plain",
                         "--set", "time.end=2000", cwd=tmp_path)
    for line in first.stderr:      # three output times after t = 0 written
        if "output 3 written" in line:
            break
    two = _cli_process("run", case, "-o", out, "--set", "time.end=40", cwd=tmp_path)
    _, err2 = two.communicate(timeout=60)
    assert first.poll() is None, "the first run ended before the second was refused"
    assert two.returncode == 2, err2
    assert "Traceback" not in err2 and f"{out}" in err2 and "another" in err2
    first.communicate(timeout=120)
    assert first.returncode == 0
    ds = _check_prefix(out, 100)
    assert ds.attrs["status"] == "completed" and ds.sizes["time"] == 101
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.nc", "slow.yaml"]


def test_lock_refuses_a_second_run_in_process(tmp_path):
    """The API takes the same lock: run() on a results file a run holds raises."""
    from coupler import CaseError
    from coupler.outputs import OutputLock

    case = load_text(MINIMAL_CASE)
    with OutputLock(tmp_path / "o.nc"):
        with pytest.raises(CaseError, match="being written by another run"):
            run(case, tmp_path / "o.nc", setup=prepare(case))
    assert run(case, tmp_path / "o.nc").status == "completed"
