"""``coupler study``: accuracy–cost studies.

Checked against numbers known in advance: a prescribed saturation ramp
S = 0.65 + 0.35 t / 86400 read at its end time (exact values, exact relative errors),
and the Richards infiltration error recomputed here from the run's results against
the exact Gardner-soil solution.
"""
from __future__ import annotations

import textwrap

import numpy as np
import pytest
import xarray as xr

from coupler.results import open_results
from flow.analytic import gardner_infiltration
from tests.conftest import CASES, MINIMAL_CASE

STUDY = """
study: {{name: ramp, description: saturation ramp}}
case: case.yaml
metric: {{kind: final_value, variable: saturation, probe: P1}}
reference: {reference}
series:
  end time:
    vary: time.end
    label: "t {{}} s"
    values: [43200, 86400]
  quarter:
    runs:
      q: [time.end=21600, time.step=21600]
"""


def _study(tmp_path, reference="{kind: value, value: 1.0, text: S at the end}", text=None):
    (tmp_path / "case.yaml").write_text(textwrap.dedent(MINIMAL_CASE))
    p = tmp_path / "study.yaml"
    p.write_text(textwrap.dedent(text or STUDY.format(reference=reference)))
    return p


def _load(tmp_path, name="ramp"):
    with xr.open_dataset(tmp_path / name / f"{name}.nc", engine="h5netcdf") as ds:
        return ds.load()


@pytest.mark.parametrize("reference, expect", [
    ("{kind: value, value: 1.0, text: S at the end}", [0.175, 0.0, 0.2625]),
    ("{kind: finest, run: end time/t 86400 s, text: the full ramp}", [0.175, 0.0, 0.2625]),
])
def test_study_values_errors_and_chart(tmp_path, cli, reference, expect):
    code, out, err = cli("study", _study(tmp_path, reference))
    assert code == 0, err
    ds = _load(tmp_path)
    # S(t) = 0.65 + 0.35 t / 86400 at t = 43200, 86400, 21600 s
    np.testing.assert_allclose(ds["value"], [0.825, 1.0, 0.7375], rtol=1e-12)
    np.testing.assert_allclose(ds["error"], expect, rtol=1e-12, atol=1e-15)
    assert list(ds["label"].values) == ["t 43200 s", "t 86400 s", "q"]
    assert np.all(ds["wall_time"] > 0) and set(ds["status"].values) == {"completed"}
    assert ds.attrs["machine"] and ds.attrs["reference"]
    assert (tmp_path / "ramp" / "ramp.png").stat().st_size > 10_000
    assert len(list((tmp_path / "ramp" / "runs").glob("*.nc"))) == 3
    # coupler info lists the runs; coupler plot draws the chart again
    code, out, err = cli("info", tmp_path / "ramp" / "ramp.nc")
    assert code == 0 and "study: ramp" in out and "t 43200 s" in out and "0.175" in out
    code, out, err = cli("plot", tmp_path / "ramp" / "ramp.nc", "-o", tmp_path / "again.png")
    assert code == 0 and (tmp_path / "again.png").stat().st_size > 10_000
    # --resume runs nothing again and gives the same dataset
    code, out, err = cli("study", tmp_path / "study.yaml", "--resume")
    assert code == 0 and err.count("kept from") == 3
    np.testing.assert_array_equal(_load(tmp_path)["wall_time"], ds["wall_time"])


def test_finest_by_default_is_the_longest_run(tmp_path):
    from coupler.study import _errors, load_study

    study = load_study(_study(tmp_path, "{kind: finest, text: longest}"))
    rows = [{"series": "a", "label": str(k), "value": v, "wall_time": w}
            for k, (v, w) in enumerate([(2.0, 1.0), (4.0, 3.0), (3.0, 2.0)])]
    err, i = _errors(study, rows)
    assert i == 1
    np.testing.assert_allclose(err, [0.5, 0.0, 0.25])


def test_richards_study_matches_the_exact_solution(tmp_path, cli):
    """The gardner_rms metric equals the RMS error recomputed from the results."""
    text = f"""
    study: {{name: rich, description: richards}}
    case: {CASES / 'infiltration_column.yaml'}
    set: [time.step=3600, time.output_interval=3600, time.end=3600]
    metric: {{kind: gardner_rms}}
    reference: {{kind: exact, text: Ogata and Banks}}
    series:
      cells:
        set: [flow.time_stepping.maximum=60]
        vary: grid.cells
        values: [25, 50]
    """
    code, out, err = cli("study", _study(tmp_path, text=text))
    assert code == 0, err
    ds = _load(tmp_path, "rich")
    for k, n in enumerate((25, 50)):
        res = open_results(tmp_path / "rich" / "runs" / f"cells__cells={n}.nc")
        z = res["x"].values[:, 2]
        S = res["saturation"].isel(time=-1).values
        rms = np.sqrt(np.mean((S - gardner_infiltration(2.0 - z, 3600.0)) ** 2))
        assert float(ds["value"][k]) == pytest.approx(rms, rel=1e-12)
    assert ds["error"].values[1] < ds["error"].values[0] < 0.05


@pytest.mark.parametrize("change, where", [
    (("{kind: final_value, variable: saturation, probe: P1}", "{kind: exact_value}"),
     "metric.kind"),
    (("{kind: value, value: 1.0, text: S at the end}", "{kind: value, text: x}"),
     "reference.value"),
    (("    values: [43200, 86400]\n", ""), "series.end time.vary"),
    (("[time.end=21600, time.step=21600]", "[time.end=-1]"), "series.quarter.q: time.end"),
    (("variable: saturation,", ""), "metric.variable"),
])
def test_bad_study_is_reported_with_its_key(tmp_path, cli, change, where):
    text = STUDY.format(reference="{kind: value, value: 1.0, text: S at the end}")
    assert change[0] in text
    code, out, err = cli("study", _study(tmp_path, text=text.replace(*change)), "--check")
    assert code == 2 and where in err, err


def test_missing_probe_fails_clearly(tmp_path, cli):
    text = STUDY.format(reference="{kind: value, value: 1.0, text: x}").replace("P1", "P9")
    code, out, err = cli("study", _study(tmp_path, text=text))
    assert code == 2 and "metric.probe: no node probe 'P9'" in err, err


@pytest.mark.parametrize("path", sorted((CASES / "studies").glob("*.yaml")),
                         ids=lambda p: p.stem)
def test_study_files_validate(path, cli):
    code, out, err = cli("study", path, "--check")
    assert code == 0, err
    assert "ok (" in out
