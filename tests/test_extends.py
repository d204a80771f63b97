"""Case inheritance: ``extends: base.yaml`` with the file's keys on top."""
import yaml

from coupler import load_case
from tests.conftest import MINIMAL_CASE


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_case_extends_its_base_key_by_key(tmp_path, cli):
    """Sections merge; numbers and lists replace; the name is the file's own;
    ``validate --resolved`` prints the case as it runs, as YAML."""
    _write(tmp_path, "base.yaml", MINIMAL_CASE + "case: {name: base, description: the base}\n")
    child = _write(tmp_path, "child.yaml", "extends: base.yaml\n"
                   "time: {end: 43200}\nflow: {fields: {saturation: 0.5}}\n")
    base, case = load_case(tmp_path / "base.yaml"), load_case(child)
    assert case.name == "child" and case.config["case"]["description"] == "the base"
    assert case.config["time"]["end"] == 43200.0
    assert case.config["time"]["step"] == base.config["time"]["step"]        # inherited
    assert case.config["flow"]["fields"]["saturation"] == 0.5
    assert case.config["flow"]["fields"]["gas_pressure"] == \
        base.config["flow"]["fields"]["gas_pressure"]
    code, out, _ = cli("validate", child, "--resolved")
    assert code == 0
    assert yaml.safe_load(out) == yaml.safe_load(case.resolved_text)


def test_a_section_of_another_model_replaces_the_base(tmp_path):
    """Another ``model`` (or ``type``, ``shape``): the base's keys for its own model
    are not carried over (they would be unknown keys of the new one)."""
    _write(tmp_path, "base.yaml", MINIMAL_CASE)
    child = _write(tmp_path, "child.yaml", "extends: base.yaml\n"
                   "grid: {type: regular, size: [0.02, 0.02, 0.02], cells: [2, 2, 4]}\n")
    assert load_case(child).config["grid"]["type"] == "regular"


def test_extends_refuses_cycles_missing_and_bad_bases(tmp_path, cli):
    """Each is bad input: exit 2, a message naming ``extends``, nothing run."""
    _write(tmp_path, "a.yaml", "extends: b.yaml\n")
    _write(tmp_path, "b.yaml", "extends: a.yaml\n")
    _write(tmp_path, "list.yaml", "- 1\n- 2\n")
    cases = {"a.yaml": "cycle: a.yaml → b.yaml → a.yaml",
             "missing.yaml": "base case file not found",
             "self.yaml": "cycle: self.yaml → self.yaml",
             "of_list.yaml": "list.yaml: a case file must be a mapping",
             "number.yaml": "must be the path of a case file"}
    _write(tmp_path, "missing.yaml", "extends: nowhere.yaml\n")
    _write(tmp_path, "self.yaml", "extends: self.yaml\n")
    _write(tmp_path, "of_list.yaml", "extends: list.yaml\n")
    _write(tmp_path, "number.yaml", "extends: 3\n")
    for name, words in cases.items():
        code, _, err = cli("validate", tmp_path / name)
        assert code == 2, (name, err)
        assert "extends" in err and words in err, (name, err)
        assert "Traceback" not in err
