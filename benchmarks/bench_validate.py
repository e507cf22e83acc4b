"""How long ``impctl validate`` takes on every bundled scenario, against building it.

Prints per bundled scenario, in one process (OpenBLAS on one thread):
- ``load``: YAML 1.2 reading + schema validation (:func:`impctl.loading.load_document`), ms;
- ``check``: the robot-dependent checks of ``impctl validate`` (:func:`impctl.build.check`), ms;
- ``build``: :func:`impctl.build.build` (what ``impctl run`` does before its first step), ms;
- the ratio build / (load + check).
Medians of ``--repeats`` runs (the first run of each pays for loading the robot's URDF).
Then the wall time of the command ``impctl validate quickstart`` (a fresh interpreter, imports
included). Target (issue #13): validate well under 1 s on every bundled scenario.

Run: ``.venv/bin/python benchmarks/bench_validate.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from impctl.build import build, check  # noqa: E402
from impctl.loading import load_document  # noqa: E402
from impctl.resources import bundled_scenarios  # noqa: E402
from impctl.schema import Scenario  # noqa: E402


def _ms(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times), out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"{'scenario':26s} {'load ms':>8s} {'check ms':>9s} {'build ms':>9s} {'build/validate':>15s}")
    worst = 0.0
    for name, path in bundled_scenarios().items():
        load_ms, doc = _ms(lambda p=path: load_document(p), args.repeats)
        if not isinstance(doc, Scenario):
            print(f"{name:26s} {load_ms:8.2f} {'-':>9s} {'-':>9s}   (identification scenario: impctl identify)")
            worst = max(worst, load_ms)
            continue
        check_ms, _ = _ms(lambda d=doc: check(d), args.repeats)
        build_ms, _ = _ms(lambda d=doc: build(d), 1)
        worst = max(worst, load_ms + check_ms)
        print(f"{name:26s} {load_ms:8.2f} {check_ms:9.2f} {build_ms:9.1f} {build_ms / (load_ms + check_ms):14.1f}x")
    print(f"slowest validate (load + check, in process): {worst:.1f} ms")
    t0 = time.perf_counter()
    cmd = [sys.executable, "-m", "impctl.cli", "validate", "quickstart"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    print(f"`impctl validate quickstart` wall time (fresh interpreter, imports included): {wall:.2f} s, "
          f"exit {proc.returncode}")


if __name__ == "__main__":
    main()
