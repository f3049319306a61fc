# fml — the two commands: `make reproduce` and `make test`. Everything else is a helper.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
SCALE  ?= default
STEPS  ?= 3000
UPGRADE ?= 0
WORKERS ?= auto
XDIST  := $(if $(filter 1,$(WORKERS)),,-n $(WORKERS) --dist loadfile)
export PYTHONHASHSEED := 0

.PHONY: kernel reproduce study test test-fast test-lab browser lint typecheck format lab lock bench clean venv

# (Re)create the venv when it is missing or older than the lock or the package metadata.
$(STAMP): environment.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade "pip>=23"
	$(BIN)/python -m pip install -q -r environment.lock
	$(BIN)/python -m pip install -q --no-deps --no-build-isolation -e .
	$(BIN)/python -m ipykernel install --sys-prefix --name fml --display-name "Python (fml .venv)" >/dev/null
	@touch $(STAMP)

venv: $(STAMP)

## Every notebook through papermill at SCALE (smoke | default | paper); figures/ regenerated.
reproduce: $(STAMP)
	$(BIN)/python -m fml reproduce --scale $(SCALE)

## The small CLI study (random and DFM agents on CartPole and Pendulum).
study: $(STAMP)
	$(BIN)/python -m fml study --steps $(STEPS)

## Unit, contract, golden-episode and notebook tests, one worker per core (pytest-xdist; a test
## file stays on one worker); the 15 slowest are listed at the end. WORKERS=1: in this process.
test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not lab" --durations=15 $(XDIST) $(PYTEST_ARGS)

## The inner loop: everything but the tests marked slow (papermill runs, real runs, Dask).
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow and not lab" --durations=10 $(XDIST) $(PYTEST_ARGS)

## ruff over the whole repository (package, tests, benchmarks, tools, notebooks).
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

## mypy over fml/ (settings in pyproject.toml).
typecheck: $(STAMP)
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

## The project's Jupyter kernel (this .venv), registered inside the venv as "fml".
kernel: $(STAMP)
	$(BIN)/python -m ipykernel install --sys-prefix --name fml --display-name "Python (fml .venv)" >/dev/null

## JupyterLab in a real browser: opens 00_quickstart through the UI, runs it (smoke parameters),
## checks outputs, image and kernel; screenshots in results/lab-test/. Installs Chromium if missing.
test-lab: kernel browser
	$(BIN)/python -m pytest -q -p no:xdist -m lab tests/browser $(PYTEST_ARGS)

## Debian's Chromium for the browser test (apt-get, as root, when it is missing).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing chromium (apt-get)"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq chromium >/dev/null; }

## JupyterLab on the notebooks, with the project's kernel.
lab: kernel
	$(BIN)/jupyter lab --notebook-dir=notebooks

## Regenerate environment.lock from pyproject.toml, keeping every existing pin (UPGRADE=1: all anew).
lock:
	UPGRADE=$(UPGRADE) bash tools/lock.sh $(PYTHON)

bench: $(STAMP)
	$(BIN)/python benchmarks/planning_speed.py

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
