#!/usr/bin/env bash
# One-time, idempotent set-up: Debian packages, a venv that sees them, the project in
# editable mode. A second run installs nothing. Called by `make` before any target.
set -euo pipefail
cd "$(dirname "$0")/.."

VENV=${VENV:-.venv}
DEBS=(python3-dolfinx python3-petsc4py python3-numba python3-gmsh python3-meshio
      python3-h5py python3-h5netcdf python3-xarray python3-scipy python3-yaml
      python3-pytest python3-matplotlib python3-rich python3-venv python3-wheel
      python3-setuptools mkdocs python3-jinja2 python3-packaging python3-psutil
      python3-pytest-xdist
      # an optimised BLAS/LAPACK: Debian's default is the reference BLAS, under which
      # MUMPS and CHOLMOD factorise a 60k-DOF lattice 7x slower (66 s against 8.7 s)
      libopenblas0-pthread)

missing=()
for p in "${DEBS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "setup: creating $VENV from /usr/bin/python3 with system site packages"
  /usr/bin/python3 -m venv --system-site-packages "$VENV"
fi

# Editable install without dependencies and without build isolation: pip must never pull
# a numpy 2 wheel over Debian's numpy (dolfinx and petsc4py are compiled against it).
if ! "$VENV/bin/python" -c "import coupler, flow, lattice, geometry" 2>/dev/null \
   || [ ! -x "$VENV/bin/coupler" ]; then
  echo "setup: installing the project (editable, --no-deps)"
  "$VENV/bin/python" -m pip install -q --no-deps --no-build-isolation --disable-pip-version-check -e .
fi

# Pure-Python packages from PyPI, pinned and --no-deps (their dependencies are in the
# list or Debian's): the BMI base class and its tester, TOUGH file reading and writing.
PYPI=(bmipy==2.0 bmi-tester==0.5.10 model-metadata==0.8.2 standard-names==0.2.9
      pytest-dependency==0.6.1 importlib-resources==7.1.0 toughio==1.15.1)
if ! "$VENV/bin/python" -c "import bmipy, bmi_tester, model_metadata, standard_names, pytest_dependency, importlib_resources, toughio" 2>/dev/null; then
  echo "setup: installing PyPI packages (--no-deps): ${PYPI[*]}"
  "$VENV/bin/python" -m pip install -q --no-deps --disable-pip-version-check "${PYPI[@]}"
fi

"$VENV/bin/python" - <<'PY'
import numpy
assert numpy.__version__.startswith("1."), f"numpy {numpy.__version__}: Debian's numpy 1.x expected"
PY
