# Fresh machine: `make campaign` (main job) or `make test` (the whole suite).
# Both create .venv, install the exact versions of requirements.lock, then NavLoop itself
# (no dependency resolution at install time), and build the FMUs and the SSP.
# `make lock` re-resolves pyproject.toml's dependencies in a scratch venv and rewrites the lock.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
PIP_VERSION := 26.3.1

.PHONY: setup build campaign test test-fast bench lock clean

$(STAMP): pyproject.toml requirements.lock
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet pip==$(PIP_VERSION)
	@echo "installing exact versions from requirements.lock into $(VENV) (~1 min, quiet)..."
	$(BIN)/python -m pip install --quiet --require-virtualenv -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps -e .
	touch $(STAMP)

setup: $(STAMP)

build: setup
	$(BIN)/navloop build

campaign: build
	$(BIN)/navloop campaign --out results/campaign

# two workers, one test file each at a time (files keep their module-level caches)
test: build
	$(BIN)/python -m pytest -q -n 2 --dist loadfile

test-fast: build
	$(BIN)/python -m pytest -q -n 2 --dist loadfile -m "not slow"

bench: build
	$(BIN)/python benchmarks/run_benchmarks.py

# Refresh the lock: resolve the newest versions pyproject.toml allows, with the test extra.
lock:
	rm -rf build/lock-venv
	$(PYTHON) -m venv build/lock-venv
	build/lock-venv/bin/python -m pip install --quiet pip==$(PIP_VERSION)
	build/lock-venv/bin/python -m pip install --quiet '.[test]'
	( echo "# Exact versions for NavLoop and its test extra ($(PYTHON)); made by 'make lock' on $$(date -u +%Y-%m-%d)."; \
	  echo "# The Makefile installs these with pip, then NavLoop with --no-deps."; \
	  build/lock-venv/bin/python -m pip freeze --exclude-editable | grep -v -i '^navloop' ) > requirements.lock
	rm -rf build/lock-venv

clean:
	rm -rf build results
