"""What every benchmark script writes: the machine and a JSON results file."""
from __future__ import annotations

import json
import os
import platform
from pathlib import Path


def machine() -> dict:
    return {"platform": platform.platform(), "cpus": os.cpu_count(),
            "python": platform.python_version()}


def write_result(path, result: dict) -> None:
    """Write ``result`` (with the machine added) as indented JSON and say where."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"machine": machine(), **result}, indent=2) + "\n")
    print(f"wrote {path}")


def mechanics_statistics(ds) -> dict[str, int]:
    """The counts of a results dataset's ``mechanics_statistics`` attribute (``name =
    value, …``: fracture events, factorisations, slips, …) by name."""
    out = {}
    for item in ds.attrs.get("mechanics_statistics", "").split(","):
        key, _, value = item.partition("=")
        if value.strip():
            out[key.strip()] = int(value)
    return out
