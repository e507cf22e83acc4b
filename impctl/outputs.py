"""What a run writes and when: the trials that get per-trial figures, and ``impctl plot``.

A run writes by default what a user looks at: the overview figures (every kept trial overlaid,
the per-trial metrics) and the per-trial figures of the trials the viewer shows (the first,
best and last of a learning run). The per-trial figures of any other kept trial are written on
demand from the results folder (:func:`plot_results`, ``impctl plot DIR --trials 1,5,last``).

This module imports neither matplotlib nor pinocchio at import time (``impctl plot`` needs no
robot model).
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from .exceptions import ImpctlError
from .trajectory import Trajectory, load_trajectories

TRIAL_WORDS = ("first", "best", "last")
"""Names accepted in a trial selection besides trial numbers and ``all``."""


def _trial_k(key: str) -> int | None:
    if key.startswith("trial_") and key[6:].isdigit():
        return int(key[6:])
    return None


def _named_trials(summary: dict) -> dict[str, int | None]:
    """``{"first": k, "best": k, "last": k}`` of a learning run's summary (None when unknown)."""
    records = [r for r in (summary.get("trials") or []) if isinstance(r, dict) and isinstance(r.get("k"), int)]
    best = (summary.get("metrics") or {}).get("best_trial")
    return {
        "first": records[0]["k"] if records else None,
        "best": best if isinstance(best, int) and not isinstance(best, bool) else None,
        "last": records[-1]["k"] if records else None,
    }


def shown_trial_keys(summary: dict, keys: Iterable[str]) -> list[str]:
    """The keys (of ``keys``, e.g. ``"trial_007"``) of the trials the viewer shows and the run
    draws per-trial figures for: the first, best and last of a learning run; every key of a
    single run (``""``). Falls back to every key when none of the three was kept."""
    keys = list(keys)
    if not summary.get("trials"):
        return keys
    wanted = {k for k in _named_trials(summary).values() if k is not None}
    chosen = [key for key in keys if _trial_k(key) in wanted]
    return chosen or keys


def select_trials(summary: dict, keys: Iterable[str], spec: str) -> list[str]:
    """The trajectory keys named by ``spec`` (``impctl plot --trials``), in trial order.

    ``spec``: comma-separated trial numbers and the words ``first``, ``best``, ``last``
    (e.g. ``1,5,last``), or ``all`` (every kept trial). Raises :class:`ImpctlError` naming the
    bad entry and what is accepted, or the trials that were not kept.
    """
    keys = list(keys)
    accepted = "trial numbers (1, 2, ...), first, best, last, or all, comma-separated (e.g. 1,5,last)"
    if not isinstance(spec, str) or not spec.strip():
        raise ImpctlError(f"--trials: empty selection; accepted: {accepted}")
    tokens = [t.strip().lower() for t in spec.split(",")]
    if any(not t for t in tokens):
        raise ImpctlError(f"--trials {spec!r}: an empty entry between commas; accepted: {accepted}")
    by_k = {k: key for key in keys if (k := _trial_k(key)) is not None}
    if not summary.get("trials") or not by_k:  # a single run: one trajectory, no trials
        if tokens == ["all"]:
            return keys
        raise ImpctlError(f"--trials {spec!r}: this results folder holds a single run (no trials); "
                          "omit --trials or use --trials all")
    if "all" in tokens:
        if len(tokens) > 1:
            raise ImpctlError(f"--trials {spec!r}: 'all' cannot be combined with other entries")
        return [by_k[k] for k in sorted(by_k)]
    named = _named_trials(summary)
    run_ks = [r["k"] for r in summary["trials"] if isinstance(r, dict) and isinstance(r.get("k"), int)]
    wanted: list[int] = []
    for tok in tokens:
        if tok in TRIAL_WORDS:
            k = named[tok]
            if k is None:
                raise ImpctlError(f"--trials {spec!r}: the run has no {tok} trial (no trial was ok)"
                                  if tok == "best" else f"--trials {spec!r}: the run has no {tok} trial")
        elif tok.isdigit() and int(tok) >= 1:
            k = int(tok)
        else:
            raise ImpctlError(f"--trials {spec!r}: {tok!r} is not a trial; accepted: {accepted}")
        if k not in wanted:
            wanted.append(k)
    not_run = [k for k in wanted if k not in run_ks]
    if not_run:
        span = f"trials {min(run_ks)}-{max(run_ks)}" if run_ks else "no trials"
        raise ImpctlError(f"--trials {spec!r}: trial {', '.join(map(str, not_run))} was not run "
                          f"(the run has {span})")
    missing = [k for k in wanted if k not in by_k]
    if missing:
        raise ImpctlError(
            f"--trials {spec!r}: trial {', '.join(map(str, missing))} was not kept in trajectory.npz "
            f"(kept: {', '.join(map(str, sorted(by_k)))}); run with --set learner.keep_trials=all to keep every trial")
    return [by_k[k] for k in sorted(wanted)]


