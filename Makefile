# Two entry points (see README): `make figures` and `make test`.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: venv figures studies report lab test lint format bench clean

venv: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e ".[all,test,browser]"
	@touch $(STAMP)

# Every notebook at scale "default", two at a time (one thread each; each after the notebooks
# whose cache it reads); figures go to figures/, the recorded numbers to
# results/default/; then the README's tables and the floors (make report).
figures: venv
	PYVISTA_OFF_SCREEN=true MPLBACKEND=Agg $(PY) -m trussdesign.notebooks run --scale default --jobs 2
	$(MAKE) report

# Comparisons too long for `make figures` (trainings cached under data/default/, so a rerun only
# evaluates), published in results/studies/; then the README's tables (make report).
studies: venv
	$(PY) -m trussdesign.studies recipe --scale default --publish
	$(PY) -m trussdesign.studies extremes --scale paper --generators paper authors --seeds 0 5 \
	  --publish
	$(PY) -m trussdesign.studies extremes --scale default --generators authors authors-scripts \
	  --seeds 0 1 --publish
	$(PY) -m trussdesign.studies readout --scale paper --tilings 100000 \
	  --flips mirror swapped rotate translate --flip-tilings 100000 --publish
	$(PY) -m trussdesign.studies designs --scale default --seeds 0 1 2 --refine-rounds 15 60 \
	  --publish
	$(PY) -m trussdesign.studies columns --scale default --publish
	$(PY) -m trussdesign.studies protocol --scale paper --publish
	$(PY) -m trussdesign.studies cells --scale paper --full-epochs 2 4 --publish
	$(PY) -m trussdesign.studies metrics --scale paper --publish
	$(PY) -m trussdesign.studies cvaeloss --scale default --publish
	$(PY) -m trussdesign.studies cvaeloss --scale paper --variants sum:1 mean:1 --publish
	$(PY) -m trussdesign.studies sizesplit --scale default --cells 120 480 --flips rotate mirror \
	  --publish
	$(MAKE) report

# The README's results tables from results/default, and the ledger's floors: fails naming
# every number below its floor.
report: venv
	$(PY) -m trussdesign.report --floors

# JupyterLab from the project's venv and kernel, with the interactive extra (ipywidgets,
# pyvista's trame backend for rotatable 3D views) and the project's default viewer: a
# notebooks/*.py file opens as a notebook on double-click (jupyter/overrides.json).
LAB_SETTINGS := $(VENV)/share/jupyter/lab/settings
lab: venv
	$(PY) -m pip install -q -c constraints.txt -e ".[jupyter]"
	@mkdir -p $(LAB_SETTINGS) && cp jupyter/overrides.json $(LAB_SETTINGS)/overrides.json
	$(if $(SCALE),TRUSSDESIGN_SCALE=$(SCALE),) $(VENV)/bin/jupyter lab \
	  --ServerApp.contents_manager_class=trussdesign.lab.ContentsManager \
	  $(if $(filter 0,$(shell id -u)),--allow-root,) notebooks/00_quickstart.py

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
