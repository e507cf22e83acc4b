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


_DRAWN: list = []  # a worker's last figure: cleared when it starts the next one, not before it reports


def _render_one(index: int) -> str | None:
    from .viz.plots import save_figure

    while _DRAWN:  # memory stays at one figure; clearing (0.08 s for metrics_per_trial.png) waits
        _DRAWN.pop().clear()
    name, make = _JOB["makers"][index]
    fig = make()
    if fig is None:
        return None
    path = save_figure(fig, Path(_JOB["out_dir"]) / name)
    _DRAWN.append(fig)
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
                 workers: int | None = None, skip: Iterable[str] = ()):
        from .viz.plots import figure_makers

        self.out_dir = Path(out_dir)
        skip = set(skip)  # file names written elsewhere (figures drawn early by an OutputWorker)
        self.makers = [(name, make) for name, make in figure_makers(summary, trajectories, trials, overview)
                       if name not in skip]  # checks inputs
        self.progress = progress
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
            from .viz.plots import write_figures

            return write_figures(self.out_dir, self.makers, progress=self.progress)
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


# --------------------------------------------------------------------------------------------
# a learning run's outputs, prepared while its trials run
# --------------------------------------------------------------------------------------------

def _cores() -> int:
    import os

    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def may_fork_worker() -> bool:
    """Whether this process may fork an :class:`OutputWorker`: fork is available, this is a
    single-threaded process that is not itself a worker of a process pool (a sweep's), and the
    machine has more than one core (the same rule as :func:`parallel_workers`)."""
    import multiprocessing
    import threading

    if "fork" not in multiprocessing.get_all_start_methods():
        return False
    if threading.active_count() > 1 or multiprocessing.parent_process() is not None:
        return False
    return _cores() >= 2


class OutputError(ImpctlError):
    """Writing an output failed in the :class:`OutputWorker` (the message names what and why)."""



def viewer_page(out_dir: Path, robot, resolved: dict, tool_position0_m, title: str, summary: dict,
                trajectories: dict[str, Trajectory]) -> Path:
    """Write ``viewer.html`` of a run: the trials the viewer shows (first, best, last)."""
    from .viewing import environment_for_viewer, trial_labels, viewer_trials
    from .viz.viewer import write_viewer_html  # meshcat: imported only when a page is written

    shown = viewer_trials(summary, trajectories)
    return Path(write_viewer_html(Path(out_dir) / "viewer.html", robot, shown,
                                  environment=environment_for_viewer(resolved, tool_position0_m),
                                  title=title, labels=trial_labels(summary, shown)))


def _prepare(plots: bool, viewer: bool, robot=None) -> None:
    """Import what the outputs need (about 0.35 s for matplotlib, 0.4 s for the viewer's meshcat,
    pyzmq, IPython and pinocchio's visualiser) and prepare the robot's part of the viewer page
    (its meshes: 1.4 s for the UR10)."""
    import warnings

    if plots:
        import matplotlib.backends.backend_agg  # noqa: F401
        import matplotlib.figure  # noqa: F401

        from .viz import plots as _plots  # noqa: F401
    if viewer:
        with warnings.catch_warnings():  # meshcat's server module imports a deprecated pyzmq ioloop
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat.geometry  # noqa: F401
            import pinocchio.visualize  # noqa: F401
            import umsgpack  # noqa: F401

            from .viz import viewer as _viewer

        if robot is not None:
            try:
                _viewer.prepare_robot(robot)
            except Exception:  # noqa: BLE001 - the page at the end does it again and reports the error
                pass


