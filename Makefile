# impctl — every target works on a fresh machine that has only python3.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench clean browser gallery

# one-line notices per step: pip runs --quiet, so nothing is silent without them
$(STAMP): pyproject.toml
	@echo "[1/3] creating the virtual environment $(VENV) (a few seconds)"
	$(PYTHON) -m venv $(VENV)
	@echo "[2/3] upgrading pip (about 10 s)"
	$(BIN)/python -m pip install --quiet --upgrade pip
	@echo "[3/3] installing impctl with its dependencies and the dev extra: pinocchio, example-robot-data, numpy, scipy, meshcat, matplotlib, ... (about 2 min the first time, faster from pip's cache)"
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)
	@echo "installed into $(VENV)"

demo: $(STAMP)
	@echo "running scenarios/ur10_force_tracking.yaml (about 30 s on an idle 2-core machine: learning trials, plots, viewer) -> results/ur10_force_tracking/"
	$(BIN)/impctl run scenarios/ur10_force_tracking.yaml --out results/ur10_force_tracking

# Debian's Chromium + ChromeDriver for the real-browser test (installed when missing and root).
browser:
	@if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver; \
	  else echo "note: chromium/chromedriver missing and not root: the browser test will be skipped"; fi; \
	fi

# the README's gallery (docs/gallery/*.png): the real-browser test's scenes, written into docs/ instead
# of a temporary folder (the plain test run never rewrites committed files); about 1 min
gallery: $(STAMP) browser
	IMPCTL_GALLERY_OUT=docs/gallery OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest tests/test_browser.py -k "gallery or quickstart"
	@echo "wrote docs/gallery/*.png"

# single-threaded BLAS: the suite's matrices are small, and threads thrash on 2 cores
test: $(STAMP) browser
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check impctl tests benchmarks examples
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_closed_loop.py

clean:
	rm -rf $(VENV) results build dist *.egg-info
