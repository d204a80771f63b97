"""Components are found by name and swapped in a case file without other changes."""
import numpy as np
import pytest

from coupler import load_text, registry, run
from coupler.interface import Component, StepReport, Variable
from coupler.results import open_results
from coupler.schema import Key

BASE = """
grid: {type: column, length: 0.01, cells: 5, cross_section: 1.0e-4}
time: {end: 4.0, step: 1.0}
flow:
  model: %s
  %s
mechanics: {model: %s}
"""


class LinearSaturationFlow(Component):
    """A hand-written flow component: S = s0 + rate * t everywhere."""

    kind, model = "flow", "linear"
    schema = {"s0": Key("number", "initial saturation", default=0.5),
              "rate": Key("number", "rate [1/s]", default=0.1)}
    variables = (Variable("saturation", "1", "liquid saturation"),
                 Variable("porosity", "1", "porosity"))
    input_var_names = ("porosity",)
    output_var_names = ("saturation", "porosity")

    def initialize(self, config, grid):
        self.grid, self.time = grid, 0.0
        self.s0, self.rate = config["s0"], config["rate"]
        self.phi = np.full(grid.n_nodes, 0.3)

    def update(self, dt):
        self.time += dt
        return StepReport(newton_iterations=1, substeps=1, last_dt=dt)

    def get_value(self, name):
        if name == "porosity":
            return self.phi.copy()
        return np.full(self.grid.n_nodes, self.s0 + self.rate * self.time)

    def set_value(self, name, value):
        self.phi = self._check_input(name, value)

    def checkpoint(self):
        return {"time": self.time, "phi": self.phi.copy()}

    def restore(self, state):
        self.time, self.phi = state["time"], state["phi"].copy()


class SwellingRecorder(Component):
    """Mechanics stand-in: strain = alpha (S - S(0)); feeds porosity back to flow."""

    kind, model = "mechanics", "recorder"
    schema = {"alpha": Key("number", "swelling coefficient", default=0.794)}
    variables = (Variable("saturation", "1", "liquid saturation"),
                 Variable("porosity", "1", "porosity"),
                 Variable("swelling_strain", "1", "swelling strain"))
    input_var_names = ("saturation",)
    output_var_names = ("swelling_strain", "porosity")

    def initialize(self, config, grid):
        self.grid, self.time = grid, 0.0
        self.alpha = config["alpha"]
        self.s_init = None

    def set_value(self, name, value):
        self.s = self._check_input(name, value)
        if self.s_init is None:  # set before the first update: the state at t = 0
            self.s_init = self.s.copy()

    def update(self, dt):
        self.time += dt
        return StepReport()

    def get_value(self, name):
        if name == "porosity":
            return 0.3 + 0.0 * self.s
        return self.alpha * (self.s - self.s_init)

    def checkpoint(self):
        return {"time": self.time, "s": self.s.copy()}

    def restore(self, state):
        self.time, self.s = state["time"], state["s"].copy()


def test_swap_flow_components(tmp_path):
    """The hand-written component and the prescribed one give the same fields."""
    with registry.registered("flow", "linear", LinearSaturationFlow), \
            registry.registered("mechanics", "recorder", SwellingRecorder):
        a = load_text(BASE % ("linear", "s0: 0.5", "recorder"))
        b = load_text(BASE % ("prescribed", "fields: {saturation: '0.5 + 0.1 * t'}",
                              "recorder"))
        for case, name in ((a, "a.nc"), (b, "b.nc")):
            outcome = run(case, tmp_path / name)
            assert outcome.status == "completed"
    ra, rb = open_results(tmp_path / "a.nc"), open_results(tmp_path / "b.nc")
    np.testing.assert_allclose(ra["saturation"].values, rb["saturation"].values, rtol=1e-14)
    # the recorder received saturation from flow through the coupler each step
    expected = 0.794 * 0.1 * ra["time"].values
    np.testing.assert_allclose(ra["swelling_strain"].values[:, 0], expected, rtol=1e-12)
    np.testing.assert_allclose(rb["swelling_strain"].values[:, 0], expected, rtol=1e-12)


def test_registered_is_temporary():
    with registry.registered("flow", "linear", LinearSaturationFlow):
        assert "linear" in registry.models("flow")
    assert "linear" not in registry.models("flow")
    assert registry.models("flow")[0] == "prescribed"
    with pytest.raises(KeyError, match="available: prescribed"):
        registry.get("flow", "linear")


def test_registry_rejects_non_components():
    with registry.registered("flow", "bogus", dict):
        with pytest.raises(TypeError, match="not a Component subclass"):
            registry.get("flow", "bogus")


def test_prescribed_checkpoint_restore():
    from geometry import column

    f = registry.create("flow", "prescribed")
    f.initialize({"fields": {"saturation": "0.5 + 0.01 * t", "gas_pressure": 1e5,
                             "liquid_pressure": "1e5 - 10 * t"},
                  "material": {"porosity": 0.3, "permeability": 1e-18}}, column(1.0, 4))
    f.update(2.0)
    state = f.checkpoint()
    before = {n: f.get_value(n) for n in f.output_var_names}
    f.set_value("porosity", np.full(4, 0.25))
    f.update(5.0)
    assert f.get_current_time() == 7.0
    f.restore(state)
    assert f.get_current_time() == 2.0
    for n, v in before.items():
        np.testing.assert_array_equal(f.get_value(n), v)
    ds = f.snapshot()
    assert ds["liquid_pressure"].attrs["units"] == "Pa"
    np.testing.assert_allclose(ds["saturation"].values, 0.52)
    with pytest.raises(KeyError, match="not an input"):
        f.set_value("saturation", np.ones(4))
    with pytest.raises(ValueError, match="shape"):
        f.set_value("porosity", np.ones(3))


class BrokenFlow(LinearSaturationFlow):
    """Fails in its third step with an unexpected error type."""

    model = "broken"

    def update(self, dt):
        if self.time >= 2.0:
            raise KeyError("an internal table is missing")
        return super().update(dt)


def test_unexpected_failure_keeps_results(tmp_path, cli, write_case):
    """Any exception in a component: exit 1, a message naming it, earlier outputs kept."""
    from coupler.results import open_results

    with registry.registered("flow", "broken", BrokenFlow):
        case = write_case(BASE % ("broken", "s0: 0.5", "none"))
        code, _, err = cli("run", case, "-o", tmp_path / "b.nc", "--progress", "none")
    assert code == 1
    assert "failed at t = 2 s: KeyError" in err and "internal table" in err
    ds = open_results(tmp_path / "b.nc")
    np.testing.assert_allclose(ds["time"].values, [0.0, 1.0, 2.0])
    assert ds.attrs["status"].startswith("failed")
