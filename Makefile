# impctl — every target works on a fresh machine that has only python3.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
KERNEL_STAMP := $(VENV)/.kernel
KERNEL_SOURCES := kernel/pyproject.toml kernel/CMakeLists.txt $(wildcard kernel/src/*.cpp kernel/src/*.hpp)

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

# the optional compiled closed-loop kernel (kernel/, issue #17): C++ built with scikit-build-core and
# nanobind against the venv's own pin wheel (libpinocchio + headers) and cmeel-eigen. impctl never
# needs it: when the compiler (or anything else) fails, the notice says so and every trial runs in
# Python (impctl list reports which).
$(KERNEL_STAMP): $(STAMP) $(KERNEL_SOURCES)
	@echo "[kernel] building the optional compiled closed-loop kernel (C++ against pin's libpinocchio; about 1-2 min of compiling on 2 cores; on failure impctl uses its Python loop)"
	@if $(BIN)/python -m pip install --quiet "scikit-build-core>=0.10" "nanobind>=2.0" "cmeel-eigen>=3.4" && \
	    $(BIN)/python -m pip install --quiet --no-build-isolation --no-deps --force-reinstall ./kernel; then \
	  echo "[kernel] installed: $$($(BIN)/impctl list | grep 'closed-loop kernel')"; \
	else \
	  $(BIN)/python -m pip uninstall --quiet --yes impctl-kernel >/dev/null 2>&1; \
	  echo "note: the compiled kernel did not build; impctl runs its pure-Python loop (same results, slower)"; \
	fi
	@touch $(KERNEL_STAMP)

demo: $(KERNEL_STAMP)
	@echo "running scenarios/ur10_force_tracking.yaml (a few seconds on an idle 2-core machine: learning trials until the exit conditions, plots, viewer) -> results/ur10_force_tracking/"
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
test: $(KERNEL_STAMP) browser
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check impctl tests benchmarks examples
	$(BIN)/mypy

bench: $(KERNEL_STAMP)
	$(BIN)/python benchmarks/bench_closed_loop.py

clean:
	rm -rf $(VENV) results build dist *.egg-info
