# Two entry points (see README): `make figures` and `make test`.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: venv figures report test lint format bench clean

venv: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e ".[all,test]"
	@touch $(STAMP)

# Every notebook at scale "default"; figures go to figures/, the recorded numbers to
# results/default/; then the README's tables and the floors (make report).
figures: venv
	PYVISTA_OFF_SCREEN=true MPLBACKEND=Agg $(PY) -m trussdesign.notebooks run --scale default
	$(MAKE) report

# The README's results tables from results/default, and the ledger's floors: fails naming
# every number below its floor.
report: venv
	$(PY) -m trussdesign.report --floors

lint: venv
	$(VENV)/bin/ruff check lib tests notebooks
	$(VENV)/bin/ruff format --check lib tests notebooks

format: venv
	$(VENV)/bin/ruff format lib tests notebooks
	$(VENV)/bin/ruff check --fix lib tests notebooks

# Unit tests plus every notebook at scale "ci".
test: venv lint
	PYVISTA_OFF_SCREEN=true MPLBACKEND=Agg $(PY) -m pytest

bench: venv
	$(PY) -m trussdesign.bench homogenize

clean:
	rm -rf build .pytest_cache .ruff_cache
