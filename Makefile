# One place for every check. `make reproduce` is the main job, `make test` the whole test suite
# (what CI runs through .ci/run). Both set up what they need on a fresh machine.

VENV := .venv
PY := $(VENV)/bin/python
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)

.PHONY: all setup setup-test reproduce test test-rust test-python chromium bench fmt lint

all: test

$(PY):
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

# The package, built from the Rust core with maturin (editable: Python edits are live).
setup: $(PY)
	$(PY) -m pip install -q -e .

# The package with the test tools (pytest, hypothesis, playwright, dask).
setup-test: $(PY)
	$(PY) -m pip install -q -e ".[test]"

# Debian's chromium for the browser tests (root, as on CI); nothing to do when it is there.
chromium:
	@if [ ! -x /usr/bin/chromium ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "chromium is missing: run 'sudo apt-get install chromium'"; exit 1; fi; \
	fi

reproduce: setup
	shelfrelay reproduce --out out/reproduce

test: setup-test chromium test-rust test-python

test-rust:
	cargo test --quiet

test-python:
	$(PY) -m pytest -q

bench: setup
	shelfrelay bench

fmt:
	cargo fmt --all
