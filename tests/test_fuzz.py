"""A seeded fuzz of the shipped case files: mutants through the schema, ``validate`` and
a short ``run``; every one ends in exit 0 or 2 (1 only as a run's own failure message),
never a traceback, never a hang, and exit 0 never for input the schema's own rules
refuse.

The mutants are made by :func:`mutate` from each ``cases/*.yaml``: a value replaced by
NaN, an infinity, a huge or negative number, a wrong-typed value, a string, a bad
expression; a key dropped, renamed or given twice; a section replaced by a scalar. The
verdict of each mutation ("invalid" or "maybe") comes from the schema's metadata (the
key's type, range and whether it is required, :func:`spec_at`), not from the validator
that is under test: an "invalid" mutant must give exit 2.

Two tiers: every mutant through ``load_case`` (the schema and the consistency checks,
``FUZZ_SCHEMA`` mutants, 600 by default); and for each case ``FUZZ_RUN`` mutants (3 by
default) of its reduced version through ``coupler validate`` and ``coupler run
--max-steps 1 --max-wall 20`` in-process, each under a 30 s alarm (a valid case can
be slow: a mutant with a liquid diffusivity of 7 m²/s takes minutes for its first flow
step; the wall-time limit stops it as it would stop a batch job). ``FUZZ_SEED`` sets the seed
(20261217). The closing line of each tier prints the count, the seed and the verdicts.
"""
from __future__ import annotations

import copy
import math
import os
import random
import signal
from pathlib import Path

import pytest
import yaml

from coupler import CaseError, load_text
from coupler.case import case_schema
from coupler.schema import Key, Section, Variants
from tests.conftest import CASES

SEED = int(os.environ.get("FUZZ_SEED", 20261217))
N_SCHEMA = int(os.environ.get("FUZZ_SCHEMA", 600))
N_RUN = int(os.environ.get("FUZZ_RUN", 3))
LIMIT_S = 30

ALL_CASES = sorted(CASES.glob("*.yaml"))

#: Each case at a size whose set-up and first coupling step take seconds (applied to
#: the data before it is mutated).
REDUCED = {
    "desiccation": {("grid", "sample", "radius"): 0.02},
    "dfn_flow": {("grid", "l_m"): 0.012},
    "fractured_block": {("grid", "l_m"): 0.012},
    "fluid_driven_crack": {("grid", "l_m"): 0.012},
    "infiltration_voronoi": {("grid", "l_m"): 0.015},
    "imbibition_column": {("grid", "cells"): 60},
}

NON_FINITE = [float("nan"), float("inf"), float("-inf"), "nan", "-inf", "Infinity"]
BAD_EXPRESSIONS = ["1/0", "10**10**10", "(-1)**0.5", "max(1)", "clip(x)", "foo(x)",
                   "+".join(["1"] * 300), "x +", "__import__('os')"]


class _Hang(BaseException):
    pass


def _load(path: Path) -> dict:
    """The case file's mapping with its ``extends`` base merged in (the mutants are
    whole cases)."""
    from coupler.case import resolve_extends

    return resolve_extends(yaml.safe_load(path.read_text()), path.parent, (path.resolve(),))


def _reduce(name: str, data: dict) -> dict:
    data = copy.deepcopy(data)
    for prefix, changes in REDUCED.items():
        if name.startswith(prefix):
            for path, value in changes.items():
                node = data
                for k in path[:-1]:
                    node = node[k]
                node[path[-1]] = value
    return data


# -------------------------------------------------------------- the oracle
def spec_at(data: dict, path: tuple):
    """The schema entry (Key, Section, Variants, "selector" or "item name") at ``path``
    of the case ``data``, or None where the schema does not say (unknown key)."""
    container, node, spec = case_schema(), data, None
    for depth, key in enumerate(path):
        if isinstance(spec, Key) and spec.type == "mapping":
            spec = spec.item
        elif isinstance(spec, Key) and spec.type in ("numbers", "integers", "strings",
                                                     "points"):
            return spec               # an entry of a list: the list's key says
        else:
            if container is None or key not in container:
                if isinstance(spec, Variants) and key == spec.selector:
                    return "selector"
                return None
            spec = container[key]
        if isinstance(spec, Section):
            container = spec.keys
        elif isinstance(spec, Variants):
            options = spec.options()
            sub = node.get(key) if isinstance(node, dict) else None
            choice = (sub or {}).get(spec.selector, spec.default) if isinstance(sub, dict) \
                else spec.default
            container = options[choice][1] if choice in options else None
        else:
            container = None
        node = node.get(key) if isinstance(node, dict) else None
    return spec


