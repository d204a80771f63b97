"""Coupler: the component interface and registry, coupling schemes, YAML cases, results
(xarray/NetCDF), the ``coupler`` command line, plots and studies.

The names below are imported when first used, so that ``coupler --help`` and the
command's signal handling start before numpy, the case schema and the runner load.
"""
__version__ = "0.1.0"

_LAZY = {"Case": "case", "CaseError": "schema", "load_case": "case", "load_text": "case",
         "RunOutcome": "runner", "prepare": "runner", "run": "runloop",
         "RunFailed": "runloop", "StopToken": "runloop"}

__all__ = ["__version__", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'coupler' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
