"""YAML case files: the top-level schema, loading, ``--set`` overrides and checks.

>>> case = load_text('''
... grid: {type: column, length: 0.02, cells: 20, cross_section: 4.0e-4}
... time: {end: 86400, step: 3600}
... flow: {model: prescribed, fields: {saturation: 0.65}}
... ''', overrides=["time.end=7200"])
>>> case.config["time"]["end"], case.config["mechanics"]["model"]
(7200.0, 'none')
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from . import registry
from .feedback import feedback_schema
from .schema import CaseError, Key, Section, Variants, validate
from .schema_docs import markdown

__all__ = ["Case", "CaseError", "load_case", "load_text", "case_schema", "schema_markdown"]


def _grid_options() -> dict:
    return {
        "column": ("A vertical column of cells along z (a 1 × 1 × N box): nodes at the cell "
                   "centres, every facet the full cross section.", {
                       "length": Key("number", "height of the column", unit="m",
                                     exclusive_minimum=0.0),
                       "cells": Key("integer", "number of cells (= nodes)", minimum=2),
                       "cross_section": Key("number", "area of the square cross section",
                                            default=1.0, unit="m2", exclusive_minimum=0.0),
                       "origin": Key("numbers", "lower corner", default=[0.0, 0.0, 0.0],
                                     unit="m", length=(3,)),
                       "nodes": Key("string", "centres: equal cells, nodes at their centres; "
                                              "ends: equally spaced nodes with the end "
                                              "nodes on the end faces (half end cells)",
                                    default="centres", choices=("centres", "ends")),
                   }),
        "regular": ("A 2-D or 3-D box of equal rectangular cells.", {
            "size": Key("numbers", "edge lengths", unit="m", length=(2, 3),
                        exclusive_minimum=0.0),
            "cells": Key("integers", "cells along each axis", length=(2, 3), minimum=1),
            "origin": Key("numbers", "lower corner (zero if absent)", default=None, unit="m",
                          length=(2, 3)),
            "thickness": Key("number", "out-of-plane thickness of a 2-D grid", default=1.0,
                             unit="m", exclusive_minimum=0.0),
        }),
        "voronoi": ("A saturated random node set in a gmsh sample and its boundary-conforming "
                    "Voronoi grid (docs/theory.md §1), with reference fractures mapped onto it.", {
                        "sample": Variants("The sample geometry (gmsh).", "shape", _sample_options),
                        "l_m": Key("expression", "minimum distance between nodes; an "
                                                 "expression of x, y, z for a graded density",
                                   unit="m", exclusive_minimum=0.0),
                        "seed": Key("integer", "random seed of the node set", default=0,
                                    minimum=0),
                        "margin": Key("number", "nodes keep margin × l_m from the boundary",
                                      default=0.3, minimum=0.05, maximum=0.5),
                        "thickness": Key("number", "out-of-plane thickness of a 2-D grid",
                                         default=1.0, unit="m", exclusive_minimum=0.0),
                        "sheets": Key("mapping", "named sheets of nodes, each a saturated "
                                                 "2-D node set in the plane `offset` inside a "
                                                 "planar face (the seed's restrained layer "
                                                 "0.1 mm above a base); offset ≤ margin × l_m / 2",
                                      default={}, item=Section(
                                          "A sheet of nodes along a planar face.", {
                                              "surface": Key("string", "the planar face"),
                                              "offset": Key("number", "distance of the sheet "
                                                            "inside the face", unit="m",
                                                            exclusive_minimum=0.0),
                                          }, optional=False)),
                        "fractures": Key("mapping", "named reference fractures (DFN)",
                                         default={}, item=Variants(
                                             "A reference fracture.", "type",
                                             _fracture_options)),
                        "fracture_file": Key("file", "more fractures from a CSV or JSON file "
                                                     "(see geometry.dfn.read_fractures)",
                                             default=None),
                        "conforming_fractures": Key(
                            "bool", "Case 2 of the seed (§2.4): node pairs across each "
                                       "fracture so that the facets between them lie on it "
                                       "(planar fractures that keep apart, constant l_m); "
                                       "false: Case 1, the facets the connections crossing "
                                       "the fracture own", default=False),
                        "conforming_offset": Key(
                            "number", "conforming_fractures: the pair nodes lie "
                                      "offset × l_m on either side", default=0.25,
                            exclusive_minimum=0.0, maximum=0.5),
                    }),
        "file": ("A grid file written by `coupler grid` (NetCDF).", {
            "path": Key("file", "path of the grid file, relative to the case file"),
        }),
    }


def _sample_options() -> dict:
    point3 = dict(unit="m", length=(3,))
    return {
        "box": ("A box (3-D) or rectangle (2-D).", {
            "size": Key("numbers", "edge lengths", unit="m", length=(2, 3),
                        exclusive_minimum=0.0),
            "origin": Key("numbers", "lower corner (zero if absent)", default=None, unit="m",
                          length=(2, 3)),
        }),
        "cylinder": ("A vertical cylinder: a disk specimen.", {
            "radius": Key("number", "radius", unit="m", exclusive_minimum=0.0),
            "height": Key("number", "height (thickness)", unit="m", exclusive_minimum=0.0),
            "base": Key("numbers", "centre of the base", default=[0.0, 0.0, 0.0], **point3),
        }),
        "disk": ("A 2-D disk.", {
            "radius": Key("number", "radius", unit="m", exclusive_minimum=0.0),
            "centre": Key("numbers", "centre", default=[0.0, 0.0], unit="m", length=(2,)),
        }),
        "file": ("A convex solid or surface from a .geo, .step or .brep file.", {
            "path": Key("file", "the geometry file, relative to the case file"),
        }),
    }


def _fracture_options() -> dict:
    return {
        "segment": ("A 2-D fracture trace.", {
            "a": Key("numbers", "first end", unit="m", length=(2,)),
            "b": Key("numbers", "second end", unit="m", length=(2,)),
        }),
        "disk": ("A 3-D disk fracture.", {
            "centre": Key("numbers", "centre", unit="m", length=(3,)),
            "normal": Key("numbers", "normal direction", length=(3,)),
            "radius": Key("number", "radius", unit="m", exclusive_minimum=0.0),
        }),
        "polygon": ("A planar 3-D fracture polygon.", {
            "vertices": Key("points", "vertices in order, at least 3, coplanar", unit="m",
                            length=(3,)),
        }),
    }


def _component_options(kind: str) -> dict:
    options = {}
    for name in registry.models(kind):
        cls = registry.get(kind, name)
        if cls is None:
            options[name] = (f"No {kind} component.", {})
        else:
            options[name] = (cls.summary or cls.__doc__ or "", cls.schema)
    return options


def case_schema() -> dict:
    """The schema of a whole case file, with the currently registered components."""
    return {
        "case": Section("Name and description of the case.", {
            "name": Key("string", "case name (default: the file name)", default=None),
            "description": Key("string", "free text", default=""),
        }),
        "grid": Variants("The grid shared by flow and mechanics.", "type", _grid_options),
        "time": Section("The coupler's clock.", {
            "end": Key("number", "end time of the run", unit="s", exclusive_minimum=0.0),
            "step": Key("number", "coupling step: flow and mechanics exchange fields at "
                                  "this interval (flow may take smaller internal steps)",
                        unit="s", exclusive_minimum=0.0),
            "output_interval": Key("number", "interval between output times (default: "
                                             "every coupling step)", default=None, unit="s",
                                   exclusive_minimum=0.0),
            "output_times": Key("numbers", "extra output times", default=[], unit="s",
                                minimum=0.0),
        }, optional=False),
        "flow": Variants("The flow component.", "model",
                         lambda: _component_options("flow")),
        "mechanics": Variants("The mechanics component.", "model",
                              lambda: _component_options("mechanics"), default="none"),
        "coupling": Section("How flow and mechanics exchange fields.", {
            "scheme": Key("string", "explicit: staggered, flow then mechanics once per "
                                    "coupling step (the seed's); iterated: the step is "
                                    "repeated until the fields mechanics feeds back to "
                                    "flow change less than the tolerance",
                          default="explicit", choices=("explicit", "iterated")),
            "tolerance": Key("number", "iterated: relative change of the fed-back fields",
                             default=1e-6, exclusive_minimum=0.0),
            "max_iterations": Key("integer", "iterated: most repetitions of one step",
                                  default=50, minimum=1),
            "relaxation": Key("number", "iterated: first relaxation factor; later ones by "
                                        "Aitken's rule", default=0.5, exclusive_minimum=0.0,
                              maximum=1.0),
            **feedback_schema(),
            "flow_column": Section("Run flow on a column under the mechanics grid (a "
                                   "laterally uniform scene); fields pass by depth", {
                "cells": Key("integer", "cells of the flow column (absent: flow uses the "
                                        "mechanics grid)", default=None, minimum=2),
                "nodes": Key("string", "node placement of the column (grid.nodes)",
                             default="centres", choices=("centres", "ends")),
            }),
        }),
        "probes": Key("mapping", "named observation points (like TOUGH's FOFT); each "
                                 "records the fields at its nearest node",
                      default={}, item=Key("numbers", "probe position", unit="m",
                                           length=(2, 3))),
        "post": Section("Measures computed during and after the run, written to the "
                        "results file as scalars and printed by `coupler info`.", {
            "cracks": Key("bool", "crack measures (a mechanics model with fracture): "
                                  "initiation time, mean saturation and vertical strain at "
                                  "initiation, mean crack spacing (Colina and Roux 2000) "
                                  "and connectivity of the final pattern, its plan view",
                          default=False),
            "crack_damage": Key("number", "damage at or above which an element is part of "
                                          "the crack pattern", default=0.99,
                                exclusive_minimum=0.0, maximum=1.0),
            "crack_surface": Key("string", "boundary surface on which cracks are "
                                           "observed (top: the drying face, as a "
                                           "photograph of it shows them: cracks between "
                                           "two cells of that surface): the spacing is "
                                           "measured on its crack traces and initiation "
                                           "is the first fracture event there; default: "
                                           "the projection of every crack through the "
                                           "thickness, initiation at the first event "
                                           "anywhere", default=None),
            "stop_at_initiation": Key("bool", "end the run at crack initiation: the "
                                              "coupling step in which the first crack "
                                              "forms stops at that moment (the fracture "
                                              "events after it are not run) and writes "
                                              "it as the last output (flow at the step's "
                                              "end, the lattice at the first crack); for "
                                              "calibration, and for the initiation "
                                              "measures without the crack pattern's cost",
                                      default=False),
            "pixels": Key("integer", "plan-view image size (pixels per side)", default=800,
                          minimum=50),
            "line_spacing": Key("integer", "pixels between the lines of the "
                                           "line-intersection method (lines at 0°, 45°, "
                                           "90°, 135°)", default=8, minimum=1),
        }),
        "output": Section("The results file.", {
            "file": Key("string", "results file (default: <case name>.nc beside the case "
                                  "file; `-o` overrides)", default=None),
            "variables": Key("strings", "variables to write (default: every output of "
                                        "every component)", default=[]),
            "restart_every": Key("number", "wall-clock time between the restart files "
                                           "written inside a long coupling step (between "
                                           "two fracture events); one is also written at "
                                           "every output time, `<results>.restart` beside "
                                           "the results file, removed when the run "
                                           "completes; `coupler run --resume` continues "
                                           "from it; null: none", default=600.0,
                                 unit="s", minimum=0.0),
        }),
    }


def schema_markdown() -> str:
    """The text of ``docs/cases.md``."""
    return markdown(case_schema(), title="Case file reference")


@dataclass(frozen=True)
class Case:
    """A validated case: the configuration with defaults filled in."""

    #: validated configuration, every key present
    config: dict
    #: the YAML text as written by the user
    source_text: str
    #: where the case file lives (None for text cases)
    path: Path | None = None
    #: ``--set`` overrides applied on top of the file
    overrides: tuple[str, ...] = field(default_factory=tuple)

    @property
    def name(self) -> str:
        return self.config["case"]["name"]

    @property
    def base_dir(self) -> Path:
        return self.path.parent if self.path else Path.cwd()

    @property
    def resolved_text(self) -> str:
        """The configuration actually run, with defaults and overrides, as YAML."""
        return yaml.safe_dump(self.config, sort_keys=False)

    def output_times(self) -> list[float]:
        """Sorted output times in (0, end], always including end (at most
        :data:`MAX_OUTPUT_TIMES`: validation refuses more)."""
        t = self.config["time"]
        end = t["end"]
        interval = t["output_interval"] or t["step"]
        n = min(int(end // interval + 1e-9), MAX_OUTPUT_TIMES)
        times = {round(k * interval, 9) for k in range(1, n + 1)}
        times |= {float(v) for v in t["output_times"] if 0.0 < v <= end}
        times.add(end)
        return sorted(v for v in times if v <= end * (1 + 1e-12))


#: The most output times a results file takes, and the most coupling steps a run takes:
#: more is a mistake in ``time`` (and past ~1e15 steps ``t + dt`` stops moving).
MAX_OUTPUT_TIMES = 100_000
MAX_COUPLING_STEPS = 10_000_000


def _apply_override(data: dict, item: str) -> None:
    if "=" not in item:
        raise CaseError("--set", f"expected dotted.key=value, got {item!r}")
    key, _, text = item.partition("=")
    key = key.strip()
    parts = key.split(".")
    if not key or any(not p for p in parts):
        raise CaseError("--set", f"bad key {key!r} in {item!r}")
    try:
        value = _read_yaml(text) if text.strip() else ""
    except yaml.YAMLError as exc:
        raise CaseError(key, f"cannot read the value {text!r}: {exc}") from None
    node = data
    for depth, p in enumerate(parts[:-1]):
        nxt = node.get(p)
        if nxt is None:
            nxt = node[p] = {}
        if not isinstance(nxt, dict):
            where = ".".join(parts[:depth + 1])
            raise CaseError(where, f"cannot set {key}: {where} is not a section")
        node = nxt
    node[parts[-1]] = value


class _CaseLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key given twice in one mapping (PyYAML keeps the
    last silently: a case file's second ``porosity`` would hide the first)."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                first = seen.setdefault(key, key_node)
            except TypeError:        # an unhashable key: the validator names it
                continue
            if first is not key_node:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice (first at line "
                                f"{first.start_mark.line + 1})", key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


def _read_yaml(text: str):
    try:
        return yaml.load(text, Loader=_CaseLoader)
    except RecursionError:
        raise CaseError("", "YAML nested too deeply") from None


def _parse(text: str, where: str = "") -> dict:
    """The mapping of a case file's YAML text (``where``: the file, for messages)."""
    try:
        data = _read_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise CaseError("", f"{where}YAML syntax error{at}: {problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise CaseError("", f"{where}a case file must be a mapping of sections (grid, "
                            f"time, flow, …)")
    return data


#: the keys that choose a section's variant (``flow.model``, ``grid.type``, …)
_VARIANT_KEYS = ("model", "type", "shape")


def _same_variant(base: Mapping, override: Mapping) -> bool:
    return all(override[k] == base[k] for k in _VARIANT_KEYS if k in override and k in base)


def merged(base: Mapping, override: Mapping) -> dict:
    """``override`` on top of ``base``: mappings merge key by key, anything else (a
    number, a string, a list, null) replaces what the base has, and so does a section
    that names another variant than the base's (another ``model``, ``type`` or
    ``shape``: its keys are not the base's)."""
    out = dict(base)
    for key, value in override.items():
        if (isinstance(value, dict) and isinstance(out.get(key), dict)
                and _same_variant(out[key], value)):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out


#: The most files an ``extends`` chain may have (a longer one is almost surely a mistake)
MAX_EXTENDS = 20


def resolve_extends(data: dict, base_dir: Path, chain: tuple[Path, ...] = ()) -> dict:
    """The case ``data`` with its ``extends: FILE`` base merged under it (recursively;
    ``FILE`` relative to ``base_dir``, the directory of the file that names it). The
    case name is not inherited: a case that does not name itself takes its file's name.
    Cycles, missing bases and bases that are not case files are bad input."""
    if "extends" not in data:
        return data
    ref = data.pop("extends")
    if not isinstance(ref, str) or not ref.strip():
        raise CaseError("extends", f"must be the path of a case file, not {ref!r}")
    target = (base_dir / ref).resolve()
    if target in chain:
        cycle = " → ".join(p.name for p in (*chain, target))
        raise CaseError("extends", f"cycle: {cycle}")
    if len(chain) >= MAX_EXTENDS:
        raise CaseError("extends", f"more than {MAX_EXTENDS} files in the chain")
    if not target.is_file():
        raise CaseError("extends", f"base case file not found: {target}")
    try:
        text = target.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError("extends", f"cannot read {target}: {exc}") from None
    base = resolve_extends(_parse(text, f"{target.name}: "), target.parent, (*chain, target))
    base = dict(base)
    if isinstance(base.get("case"), dict):
        base["case"] = {k: v for k, v in base["case"].items() if k != "name"}
    return merged(base, data)


def load_text(text: str, overrides: Iterable[str] = (), path: Path | None = None,
              default_name: str = "case") -> Case:
    """Parse, resolve ``extends``, override and validate a case from YAML text."""
    data = _parse(text)
    base_dir = path.parent if path else Path.cwd()
    data = resolve_extends(data, base_dir, (path,) if path else ())
    overrides = tuple(overrides)
    for item in overrides:
        _apply_override(data, item)
    config = validate(data, case_schema(), base_dir=base_dir)
    _check_consistency(config)
    if config["case"]["name"] is None:
        config["case"]["name"] = default_name
    return Case(config=config, source_text=text, path=path, overrides=overrides)


def load_case(path, overrides: Iterable[str] = ()) -> Case:
    """Read and validate a case file.

    Raises
    ------
    CaseError
        For a missing file, bad YAML or any invalid key, with the key's dotted path.
    """
    path = Path(path)
    if not path.is_file():
        raise CaseError("", f"case file not found: {path}")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise CaseError("", f"{path} is not UTF-8 text (byte {exc.start}: "
                            f"{exc.object[exc.start:exc.start + 1]!r}); a case file is "
                            f"YAML in UTF-8") from None
    except OSError as exc:
        raise CaseError("", f"cannot read the case file {path}: {exc.strerror}") from None
    return load_text(text, overrides, path=path.resolve(), default_name=path.stem)


def _check_consistency(config: Mapping[str, Any]) -> None:
    """Checks that involve more than one key."""
    t = config["time"]
    if t["step"] > t["end"]:
        raise CaseError("time.step", f"{t['step']:g} s is longer than time.end = {t['end']:g} s")
    steps = t["end"] / t["step"]
    if steps > MAX_COUPLING_STEPS:
        raise CaseError("time.step", f"{t['step']:g} s gives {steps:.3g} coupling steps to "
                                     f"time.end = {t['end']:g} s; at most "
                                     f"{MAX_COUPLING_STEPS:.0e} are allowed")
    interval = t["output_interval"] or t["step"]
    if t["end"] / interval > MAX_OUTPUT_TIMES:
        key = "time.output_interval" if t["output_interval"] else "time.step"
        raise CaseError(key, f"{interval:g} s gives {t['end'] / interval:.3g} output times "
                             f"to time.end = {t['end']:g} s; at most {MAX_OUTPUT_TIMES} are "
                             f"allowed (set time.output_interval)")
    times = t["output_times"]
    if len(times) > MAX_OUTPUT_TIMES:
        raise CaseError("time.output_times", f"{len(times)} times; at most "
                                             f"{MAX_OUTPUT_TIMES} are allowed")
    if any(b <= a for a, b in zip(times, times[1:])):
        raise CaseError("time.output_times", "must be strictly increasing")
    if times and times[-1] > t["end"]:
        raise CaseError("time.output_times", f"{times[-1]:g} s is after time.end = {t['end']:g} s")
    g = config["grid"]
    if g["type"] == "regular":
        n = len(g["size"])
        if len(g["cells"]) != n:
            raise CaseError("grid.cells", f"has {len(g['cells'])} entries but grid.size has {n}")
        if g["origin"] is not None and len(g["origin"]) != n:
            raise CaseError("grid.origin", f"has {len(g['origin'])} entries but grid.size has {n}")