def load_results(results_dir: Path) -> tuple[dict, dict[str, Trajectory]]:
    """``(summary, trajectories)`` of a results folder written by ``impctl run``.

    Raises :class:`ImpctlError` when it is not one (no folder, no summary.json or
    trajectory.npz, invalid JSON).
    """
    results_dir = Path(results_dir)
    if not results_dir.is_dir():
        raise ImpctlError(f"{results_dir} is not a results directory: no such folder "
                          "(write one with: impctl run SCENARIO --out DIR)")
    summary_path, traj_path = results_dir / "summary.json", results_dir / "trajectory.npz"
    for path in (summary_path, traj_path):
        if not path.is_file():
            raise ImpctlError(f"{results_dir} is not a results directory: {path.name} is missing "
                              "(write one with: impctl run SCENARIO --out DIR)")
    try:
        summary = json.loads(summary_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ImpctlError(f"{summary_path}: not valid JSON ({exc})") from None
    if not isinstance(summary, dict) or "scenario" not in summary:
        raise ImpctlError(f"{summary_path}: not the summary of an impctl run (no 'scenario' key)")
    try:
        trajectories = load_trajectories(traj_path)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise ImpctlError(f"{traj_path}: not a trajectory file written by impctl run ({exc})") from None
    return summary, trajectories


def plot_results(results_dir: Path, trials: str | None = None,
                 progress: Callable[[int, int, str], None] | None = None) -> list[Path]:
    """Write figures of a results folder (``impctl plot``); returns the paths written.

    ``trials`` None: every figure the run writes by default (overview figures and the per-trial
    figures of the first, best and last trials). Otherwise a selection as in
    :func:`select_trials` (``"1,5,last"``, ``"all"``): only the per-trial figures of those trials.
    The folder is locked against a concurrent run and the files are added to its manifest
    (:class:`impctl.rundir.RunDirectory`, ``adding=True``); nothing else in it is touched.
    """
    from .rundir import RUN_OUTPUTS, RunDirectory

    results_dir = Path(results_dir)
    load_results(results_dir)  # refuse a non-results folder before taking its lock
    with RunDirectory(results_dir, outputs=RUN_OUTPUTS, adding=True) as rundir:
        summary, trajectories = load_results(results_dir)  # again under the lock: a finished run
        if trials is None:
            writer = PlotWriter(results_dir, summary, trajectories, progress)
        else:
            keys = select_trials(summary, trajectories, trials)
            writer = PlotWriter(results_dir, summary, trajectories, progress, trials=keys, overview=False)
        written = writer.start().wait()
        rundir.record(*written)
    return written


# --------------------------------------------------------------------------------------------
# writing figures in worker processes
# --------------------------------------------------------------------------------------------

_JOB: dict = {}  # what forked workers render: set before the pool forks, read by _render_one


def parallel_workers(n_figures: int) -> int:
    """How many worker processes may render ``n_figures`` figures: 0 (render here) unless this
    is a single-threaded process that may fork (the CLI; never a worker of a process pool, e.g. a
    sweep's, which would multiply the processes, nor a process with other threads, e.g. a
    Jupyter kernel, where fork is unsafe) on a machine with more than one core; then up to one
    per core (at most 4)."""
    import multiprocessing
    import os
    import threading

    if n_figures < 2 or "fork" not in multiprocessing.get_all_start_methods():
        return 0
    if threading.active_count() > 1 or multiprocessing.parent_process() is not None:
        return 0  # threads (fork is unsafe), or a worker of a pool already (a sweep's): no more processes
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return 0 if cores < 2 else min(cores, n_figures, 4)


def _worker_init() -> None:
    import signal

    # the parent decides on Ctrl-C (it terminates the pool); SIGTERM (Pool.terminate) must end
    # the worker, not reach a handler inherited from the run
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "SIGHUP"):
        signal.signal(signal.SIGHUP, signal.SIG_IGN)


