# fml — the two commands: `make reproduce` and `make test`. Everything else is a helper.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
SCALE  ?= default
STEPS  ?= 3000
export PYTHONHASHSEED := 0
export MPLBACKEND := Agg

.PHONY: reproduce study test lint format lab lock bench clean venv

# (Re)create the venv when it is missing or older than the lock or the package metadata.
$(STAMP): environment.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade "pip>=23"
	$(BIN)/python -m pip install -q -r environment.lock
	$(BIN)/python -m pip install -q --no-deps --no-build-isolation -e .
	@touch $(STAMP)

venv: $(STAMP)

## Every notebook through papermill at SCALE (smoke | default | paper); figures/ regenerated.
reproduce: $(STAMP)
	$(BIN)/python -m fml reproduce --scale $(SCALE)

## The small CLI study (random and DFM agents on CartPole and Pendulum).
study: $(STAMP)
	$(BIN)/python -m fml study --steps $(STEPS)

## Unit, contract and notebook tests.
test: $(STAMP)
	$(BIN)/python -m pytest -q $(PYTEST_ARGS)

lint: $(STAMP)
	$(BIN)/ruff check fml tests benchmarks
	$(BIN)/ruff format --check fml tests benchmarks

format: $(STAMP)
	$(BIN)/ruff format fml tests benchmarks
	$(BIN)/ruff check --fix fml tests benchmarks

## JupyterLab on the notebooks.
lab: $(STAMP)
	$(BIN)/jupyter lab --notebook-dir=notebooks

## Regenerate environment.lock from pyproject.toml (see README).
lock:
	bash tools/lock.sh $(PYTHON)

bench: $(STAMP)
	$(BIN)/python benchmarks/planning_speed.py

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