def _leaves(node, path=()):
    """Paths of every value (leaves and sections) in ``node``."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield path + (k,)
            yield from _leaves(v, path + (k,))


def _get(data, path):
    for k in path:
        data = data[k]
    return data


def _is_numeric_spec(spec) -> bool:
    return isinstance(spec, Key) and spec.type in ("number", "integer", "expression",
                                                   "numbers", "integers", "points")


def _replace(data, path, value, spec, rng):
    """The verdict of putting ``value`` at ``path``, from the key's schema entry."""
    parent = _get(data, path[:-1])
    old = parent[path[-1]]
    parent[path[-1]] = value
    if spec is None or spec == "selector":
        return "maybe"
    if isinstance(spec, (Section, Variants)):
        return "invalid" if not isinstance(value, dict) and value is not None else "maybe"
    if isinstance(old, list) and spec.type in ("numbers", "integers", "points"):
        return "invalid" if not isinstance(value, list) else "maybe"
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    if _is_numeric_spec(spec):
        if isinstance(value, (bool, dict, list)) or value is None and spec.required:
            return "invalid"
        if numeric and not math.isfinite(value):
            return "invalid"
        if isinstance(value, str):
            try:
                number = float(value)
            except ValueError:
                if spec.type == "expression":
                    return "invalid" if value in BAD_EXPRESSIONS or value == "abc" else "maybe"
                return "invalid"
            return "invalid" if not math.isfinite(number) else "maybe"
        if spec.type == "integer" and numeric and (value != int(value) or abs(value) > 2**53):
            return "invalid"
        return "maybe"
    if spec.type == "string":
        if value is None:
            return "maybe"
        if not isinstance(value, str):
            return "invalid"
        return "invalid" if spec.choices and value not in spec.choices else "maybe"
    if spec.type == "bool":
        return "maybe" if isinstance(value, bool) or value is None else "invalid"
    return "maybe"


def mutate(data: dict, rng: random.Random):
    """One mutant of ``data``: ``(text, what, verdict)``; text is YAML."""
    data = copy.deepcopy(data)
    paths = list(_leaves(data))
    path = rng.choice(paths)
    spec = spec_at(data, path)
    kind = rng.choice(["non_finite", "huge", "negative", "string", "bool", "list",
                       "mapping", "expression", "drop", "rename", "duplicate", "scalar"])
    what = f"{'.'.join(map(str, path))}: {kind}"
    if kind == "non_finite":
        verdict = _replace(data, path, rng.choice(NON_FINITE), spec, rng)
    elif kind == "huge":
        verdict = _replace(data, path, rng.choice([1e300, -1e300, 10**30, 1e20]), spec, rng)
    elif kind == "negative":
        verdict = _replace(data, path, rng.choice([-1, -1.0e-3, 0, 0.0]), spec, rng)
    elif kind == "string":
        verdict = _replace(data, path, "abc", spec, rng)
    elif kind == "bool":
        verdict = _replace(data, path, True, spec, rng)
    elif kind == "list":
        verdict = _replace(data, path, [1, 2], spec, rng)
    elif kind == "mapping":
        verdict = _replace(data, path, {"a": 1}, spec, rng)
    elif kind == "expression":
        text = rng.choice(BAD_EXPRESSIONS + ["-1 + 0*x", "1e30 * x", "t * 1e9"])
        verdict = _replace(data, path, text, spec, rng)
    elif kind in ("drop", "rename"):
        parent = _get(data, path[:-1])
        value = parent.pop(path[-1])
        parent_spec = spec_at(data, path[:-1]) if len(path) > 1 else None
        names_free = isinstance(parent_spec, Key) and parent_spec.type == "mapping"
        if kind == "rename":
            parent[f"{path[-1]}_typo"] = value
            verdict = "maybe" if names_free or spec is None else "invalid"
        else:
            required = (isinstance(spec, Key) and spec.required) or \
                (isinstance(spec, Section) and not spec.optional) or \
                (isinstance(spec, Variants) and spec.default is None) or \
                (spec == "selector" and _selector_required(data, path))
            verdict = "invalid" if required and not names_free else "maybe"
    elif kind == "duplicate":
        text = yaml.safe_dump(data, sort_keys=False, default_flow_style=False)
        lines = text.splitlines()
        keyed = [i for i, line in enumerate(lines)
                 if ":" in line and not line.lstrip().startswith("-")
                 and line.split(":", 1)[1].strip()]
        i = rng.choice(keyed)
        lines.insert(i + 1, lines[i])
        return "\n".join(lines) + "\n", f"line {i + 1} given twice", "invalid"
    else:  # scalar
        verdict = _replace(data, path, 7, spec, rng)
        if not isinstance(spec, (Section, Variants)):
            verdict = "maybe" if verdict != "invalid" else verdict
    return yaml.safe_dump(data, sort_keys=False), what, verdict


