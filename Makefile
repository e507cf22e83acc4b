# impctl — every target works on a fresh machine that has only python3.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/impctl run scenarios/ur10_force_tracking.yaml --out results/ur10_force_tracking

test: $(STAMP)
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check impctl tests benchmarks

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_closed_loop.py

clean:
	rm -rf $(VENV) results build dist *.egg-info
