"""The layers, enforced on every module's imports (read with ast, function-level imports
included): geometry at the bottom; flow and lattice never import each other and import
from coupler only its base layer; the base layer imports nothing of flow, lattice or
coupler's upper layer."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.conftest import ROOT

PACKAGES = ("geometry", "flow", "lattice", "coupler")

#: coupler's base layer: what components may import
BASE = {"coupler.interface", "coupler.schema", "coupler.expressions", "coupler.fields",
        "coupler.parallel"}

#: for each package, the project packages (or coupler modules) it may import
ALLOWED = {
    "geometry": {"geometry"},
    "flow": {"flow", "geometry", *BASE},
    "lattice": {"lattice", "geometry", *BASE},
}


def _modules():
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            yield pkg, path


def _imports(path: Path) -> list[tuple[int, str]]:
    """``(line, dotted module)`` of every import in ``path``, relative ones resolved."""
    tree = ast.parse(path.read_text(), filename=str(path))
    here = path.relative_to(ROOT).with_suffix("").parts
    package = here[:-1] if here[-1] != "__init__" else here[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package[:len(package) - node.level + 1])
                name = f"{base}.{node.module}" if node.module else base
            else:
                name = node.module or ""
            # `from coupler import schema` imports the module coupler.schema
            out += [(node.lineno, f"{name}.{a.name}") if not node.module or name in
                    PACKAGES else (node.lineno, name) for a in node.names]
    return [(line, m) for line, m in out if m.split(".")[0] in PACKAGES]


def _allowed(pkg: str, module: str) -> bool:
    if pkg == "coupler":
        return True
    top = module.split(".")[0]
    if top == "coupler":
        return ".".join(module.split(".")[:2]) in ALLOWED[pkg]
    return top in ALLOWED[pkg]


def test_components_and_geometry_keep_to_their_layers():
    bad = [f"{path.relative_to(ROOT)}:{line} imports {module}"
           for pkg, path in _modules() if pkg != "coupler"
           for line, module in _imports(path) if not _allowed(pkg, module)]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("module", sorted(BASE))
def test_coupler_base_imports_no_upper_layer(module):
    path = ROOT / (module.replace(".", "/") + ".py")
    bad = [f"{line}: {m}" for line, m in _imports(path)
           if m.split(".")[0] != "coupler" or ".".join(m.split(".")[:2]) not in BASE]
    assert not bad, f"{module}: " + ", ".join(bad)


def test_the_checker_sees_a_violation(tmp_path):
    """The rule is not vacuous: a lattice module importing flow is caught."""
    fake = ROOT / "lattice" / "_layer_probe.py"
    fake.write_text("def f():\n    from flow.fv import TimeStepper\n    from ..coupler import runner\n")
    try:
        found = _imports(fake)
        assert (2, "flow.fv") in found
        assert not _allowed("lattice", "flow.fv")
        assert not _allowed("lattice", "coupler.runner")
        assert _allowed("lattice", "coupler.schema")
    finally:
        fake.unlink()
