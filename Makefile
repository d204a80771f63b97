# The two commands of the README:
#   make run    set up (if needed), run the main case, write its results and figure
#   make test   set up (if needed), run the test suite
#   make check  the quick tier for work in progress: every test not marked slow
#   make site   the documentation site (MkDocs) in site/
VENV ?= .venv
PY := $(VENV)/bin/python
COUPLER := $(VENV)/bin/coupler
MAIN_CASE ?= cases/swelling.yaml
OUT ?= results

.PHONY: setup run test check docs site clean

setup:
	@bash scripts/setup.sh

run: setup
	@mkdir -p $(OUT)
	$(COUPLER) run $(MAIN_CASE) -o $(OUT)/main.nc
	$(COUPLER) plot $(OUT)/main.nc -o $(OUT)/main.png --probe P1 --var saturation --var gas_pressure --var stress_zz
	$(COUPLER) run $(MAIN_CASE) -o $(OUT)/main_biot0.5.nc --set mechanics.coupling.biot_coefficient=0.5
	$(COUPLER) run $(MAIN_CASE) -o $(OUT)/main_biot1.nc --set mechanics.coupling.biot_coefficient=1
	$(COUPLER) run cases/swelling_continuum.yaml -o $(OUT)/main_continuum.nc
	$(COUPLER) plot $(OUT)/main.nc $(OUT)/main_biot0.5.nc $(OUT)/main_biot1.nc $(OUT)/main_continuum.nc -o $(OUT)/main_stress.png --probe P1 --var stress_zz --var gas_pressure
	@echo "results: $(OUT)/main*.nc, figures: $(OUT)/main.png (Fig. 5 analog), $(OUT)/main_stress.png (Fig. 6 analog)"

# the tests run in parallel, one process per core (pytest-xdist), each with one BLAS
# thread: on 2 cores about twice as fast as one process
TEST_ENV := OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1

test: setup
	$(TEST_ENV) $(PY) -m pytest -q -n auto

check: setup
	$(TEST_ENV) $(PY) -m pytest -q -n auto -m "not slow"

docs: setup
	$(COUPLER) schema --markdown > docs/cases.md

site: setup docs
	/usr/bin/python3 -m mkdocs build --strict

clean:
	rm -rf $(OUT) .pytest_cache site
