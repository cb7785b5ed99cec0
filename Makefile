# Two commands on a fresh machine: `make demo` and `make test` (README.md).
# Every target first makes sure .venv exists and holds the project (editable) with what
# that target needs: `demo` the runtime dependencies only, `test` / `lint` / `bench` /
# `mutants` the test and dev extras too, `docs` the docs extra. Each install reruns only
# when pyproject.toml changes.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# one stamp per set of extras installed
RUNTIME := $(VENV)/.drake-snake-runtime
STAMP := $(VENV)/.drake-snake-installed
DOCS_STAMP := $(VENV)/.drake-snake-docs

.PHONY: demo test bench lint clean venv browser mutants docs

demo: $(RUNTIME)
	$(BIN)/drake-snake demo

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/drake-snake bench --out docs/bench

# The demo's HTML replay in headless chromium (tests/test_browser.py); `make test`
# runs it too. Needs Debian's chromium: .ci/run installs it.
browser: $(STAMP)
	$(BIN)/python -m pytest -q tests/test_browser.py

# Mutation testing (tools/mutants.py): each curated mutation of the core run against
# its tests, recompiling only the kernels it can reach; prints the kill ratio and the
# survivors. Slow (minutes per kernel mutant), so not part of `make test`. Extra
# arguments: `make mutants MUTANTS_ARGS=--check` (seconds: every snippet still applies),
# `MUTANTS_ARGS="--only NAME..."`.
MUTANTS_ARGS ?=
mutants: $(STAMP)
	nice -n 5 $(BIN)/python tools/mutants.py $(MUTANTS_ARGS)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# The API reference (Sphinx, docs/conf.py) in docs/_build/html; any warning fails it.
docs: $(DOCS_STAMP)
	$(BIN)/python -m sphinx -b html -W --keep-going -q docs docs/_build/html
	@echo "wrote docs/_build/html/index.html"

venv: $(STAMP)

# An existing .venv (e.g. made by hand) is reused; only the install step runs.
$(RUNTIME): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e .
	touch $@

$(STAMP): $(RUNTIME)
	$(BIN)/python -m pip install -e ".[test,dev]"
	touch $@

$(DOCS_STAMP): $(RUNTIME)
	$(BIN)/python -m pip install -e ".[docs]"
	touch $@

# Build and test artefacts; .venv stays (remove it by hand to start from scratch).
clean:
	rm -rf build dist *.egg-info .pytest_cache .ruff_cache out docs/_build
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +
