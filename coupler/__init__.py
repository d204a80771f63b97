"""Coupler: the component interface and registry, coupling schemes, YAML cases, results
(xarray/NetCDF), the ``coupler`` command line, plots and studies."""
__version__ = "0.1.0"

from .case import Case, CaseError, load_case, load_text  # noqa: E402
from .runner import RunOutcome, prepare, run  # noqa: E402

__all__ = ["__version__", "Case", "CaseError", "load_case", "load_text", "RunOutcome",
           "prepare", "run"]
