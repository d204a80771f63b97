# The two commands of the README:
#   make run    set up (if needed), run the main case, write its results and figure
#   make test   set up (if needed), run the test suite
VENV ?= .venv
PY := $(VENV)/bin/python
COUPLER := $(VENV)/bin/coupler
MAIN_CASE ?= cases/swelling_column.yaml
OUT ?= results

.PHONY: setup run test docs clean

setup:
	@bash scripts/setup.sh

run: setup
	@mkdir -p $(OUT)
	$(COUPLER) run $(MAIN_CASE) -o $(OUT)/main.nc
	$(COUPLER) plot $(OUT)/main.nc -o $(OUT)/main.png --probe P1 --var saturation --var gas_pressure --var stress_zz
	@echo "results: $(OUT)/main.nc, figure: $(OUT)/main.png"

test: setup
	$(PY) -m pytest -q

docs: setup
	$(COUPLER) schema --markdown > docs/cases.md

clean:
	rm -rf $(OUT) .pytest_cache
