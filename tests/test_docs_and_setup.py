"""Docs match the code; the set-up is idempotent; pytest is configured strictly."""
import subprocess
import tomllib

from coupler.case import schema_markdown
from tests.conftest import ROOT


def test_cases_reference_is_current():
    """docs/cases.md is generated from the schema: regenerate with `make docs`."""
    assert (ROOT / "docs" / "cases.md").read_text() == schema_markdown()


def test_every_schema_key_documented():
    text = (ROOT / "docs" / "cases.md").read_text()
    for key in ("`time.end`", "`flow.material.porosity`", "`grid.cross_section`",
                "`probes`", "`output.variables`", "`flow.fields.saturation`"):
        assert key in text


def test_setup_second_run_installs_nothing():
    r = subprocess.run(["bash", str(ROOT / "scripts" / "setup.sh")], capture_output=True,
                       text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "setup:" not in r.stdout + r.stderr, r.stdout + r.stderr


def test_pytest_strict():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "--strict-markers" in cfg["addopts"]
    assert any(f.startswith("error:::(coupler|flow|lattice|geometry)") for f in cfg["filterwarnings"])


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in readme and "make run" in readme
    assert "make test" in ci
