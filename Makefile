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

# Mutation testing, two kinds, each printing its score and its survivors:
# tools/mutants.py, the curated semantic mutations of the core (the numba kernels
# included), each run against its tests, recompiling only the kernels it can reach;
# tools/generated_mutants.py, mutmut's generated mutants of the Python modules, one
# module (shard) at a time against its own tests, resumed where it stopped while the
# sources and tests are unchanged (work folders in out/mutmut/). Slow (minutes per
# kernel mutant, minutes per module), so not part of `make test`; both run under
# nice -n 15. Extra arguments: `make mutants MUTANTS_ARGS=--check` (seconds: every
# curated snippet still applies), `MUTANTS_ARGS="--only NAME..."`,
# `GENERATED_MODULES="reachability scenario"` (the shards; `--list` names them all),
# `make mutants-generated` for the generated ones alone, `make mutants-report` for the
# scores of the shards already run.
MUTANTS_ARGS ?=
GENERATED_MODULES ?= reachability scenario
.PHONY: mutants-generated mutants-report
mutants: $(STAMP)
	nice -n 15 $(BIN)/python tools/mutants.py $(MUTANTS_ARGS)
	nice -n 15 $(BIN)/python tools/generated_mutants.py $(GENERATED_MODULES)

mutants-generated: $(STAMP)
	nice -n 15 $(BIN)/python tools/generated_mutants.py $(GENERATED_MODULES)

mutants-report: $(STAMP)
	$(BIN)/python tools/generated_mutants.py --report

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
