"""Shared helpers: write case files, call the CLI in-process."""
from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from coupler.cli import main

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"

MINIMAL_CASE = """
grid: {type: column, length: 0.02, cells: 10, cross_section: 4.0e-4}
time: {end: 86400, step: 21600}
flow:
  model: prescribed
  fields:
    saturation: "0.65 + 0.35 * t / 86400"
    gas_pressure: 1.0e5
  material: {porosity: 0.389, permeability: 2.0e-21}
probes:
  P1: [0.01, 0.01, 0.015]
"""


@pytest.fixture
def write_case(tmp_path):
    """Write YAML text (dedented) to a case file and return its path."""
    def _write(text: str = MINIMAL_CASE, name: str = "case.yaml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text))
        return path
    return _write


@pytest.fixture
def cli(capsys):
    """Run ``coupler`` in-process: returns (exit code, stdout, stderr)."""
    def _run(*argv):
        code = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return code, out, err
    return _run


def run_to_end(case, output, **options):
    """:func:`coupler.run` that asserts the run completed (a stop fails the test, and a
    failure raises); returns the outcome."""
    from coupler import run

    outcome = run(case, output, **options)
    assert outcome.status == "completed", outcome.message
    return outcome


class StopAfterSteps:
    """A progress display that asks the run to stop (as Ctrl-C) after ``n`` coupling
    steps; ``stop`` is the token to pass to :func:`coupler.run`."""

    def __init__(self, n: int):
        from coupler import runloop

        self.n, self.stop = n, runloop.StopToken()

    def start(self, end):
        pass

    def note(self, t, text):
        pass

    def step(self, *args):
        self.n -= 1
        if self.n == 0:
            self.stop.request()

    def finish(self, outcome):
        pass