def _selector_required(data, path) -> bool:
    spec = spec_at(data, path[:-1])
    return isinstance(spec, Variants) and spec.default is None


# ---------------------------------------------------------------- tier 1
def test_schema_fuzz(capsys):
    """Every mutant through load_case: a CaseError or a case, nothing else; a CaseError
    for every mutant the schema's metadata calls invalid."""
    rng = random.Random(SEED)
    sources = {p.stem: _load(p) for p in ALL_CASES}
    names = sorted(sources)
    counts = {"invalid": 0, "maybe": 0, "refused": 0, "accepted": 0}
    for k in range(N_SCHEMA):
        name = names[k % len(names)]
        text, what, verdict = mutate(sources[name], rng)
        counts[verdict] += 1
        try:
            load_text(text, path=CASES / f"{name}.yaml")
        except CaseError as exc:
            counts["refused"] += 1
            assert str(exc), (name, what)
        else:
            counts["accepted"] += 1
            assert verdict != "invalid", f"{name}: {what} accepted:\n{text}"
    with capsys.disabled():
        print(f"\nschema fuzz: {N_SCHEMA} mutants, seed {SEED}: {counts}")


# ---------------------------------------------------------------- tier 2
def _timed(cli, *argv):
    def alarm(signum, frame):
        raise _Hang
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, LIMIT_S)
    try:
        return cli(*argv)
    except _Hang:
        pytest.fail(f"no answer in {LIMIT_S} s: {' '.join(map(str, argv))}")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.mark.slow
@pytest.mark.parametrize("path", ALL_CASES, ids=lambda p: p.stem)
def test_validate_and_run_fuzz(path, cli, tmp_path, capsys):
    """Mutants of the reduced case through ``coupler validate`` and ``coupler run
    --max-steps 1``: exit 0 or 2 (1 only with a run's failure message), no traceback,
    within 30 s each; exit 2 for every mutant the schema calls invalid."""
    rng = random.Random(f"{SEED}-{path.stem}")
    data = _reduce(path.stem, _load(path))
    seen = []
    for k in range(N_RUN):
        text, what, verdict = mutate(data, rng)
        case = tmp_path / f"{path.stem}_{k}.yaml"
        case.write_text(text)
        for other in path.parent.glob("*"):      # files the case names, beside it
            if other.suffix not in (".yaml", ".nc") and other.is_file():
                (tmp_path / other.name).write_bytes(other.read_bytes())
        code, out, err = _timed(cli, "validate", case)
        assert "Traceback" not in out + err, (what, err)
        assert code in (0, 2), (what, code, err)
        if verdict == "invalid":
            assert code == 2, f"{what}: accepted by validate:\n{text}"
        run_code, out, err = _timed(cli, "run", case, "-o", tmp_path / f"r{k}.nc",
                                    "--max-steps", "1", "--max-wall", str(LIMIT_S - 10),
                                    "--progress", "none")
        assert "Traceback" not in out + err, (what, err)
        assert run_code == code or (code == 0 and run_code == 1 and "failed at t" in err), \
            (what, code, run_code, err)
        seen.append((what, verdict, code, run_code))
    with capsys.disabled():
        print(f"\n{path.stem}: seed {SEED}: " +
              "; ".join(f"{w} ({v}) → validate {c}, run {r}" for w, v, c, r in seen))