def _serve(conn, other, job: dict) -> None:
    """The :class:`OutputWorker` process: prepare, then serve the run's messages (see there)."""
    import os
    import signal
    import threading
    import traceback

    for sig in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if sig is not None:  # the run decides (a stopped run still writes its outputs); it kills us
            signal.signal(sig, signal.SIG_IGN)
    other.close()  # the run's end: when the run dies, recv() sees EOF and this process ends
    lock = threading.Lock()  # progress comes from the figure pool's result thread too

    def send(*msg) -> None:
        with lock:
            conn.send(msg)

    out_dir = Path(job["out_dir"])
    early: dict[str, bytes] = {}  # file name -> PNG, figures drawn before the run ended
    trajectories: dict[str, Trajectory] = {}
    try:
        _prepare(job["plots"], job["viewer"], job["robot"])
        while True:
            try:
                msg = conn.recv()
            except EOFError:
                return  # the run ended without asking for outputs (it failed or was killed)
            if msg[0] == "trial":  # a finished trial whose per-trial figures can be drawn now
                _draw_early(job, msg[1], msg[2], early)
            elif msg[0] == "trajectory":
                trajectories[msg[1]] = msg[2]
            elif msg[0] == "finish":
                summary = msg[1]
                written = _finish(out_dir, job, summary, trajectories, early, send)
                send("done", [str(p) for p in written])
                return
    except BaseException as exc:  # noqa: BLE001 - every failure goes back to the run
        try:
            send("error", type(exc).__name__, str(exc), isinstance(exc, ImpctlError), traceback.format_exc())
        except OSError:
            pass
    finally:
        conn.close()
        os._exit(0)  # no atexit handlers or inherited finalizers of the run in this process


def _draw_early(job: dict, key: str, traj: Trajectory, early: dict[str, bytes]) -> None:
    """The per-trial figures of a finished trial, as PNG in memory (they use the trajectory and the
    resolved scenario only). A figure that fails here is left to the end, where it is drawn again
    and its error reported."""
    from .viz.plots import figure_makers, png_bytes

    stub = {"scenario": job["resolved"], "metrics": {}, "trials": []}
    drawn: dict[str, bytes] = {}
    try:
        for name, make in figure_makers(stub, {key: traj}, trials=[key], overview=False):
            fig = make()
            if fig is not None:
                drawn[name] = png_bytes(fig)
                fig.clear()
    except Exception:  # noqa: BLE001 - reported when the end draws it again
        return
    early.update(drawn)


def _finish(out_dir: Path, job: dict, summary: dict, trajectories: dict[str, Trajectory],
            early: dict[str, bytes], send) -> list[Path]:
    """At the end of the run: the figures in forked workers while this process writes viewer.html."""
    from .trajectory import atomic_write_bytes

    writer = None
    names: list[str] = []
    if job["plots"]:
        from .viz.plots import figure_makers

        names = [name for name, _ in figure_makers(summary, trajectories)]
        n = len(names)
        done = {"n": 0}

        def progress(_i, _n, name):
            done["n"] += 1
            send("progress", f"plot {done['n']}/{n} {name}")

        reuse = [name for name in names if name in early]
        todo = n - len(reuse)
        writer = PlotWriter(out_dir, summary, trajectories, progress, skip=set(reuse),
                            workers=min(_cores(), todo, 4) if todo > 1 else 0)
        writer.start()
    try:
        paths: dict[str, Path] = {}
        for name in names:
            if name in early:
                paths[name] = out_dir / name
                atomic_write_bytes(paths[name], early[name])
                done["n"] += 1
                send("progress", f"plot {done['n']}/{len(names)} {name}")
        viewer = None
        if job["viewer"]:
            send("progress", "viewer.html")
            viewer = viewer_page(out_dir, job["robot"], job["resolved"], job["tool_position0_m"], job["title"],
                                 summary, trajectories)
        if writer is not None:
            paths.update({p.name: p for p in writer.wait()})
    except BaseException:
        if writer is not None:
            writer.cancel()
        raise
    written = [paths[name] for name in names if name in paths]
    return written + ([viewer] if viewer is not None else [])


