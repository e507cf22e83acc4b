"""Start-up wall times of the commands a user waits for first (issue #17).

Prints, for each command, the median (and minimum) wall time of several fresh subprocess runs,
measured in interleaved rounds in this one run beside the reference ``python -c 'import
pinocchio'``, so a loaded machine slows every figure alike and the ratios stay comparable:

- ``python -c 'import impctl'``
- ``impctl --help``
- ``impctl list``
- ``impctl validate quickstart``

and whether the targets hold: ``import impctl`` ≤ 0.3 s and ``impctl --help`` ≤ 0.35 s
(medians, wall time in seconds, including the interpreter's own start-up, which the bare
``python -c pass`` row shows), and ``python -X importtime -c 'import impctl'`` (the import alone)
beside the same for pinocchio.

Run: ``.venv/bin/python benchmarks/bench_startup.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGETS_S = {"import impctl": 0.30, "impctl --help": 0.35}


def _commands() -> dict[str, list[str]]:
    py = sys.executable
    # the installed console script next to this interpreter (what a user types); without it,
    # the same entry point through this interpreter
    script = Path(py).parent / "impctl"
    cli = [str(script)] if script.exists() else [py, "-c", "import sys; from impctl.cli import main; sys.exit(main())"]
    return {
        "python (bare interpreter)": [py, "-c", "pass"],
        "import pinocchio": [py, "-c", "import pinocchio"],
        "import impctl": [py, "-c", "import impctl"],
        "impctl --help": cli + ["--help"],
        "impctl list": cli + ["list"],
        "impctl validate quickstart": cli + ["validate", "quickstart"],
    }


def _time_once(argv: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env,
                          cwd=Path(__file__).resolve().parents[1])
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} exited {proc.returncode}: {proc.stderr.decode()[-400:]}")
    return elapsed


def _importtime_s(module: str, env: dict[str, str]) -> float:
    """Cumulative import time of ``module`` reported by ``python -X importtime`` (s)."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-c", f"import {module}"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, text=True, check=True)
    for line in proc.stderr.splitlines():
        parts = [p.strip() for p in line.split("|")]
        if len(parts) == 3 and parts[2] == module:
            return int(parts[1]) * 1e-6
    raise SystemExit(f"-X importtime reported no line for {module}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=7,
                        help="interleaved rounds; each command runs once per round (default 7)")
    args = parser.parse_args(argv)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONDONTWRITEBYTECODE="0")
    commands = _commands()
    for cmd in commands.values():  # warm the OS file cache and the .pyc files once
        _time_once(cmd, env)
    times: dict[str, list[float]] = {name: [] for name in commands}
    imports: dict[str, list[float]] = {"pinocchio": [], "impctl": []}
    for r in range(args.repeats):
        for name, cmd in commands.items():
            times[name].append(_time_once(cmd, env))
        for module in imports:
            imports[module].append(_importtime_s(module, env))
        print(f"  round {r + 1}/{args.repeats} done", file=sys.stderr, flush=True)
    pin_med = statistics.median(times["import pinocchio"])
    print(f"start-up wall times, {args.repeats} interleaved rounds (s; ratio = median / median of "
          "'import pinocchio' in this run)")
    bare_med = statistics.median(times["python (bare interpreter)"])
    print(f"{'command':32s} {'median':>8s} {'min':>8s} {'ratio':>7s} {'-bare':>7s}  target")
    all_met = True
    for name, ts in times.items():
        med = statistics.median(ts)
        target = TARGETS_S.get(name)
        verdict = ""
        if target is not None:
            met = med <= target
            all_met &= met
            verdict = f"≤ {target:.2f} s: {'met' if met else 'NOT met'}"
        print(f"{name:32s} {med:8.3f} {min(ts):8.3f} {med / pin_med:7.2f} {med - bare_med:7.3f}  {verdict}")
    imp_pin = statistics.median(imports["pinocchio"])
    imp_med = statistics.median(imports["impctl"])
    imp_met = imp_med <= TARGETS_S["import impctl"]
    all_met &= imp_met
    print(f"python -X importtime, cumulative: import pinocchio {imp_pin:.3f} s, import impctl "
          f"{imp_med:.3f} s (ratio {imp_med / imp_pin:.2f}; ≤ {TARGETS_S['import impctl']:.2f} s: "
          f"{'met' if imp_met else 'NOT met'})")
    print("('-bare': median minus the bare interpreter's median, i.e. what the command adds to "
          "python's own start-up, which includes the pin wheel's cmeel.pth)")
    print("targets: " + ("all met" if all_met else "NOT all met")
          + " (wall times on a shared machine: compare the ratios across runs)")
    return 0 if all_met else 1


if __name__ == "__main__":
    raise SystemExit(main())