def _render_one(index: int) -> str | None:
    from .viz.plots import save_figure

    name, make = _JOB["makers"][index]
    fig = make()
    if fig is None:
        return None
    path = save_figure(fig, Path(_JOB["out_dir"]) / name)
    fig.clear()
    return str(path)


class PlotWriter:
    """Write a run's figures, in worker processes when :func:`parallel_workers` allows it, while
    the caller writes its other outputs (``start()``, then ``wait()`` for the paths).

    Each figure is built, saved and dropped in one worker (forked: the trajectories are shared,
    not copied or pickled), so memory does not grow with the number of figures. Without workers,
    ``wait()`` writes the figures here, one at a time (:func:`impctl.viz.plots.write_plots`).
    ``progress(i, n, name)``: before figure i of n is built (here) or after it is written (workers).
    """

    def __init__(self, out_dir: Path, summary: dict, trajectories: dict[str, Trajectory],
                 progress: Callable[[int, int, str], None] | None = None, trials=None, overview: bool = True,
                 workers: int | None = None):
        from .viz.plots import figure_makers

        self.out_dir = Path(out_dir)
        self.makers = list(figure_makers(summary, trajectories, trials, overview))  # checks inputs
        self.progress = progress
        self.args = (summary, trajectories, trials, overview)
        self.workers = parallel_workers(len(self.makers)) if workers is None else workers
        self._pool: Any = None  # a multiprocessing Pool while the workers render
        self._results: list = []

    def start(self) -> PlotWriter:
        if self.workers < 1:
            return self
        import multiprocessing

        import matplotlib.backends.backend_agg  # noqa: F401  imported once here, before the fork
        import matplotlib.figure  # noqa: F401

        self.out_dir.mkdir(parents=True, exist_ok=True)
        _JOB.update(makers=self.makers, out_dir=str(self.out_dir))
        try:
            self._pool = multiprocessing.get_context("fork").Pool(self.workers, initializer=_worker_init)
        finally:
            _JOB.clear()  # the workers have their copy
        done = {"n": 0}
        n = len(self.makers)

        def finished(path, name):
            done["n"] += 1
            if self.progress is not None:
                self.progress(done["n"], n, name)

        # the costliest first (the overview figures draw every kept trial), so no worker waits last
        for index in sorted(range(n), key=lambda i: not self.makers[i][0].startswith(("tracking", "metrics"))):
            name = self.makers[index][0]
            self._results.append((index, self._pool.apply_async(
                _render_one, (index,), callback=lambda path, name=name: finished(path, name))))
        self._pool.close()
        return self

    def cancel(self) -> None:
        """Stop the workers (the caller failed; the figures are not needed)."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def wait(self) -> list[Path]:
        """The paths written, in figure order; raises what a worker raised."""
        if self._pool is None:
            from .viz.plots import write_plots

            summary, trajectories, trials, overview = self.args
            return list(write_plots(self.out_dir, summary, trajectories, progress=self.progress,
                                    trials=trials, overview=overview))
        try:
            paths = {index: result.get() for index, result in self._results}
            self._pool.join()
        except BaseException:
            self._pool.terminate()
            self._pool.join()
            raise
        finally:
            self._pool = None
        return [Path(paths[i]) for i in sorted(paths) if paths[i] is not None]
