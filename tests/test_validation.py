"""Bad input: one clear message naming the dotted path, exit code 2, no traceback."""
import pytest

from tests.conftest import MINIMAL_CASE

# (overrides, dotted path expected in the message, words expected in the message)
OVERRIDE_CASES = [
    pytest.param(["flow.material.porosty=0.3"], "flow.material.porosty",
                 "did you mean 'porosity'", id="unknown-key-suggestion"),
    pytest.param(["flwo.model=prescribed"], "flwo", "did you mean 'flow'", id="unknown-section"),
    pytest.param(["time.end=ten days"], "time.end", "expected a number", id="wrong-type"),
    pytest.param(["time=5"], "time", "expected a mapping", id="section-not-mapping"),
    pytest.param(["flow.material.porosity=1.5"], "flow.material.porosity",
                 "outside (0, 1)", id="porosity-range"),
    pytest.param(["flow.material.permeability=-1e-20"], "flow.material.permeability",
                 "outside ≥ 0", id="negative-permeability"),
    pytest.param(["flow.fields.saturation=1.5"], "flow.fields.saturation",
                 "outside [0, 1]", id="saturation-range"),
    pytest.param(["flow.fields.saturation=1.2 - 20 * z"], "flow.fields.saturation",
                 "outside [0, 1] at t = 0", id="saturation-expression-range"),
    pytest.param(["flow.fields.gas_pressure=__import__('os')"], "flow.fields.gas_pressure",
                 "not allowed", id="forbidden-expression"),
    pytest.param(["flow.fields.gas_pressure=1e5 * (1 +"], "flow.fields.gas_pressure",
                 "cannot parse", id="expression-syntax"),
    pytest.param(["flow.model=prescribd"], "flow.model", "did you mean 'prescribed'",
                 id="unknown-model"),
    pytest.param(["mechanics.model=flac"], "mechanics.model", "available: none, rbsn, continuum",
                 id="model-not-available"),
    pytest.param(["grid.cells=2.5"], "grid.cells", "expected an integer", id="not-integer"),
    pytest.param(["grid.cells=1"], "grid.cells", "outside ≥ 2", id="too-few-cells"),
    pytest.param(["probes.P1=[0.01, 0.01]"], "probes.P1", "has 2 coordinates",
                 id="probe-dimension"),
    pytest.param(["probes.P1=[0.01, 0.01, 0.5]"], "probes.P1", "outside the grid",
                 id="probe-outside"),
    pytest.param(["time.step=1e6"], "time.step", "longer than time.end", id="step-too-long"),
    pytest.param(["time.output_times=[7200, 3600]"], "time.output_times",
                 "strictly increasing", id="output-times-order"),
    pytest.param(["time.end"], "--set", "expected dotted.key=value", id="bad-set-syntax"),
    pytest.param(["time.end.value=3"], "time.end", "is not a section", id="set-into-value"),
]


@pytest.mark.parametrize("overrides, path, words", OVERRIDE_CASES)
def test_bad_override(write_case, cli, overrides, path, words):
    case = write_case(MINIMAL_CASE)
    args = ["validate", case]
    for o in overrides:
        args += ["--set", o]
    code, out, err = cli(*args)
    assert code == 2, err
    assert f"{path}: " in err or f"{path}[" in err, err
    assert words in err
    assert "Traceback" not in err
    # the same input refused by `run`, before anything is written
    code, _, err = cli("run", case, "-o", case.with_suffix(".nc"), *args[2:])
    assert code == 2 and path in err
    assert not case.with_suffix(".nc").exists()


@pytest.mark.parametrize("text, path, words", [
    pytest.param("grid: {type: column, length: 0.02, cells: 4}\nflow: {model: prescribed}\n",
                 "time", "missing required section", id="missing-section"),
    pytest.param("grid: {type: column, length: 0.02, cells: 4}\ntime: {step: 1}\n"
                 "flow: {model: prescribed}\n", "time.end", "missing required key",
                 id="missing-key"),
    pytest.param("grid: {type: column, cells: 4}\ntime: {end: 2, step: 1}\n"
                 "flow: {model: prescribed}\n", "grid.length", "missing required key",
                 id="missing-grid-key"),
    pytest.param("grid: {type: column, length: 0.02, cells: 4}\ntime: {end: 2, step: 1}\n"
                 "flow: {fields: {}}\n", "flow.model", "missing required key",
                 id="missing-model"),
    pytest.param("grid: {type: regular, size: [1, 1], cells: [2, 2, 2]}\n"
                 "time: {end: 2, step: 1}\nflow: {model: prescribed}\n", "grid.cells",
                 "has 3 entries but grid.size has 2", id="inconsistent-lengths"),
    pytest.param("grid: {type: file, path: nowhere.nc}\ntime: {end: 2, step: 1}\n"
                 "flow: {model: prescribed}\n", "grid.path", "file not found",
                 id="missing-file"),
    pytest.param("grid: [1, 2\n", "", "YAML syntax error at line", id="yaml-syntax"),
    pytest.param("- just\n- a list\n", "", "must be a mapping of sections", id="not-a-mapping"),
])
def test_bad_file(write_case, cli, text, path, words):
    case = write_case(text)
    code, out, err = cli("validate", case)
    assert code == 2, err
    assert path in err and words in err, err
    assert "Traceback" not in err


def test_missing_case_file(cli, tmp_path):
    code, _, err = cli("run", tmp_path / "absent.yaml")
    assert code == 2
    assert "case file not found" in err


def test_valid_case_passes(write_case, cli):
    code, out, err = cli("validate", write_case())
    assert code == 0, err
    assert "ok (10 nodes, 9 elements; flow: prescribed; 4 output times" in out


def test_numeric_strings_accepted(write_case, cli):
    """YAML 1.1 reads 2e-21 (no dot) as a string; a number is meant."""
    case = write_case(MINIMAL_CASE.replace("2.0e-21", "2e-21"))
    code, out, err = cli("validate", case)
    assert code == 0, err


def test_override_applies(write_case):
    from coupler.case import load_case

    case = load_case(write_case(), ["flow.material.porosity=0.4", "probes.P2=[0.01,0.01,0.001]"])
    assert case.config["flow"]["material"]["porosity"] == 0.4
    assert case.config["probes"]["P2"] == [0.01, 0.01, 0.001]
    assert case.overrides == ("flow.material.porosity=0.4", "probes.P2=[0.01,0.01,0.001]")
