# The set-up is a stamp file: it is redone only when pyproject.toml changes.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast lint format stamps figures bench vamp clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/python demos/demo.py --out out/demo

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check wosmanip tests demos
	$(BIN)/ruff format --check wosmanip tests demos

format: $(STAMP)
	$(BIN)/ruff format wosmanip tests demos
	$(BIN)/ruff check --fix wosmanip tests demos

# numba caches a compiled function by its own file: each compiled module stamps the compiled
# sources it imports, so that editing one rebuilds its dependents (tests/compiled_stamps.py).
stamps: $(STAMP)
	$(BIN)/python -m tests.compiled_stamps

figures: $(STAMP)
	$(BIN)/wosmanip figures

bench: $(STAMP)
	$(BIN)/wosmanip bench engine --json out/engine.json

# VAMP (vamp-planner 0.6.4) as an optional baseline of `wosmanip bench mbm --planners vamp`: built
# offline from its sdist into the venv, 15-30 min on 2 cores. CI does not need it.
vamp: $(STAMP)
	../shared/tools/install-vamp.sh $(BIN)/python

clean:
	rm -rf out .pytest_cache
