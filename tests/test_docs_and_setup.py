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


def _build_site(tmp_path):
    r = subprocess.run(["/usr/bin/python3", "-m", "mkdocs", "build", "--strict", "-q",
                        "-d", str(tmp_path / "site")], capture_output=True, text=True,
                       cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return tmp_path / "site"


def test_documentation_site_builds_strictly_with_every_link_and_anchor(tmp_path):
    """``mkdocs build --strict`` (a page or figure link that goes nowhere fails it);
    every ``page.md#anchor`` link lands on a heading of that page; every figure in
    docs/ is shown on some page; the benchmark tables are the JSON files' numbers."""
    import json
    import re

    site = _build_site(tmp_path)
    ids = {}
    for html in site.rglob("index.html"):
        page = html.parent.relative_to(site).as_posix() or "index"
        ids[page] = set(re.findall(r'id="([^"]+)"', html.read_text()))
    shown = set()
    for md in (ROOT / "docs").glob("*.md"):
        text = md.read_text()
        shown |= set(re.findall(r"\]\(([\w.-]+\.png)\)", text))
        for page, anchor in re.findall(r"\]\(([\w-]+)\.md#([\w-]+)\)", text):
            assert anchor in ids[page], f"{md.name}: no heading #{anchor} on {page}.md"
    figures = {p.name for p in (ROOT / "docs").glob("*.png")}
    assert figures <= shown, f"figures on no page: {sorted(figures - shown)}"
    bench = json.loads((ROOT / "benchmarks" / "results" / "fracture.json").read_text())
    verification = (site / "verification" / "index.html").read_text()
    assert f"{bench['ratio_events_per_s']:.1f}×" in verification
    for run in bench["runs"]:
        assert f"<td>{run['events_per_s']:.3f}</td>" in verification


def test_readme_is_the_front_door():
    """At most 200 lines; its links lead to files of the repository; every figure and
    page it links is in the site's navigation."""
    import re

    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    nav = (ROOT / "mkdocs.yml").read_text()
    for link in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
        assert (ROOT / link).exists(), link
        if link.startswith("docs/") and link.endswith(".md"):
            assert link[len("docs/"):] in nav, link