class OutputWorker:
    """A process, forked when a learning run starts, that writes the run's figures and viewer.html.

    While the trials run (on the other core) it imports matplotlib and the viewer's libraries
    (meshcat, pinocchio's visualiser), which the run no longer waits for, and it draws the first
    trial's per-trial figures as soon as that trial is done (:meth:`trial`; kept in memory and
    written at the end when that trial is still one of the first, best and last). At the end
    (:meth:`finish`) it gets the summary and the kept trajectories, one message each (no second
    copy of them all in the run's process), renders the remaining figures in workers forked from
    it (:class:`PlotWriter`, matplotlib already imported) and writes viewer.html meanwhile, while
    the run's process writes trajectory.npz; :meth:`wait` shows its progress and returns the paths.

    Every file is written atomically into the run's folder, which the run holds locked and
    records in its manifest. A failure in the worker is raised by :meth:`wait` in the run
    (:class:`OutputError`, an :class:`ImpctlError`'s message unchanged); a worker that died says so
    with its exit code. The worker ignores the run's signals: the run decides, and :meth:`cancel`
    kills it (the files it finished stay).
    """

    def __init__(self, out_dir: Path, *, plots: bool, viewer: bool, robot=None, resolved: dict | None = None,
                 tool_position0_m=None, title: str = ""):
        import multiprocessing

        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe(duplex=True)
        job = {"out_dir": str(out_dir), "plots": plots, "viewer": viewer, "robot": robot,
               "resolved": resolved or {}, "tool_position0_m": tool_position0_m, "title": title}
        # not a daemon: it forks the figure workers itself; it ends on EOF when the run dies
        self._proc = ctx.Process(target=_serve, args=(child, self._conn, job), name="impctl-outputs", daemon=False)
        self._proc.start()
        child.close()
        self.plots = plots
        self._finished = False

    def _send(self, *msg) -> None:
        try:
            self._conn.send(msg)
        except (BrokenPipeError, ConnectionResetError, EOFError):
            self._raise_dead()

    def trial(self, key: str, traj: Trajectory) -> None:
        """Trial ``key`` is done: draw its per-trial figures now."""
        if self.plots:
            self._send("trial", key, traj)

    def finish(self, summary: dict, trajectories: dict[str, Trajectory]) -> None:
        """The run is done: write its figures and viewer.html (returns at once; :meth:`wait`)."""
        for key, traj in trajectories.items():
            self._send("trajectory", key, traj)
        self._send("finish", summary)
        self._finished = True

    def wait(self, progress: Callable[[str], None] | None = None) -> list[Path]:
        """The paths written (figures in file order, then viewer.html); shows the worker's progress."""
        try:
            while True:
                try:
                    msg = self._conn.recv()
                except (EOFError, ConnectionResetError):
                    self._raise_dead()
                if msg[0] == "progress":
                    if progress is not None:
                        progress(msg[1])
                elif msg[0] == "done":
                    self.close()
                    return [Path(p) for p in msg[1]]
                elif msg[0] == "error":
                    self.close()
                    _, kind, text, is_input_error, tb = msg
                    if is_input_error:
                        raise OutputError(text)
                    raise OutputError(f"writing the outputs failed in the output worker: {kind}: {text}\n{tb}")
        except BaseException:
            self.cancel()  # e.g. a second Ctrl-C: the files the worker finished stay
            raise

    def _raise_dead(self):
        try:  # the worker's last word, when it failed before it ended
            while self._conn.poll():
                msg = self._conn.recv()
                if msg[0] == "error":
                    self.close()
                    raise OutputError(f"writing the outputs failed in the output worker: {msg[1]}: {msg[2]}")
        except (EOFError, OSError):
            pass
        self._proc.join(timeout=5.0)
        code = self._proc.exitcode
        self.close()
        raise OutputError(f"the output worker (figures, viewer.html) ended before writing them "
                          f"(exit code {code}); run again, or write the figures with: impctl plot DIR")

    def cancel(self) -> None:
        """Stop the worker (the run failed or was aborted); what it finished stays."""
        if self._proc.is_alive():
            self._proc.kill()
        self.close()

    def close(self) -> None:
        self._conn.close()
        self._proc.join(timeout=30.0)  # it ends right after its last message
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join()
