"""``impctl`` command line: run | validate | schema | list | view | plot | identify | sweep | atlas.

Exit codes: 0 the run's status is ``ok`` (or ``stopped`` by a signal); 1 it ran and did not succeed
(``degraded``, ``not_converged``, ``diverged``, ``failed``; see :mod:`impctl.outcome`); 2 it
could not run: bad input exits with one clear message on stderr (no traceback).

Signals: SIGINT (Ctrl-C), SIGTERM and SIGHUP during ``impctl run`` end the current trial at the
next control step; what was simulated (the finished trials of a learning run, the part of a
single run) is written as usual with status ``stopped`` and the command exits 0. A second signal
aborts at once (exit 130). ``impctl view`` stops its server on any of them.

Identification scenarios (a scenario with an ``identification:`` section) are accepted by
every command that takes a scenario: ``run`` and ``identify`` identify the robot (same
outputs), ``validate`` checks the file without generating data; ``--set`` works for all three.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import time
from pathlib import Path

from .exceptions import ImpctlError
from .units import with_unit

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
STOP_SIGNALS = tuple(s for s in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)) if s is not None)


@contextlib.contextmanager
def _stop_on_signals(message: str):
    """Within the block, the first SIGINT/SIGTERM/SIGHUP sets ``flag["stop"]`` (polled by the run);
    a second one raises KeyboardInterrupt. Previous handlers are restored afterwards."""
    flag = {"stop": False}

    def handler(signum, frame):
        if flag["stop"]:
            raise KeyboardInterrupt
        flag["stop"] = True
        sys.stderr.write(f"\n{signal.Signals(signum).name}: {message} (again to abort)\n")
        sys.stderr.flush()

    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield flag
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


@contextlib.contextmanager
def _interrupt_on_signals():
    """SIGTERM and SIGHUP raise KeyboardInterrupt (as SIGINT does), so ``finally`` blocks and
    atexit handlers run (a live viewer's server is stopped, a results folder unlocked)."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS if s != signal.SIGINT}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _default_out(name: str, prefix: str = "") -> Path:
    """results/<prefix><sanitised name>: a scenario name is a label, never a path."""
    from .limits import safe_name

    return Path("results") / (prefix + safe_name(name))


class _Progress:
    """A one-line progress bar on stderr for runs with several trials."""

    def __init__(self, stream=sys.stderr):
        self.stream = stream
        self.t0 = time.perf_counter()
        self.open_line = False

    def __call__(self, k: int, total: int, record: dict) -> None:
        width = 24
        done = int(width * k / max(total, 1))
        elapsed = time.perf_counter() - self.t0
        status = record.get("status", "")
        reason = record.get("reason", "")
        if not getattr(self.stream, "isatty", lambda: False)():
            # not a terminal (a log file, CI): one plain line per trial
            self.stream.write(f"trial {k}/{total} {status} {elapsed:.1f} s" + (f": {reason}" if reason else "") + "\n")
            self.stream.flush()
            return
        if reason:
            # a failed trial's reason stays on the screen above the bar
            self.stream.write(f"\r\033[Ktrial {k}/{total} {status}: {reason}\n")
        self.stream.write(f"\r[{'#' * done}{'.' * (width - done)}] trial {k}/{total} {status} {elapsed:6.1f} s")
        self.open_line = k < total
        if not self.open_line:
            self.stream.write("\n")
        self.stream.flush()

    def finish(self):
        """End the bar's line when the run stopped before its last trial."""
        if self.open_line:
            self.stream.write("\n")
            self.stream.flush()
            self.open_line = False


def _cmd_run(args) -> int:
    from .experiment import run_scenario
    from .loading import is_identification_scenario, load_scenario

    if is_identification_scenario(args.scenario):
        # one rule for run / validate / identify: all accept an identification scenario
        args.source = args.scenario
        return _cmd_identify(args)

    _check_seed(args.seed)
    scenario = load_scenario(args.scenario, args.set or [], seed=args.seed)
    out = Path(args.out) if args.out else _default_out(scenario.name)
    progress = _Progress() if scenario.is_learning else None
    writing = {"width": 0}

    def on_output(message: str) -> None:
        # one line, rewritten in place, while the outputs are written
        if progress is not None:
            progress.finish()
        line = f"writing outputs: {message}"
        if not getattr(sys.stderr, "isatty", lambda: False)():
            sys.stderr.write(line + "\n")  # a log file: one plain line per output
            sys.stderr.flush()
            return
        sys.stderr.write("\r" + line.ljust(writing["width"]))
        sys.stderr.flush()
        writing["width"] = max(writing["width"], len(line))

    with _stop_on_signals("stopping the run and saving what was simulated") as flag:
        try:
            result = run_scenario(
                scenario,
                out,
                viewer=False if args.no_viewer else None,
                progress=progress,
                should_stop=lambda: flag["stop"],
                output_progress=on_output,
            )
        finally:
            if progress is not None:
                progress.finish()
            if writing["width"]:
                sys.stderr.write("\n")
    summary = result.summary
    print(f"status: {summary['status']}" + (f" ({summary['status_reason']})" if summary.get("status_reason") else ""))
    metrics = summary["metrics"]
    for key, value in metrics.items():
        if isinstance(value, (int, float, str)) and not isinstance(value, bool):
            print(f"  {key}: {with_unit(key, value)}")
    print(f"results: {out}/")
    # ran and failed (any status but ok / stopped) → 1; could not run (bad input, I/O) → 2
    return EXIT_OK if summary["status"] in ("ok", "stopped") else EXIT_FAILED


def _cmd_validate(args) -> int:
    from .build import check
    from .loading import is_identification_scenario, load_scenario, resolve_scenario_path

    if is_identification_scenario(args.scenario):
        from .identification import check_identification_scenario

        checked = check_identification_scenario(resolve_scenario_path(args.scenario), args.set or [])
        print(f"{args.scenario}: valid ({checked['name']}, identification scenario: "
              "impctl run or impctl identify runs it)")
        return EXIT_OK
    scenario = load_scenario(args.scenario, args.set or [])
    check(scenario)
    print(f"{args.scenario}: valid ({scenario.name})")
    return EXIT_OK


def _cmd_schema(args) -> int:
    from .schema.export import json_schema_text

    text = json_schema_text()
    if args.out:
        from .trajectory import atomic_write_text

        atomic_write_text(Path(args.out), text)
        print(f"schema: {args.out}")
    else:
        sys.stdout.write(text)
    return EXIT_OK


def _cmd_list(args) -> int:
    from . import registry
    from .model import available_robots
    from .resources import bundled_scenarios

    if args.scenarios:  # names only, one a line: for s in $(impctl list --scenarios); do ...
        for name in bundled_scenarios():
            print(name)
        return EXIT_OK
    print("robots:")
    for name, source in available_robots().items():
        print(f"  {name:14s} {source}")
    print("scenarios:")
    for name, path in bundled_scenarios().items():
        print(f"  {name:28s} {path}")
    print("controllers: " + ", ".join(registry.names("controller")))
    print("learners:    " + ", ".join(registry.names("learner")))
    from .sim.kernel import describe

    print("closed-loop kernel: " + describe())
    return EXIT_OK


def _cmd_view(args) -> int:
    from .viewing import view_results

    with _interrupt_on_signals():
        try:
            url = view_results(Path(args.dir), open_browser=not args.no_browser)
            print(f"viewer: {url}  (Ctrl-C to stop)", flush=True)
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            return EXIT_OK
        finally:
            from .viz.viewer import close_live_viewers

            close_live_viewers()


def _cmd_plot(args) -> int:
    from .outputs import plot_results

    def progress(i: int, n: int, name: str) -> None:
        sys.stderr.write(f"plot {i}/{n} {name}\n")
        sys.stderr.flush()

    written = plot_results(Path(args.dir), trials=args.trials, progress=progress)
    for path in written:
        print(f"wrote {path}")
    if not written:
        print(f"no figures: the data in {args.dir} supports none of the figures asked for")
    return EXIT_OK


def _cmd_identify(args) -> int:
    try:
        from .identification import identify_from_source
    except ImportError as exc:
        raise ImpctlError(f"identification is not available: {exc}") from None
    _check_seed(args.seed)
    source = Path(args.source)
    if not source.is_file():
        from .loading import resolve_scenario_path

        source = resolve_scenario_path(args.source)
    out = Path(args.out) if args.out else _default_out(source.stem, "identify_")
    t0 = time.perf_counter()

    def progress(phase: str) -> None:  # phases on stderr with the elapsed time: nothing silent
        sys.stderr.write(f"identify [{time.perf_counter() - t0:6.1f} s] {phase}\n")
        sys.stderr.flush()

    with _interrupt_on_signals():
        summary = identify_from_source(
            source,
            out,
            seed=args.seed,
            overrides=args.set or [],
            progress=progress,
            max_log_samples=getattr(args, "max_log_samples", None),
        )
    progress("done")
    for key, value in summary.items():
        if isinstance(value, (int, float, str)) and not isinstance(value, bool):
            print(f"  {key}: {value}")
    for warning in summary.get("warnings") or []:
        print(f"impctl: warning: {warning}", file=sys.stderr)
    print(f"results: {out}/")
    return EXIT_OK


def _check_seed(seed) -> None:
    if seed is not None and not 0 <= seed < 2**63:
        raise ImpctlError(f"--seed: expected an integer in 0 .. 2**63 - 1, got {seed}")


def _cmd_sweep(args) -> int:
    from .scenario import load_scenario
    from .sweep import DaskEngine, LocalEngine, SweepProgress, make_spec, run_sweep

    base = load_scenario(args.scenario, args.set or [], seed=args.seed)
    # plots and viewer pages cost more than many variants: off unless asked (--set outputs.plots=true)
    fixed = ["outputs.plots=false", "outputs.viewer=false", *(args.set or [])]
    spec = make_spec(args.grid or [], args.random or [], args.samples, args.seeds, base.seed, fixed)
    out = Path(args.out) if args.out else Path("results") / f"sweep_{base.name}"
    engine: DaskEngine | LocalEngine
    if args.engine == "dask":
        engine = DaskEngine(args.scheduler)
    else:
        if args.scheduler:
            raise ImpctlError("--scheduler is for --engine dask")
        engine = LocalEngine(args.workers)
    print(f"sweep {base.name}: engine {engine.name} ({engine.workers} workers), results {out}/", file=sys.stderr)
    try:
        result = run_sweep(args.scenario, spec, out, engine,
                           make_progress=lambda total, done: SweepProgress(total, done))
    finally:
        if hasattr(engine, "close"):
            engine.close()
    counts = ", ".join(f"{k} {v}" for k, v in sorted(result.statuses.items()))
    print(f"variants: {len(result.rows)} of {result.n_total} finished ({result.n_skipped} from an earlier run, "
          f"{result.n_run} now in {result.elapsed_s:.1f} s); statuses: {counts or 'none'}")
    if result.table_path:
        print(f"table: {result.table_path}")
    if result.interrupted:
        print("interrupted: finished variants are kept; run the same command again to resume", file=sys.stderr)
        return 130
    return EXIT_OK if all(r["status"] == "ok" for r in result.rows) else EXIT_FAILED


def _cmd_atlas(args) -> int:
    from .atlas import method_entry, methods, run_atlas
    from .sweep import DaskEngine, LocalEngine, SweepProgress

    if args.method == "list":
        for name, entry in methods().items():
            print(f"  {name:10s} {entry['title']}")
        return EXIT_OK
    names = list(methods()) if args.method == "all" else [args.method]
    for name in names:
        method_entry(name)
    if args.out and len(names) > 1:
        outs = {name: Path(args.out) / f"atlas_{name}" for name in names}
    else:
        outs = {name: Path(args.out) if args.out else Path("results") / f"atlas_{name}" for name in names}
    engine: DaskEngine | LocalEngine = (DaskEngine(args.scheduler) if args.engine == "dask"
                                        else LocalEngine(args.workers))
    try:
        for name in names:
            run_atlas(name, outs[name], engine, seeds=args.seeds, stream=sys.stderr,
                      make_progress=lambda total, done: SweepProgress(total, done),
                      figures_dir=Path(args.figures) if args.figures else None)
            print(f"atlas: {outs[name]}/index.html")
    except KeyboardInterrupt:
        print("interrupted: finished variants are kept; run the same command again to resume", file=sys.stderr)
        return 130
    finally:
        if hasattr(engine, "close"):
            engine.close()
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    from ._version import __version__

    parser = argparse.ArgumentParser(prog="impctl", description="Learning and adaptive impedance control toolkit")
    parser.add_argument("--version", action="version", version=f"impctl {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    set_help = ("override a scenario key, e.g. --set simulation.duration_s=2 or --set learner.trials=3; "
                "VALUE is parsed as YAML and checked like the file (repeatable)")
    scenario_help = "scenario YAML file or bundled scenario name (see: impctl list --scenarios)"
    p = sub.add_parser("run", help="run a scenario and write results (an identification scenario: as identify)",
                       description="Run a scenario and write summary.json, trajectory.npz, plots and "
                       "viewer.html to the results directory. An identification scenario is identified "
                       "(the same as impctl identify).")
    p.add_argument("scenario", help=scenario_help)
    p.add_argument("--out", metavar="DIR", help="results directory (default results/<scenario name>)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help=set_help)
    p.add_argument("--seed", type=int, metavar="N", help="override the scenario's seed (a non-negative integer)")
    p.add_argument("--no-viewer", action="store_true",
                   help="do not write viewer.html (written by default: first, best and last trials)")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("validate", help="check a scenario without running it",
                       description="Check a scenario (with its --set overrides) without running it; "
                       "exit 0 when valid, 2 with the file, key and reason otherwise. An identification "
                       "scenario is checked without generating data.")
    p.add_argument("scenario", help=scenario_help)
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help=set_help)
    p.set_defaults(func=_cmd_validate)
    p = sub.add_parser("schema", help="print the JSON Schema of scenario files (for editors)",
                       description="Print the JSON Schema (draft 2020-12) of run and identification "
                       "scenarios, for an editor's YAML language server (see README) or other tools.")
    p.add_argument("--out", metavar="FILE", help="write the schema to FILE instead of stdout")
    p.set_defaults(func=_cmd_schema)
    p = sub.add_parser("list", help="bundled robots, scenarios, controllers and learners",
                       description="List the bundled robots, scenarios, controllers and learners.")
    p.add_argument("--scenarios", action="store_true",
                   help="print only the bundled scenario names, one a line (for shell loops)")
    p.set_defaults(func=_cmd_list)
    p = sub.add_parser("view", help="serve a results directory's scene live on 127.0.0.1",
                       description="Serve the 3-D scene of a results directory (summary.json and "
                       "trajectory.npz, written by impctl run) on 127.0.0.1 until Ctrl-C.")
    p.add_argument("dir", help="results directory written by impctl run (holds summary.json and trajectory.npz)")
    p.add_argument("--no-browser", action="store_true", help="print the URL but do not open a web browser")
    p.set_defaults(func=_cmd_view)
    p = sub.add_parser("plot", help="write a results directory's figures again, or other trials' figures",
                       description="Write figures of a results directory (summary.json and trajectory.npz, "
                       "written by impctl run). Without --trials: every figure the run writes by default "
                       "(overview figures and the per-trial figures of the first, best and last trials). "
                       "With --trials: only the per-trial figures of those trials. The folder is locked "
                       "while plotting and the files are added to its manifest.")
    p.add_argument("dir", help="results directory written by impctl run (holds summary.json and trajectory.npz)")
    p.add_argument("--trials", metavar="LIST",
                   help="per-trial figures of these kept trials only: trial numbers and first, best, last, "
                   "comma-separated (e.g. 1,5,last), or all")
    p.set_defaults(func=_cmd_plot)
    p = sub.add_parser("identify", help="identify dynamics from a scenario or a robot log",
                       description="Identify a robot's dynamic parameters from an identification "
                       "scenario (simulated data) or a recorded CSV/NPZ log; writes the model file, "
                       "parameters, validation report and plots. Phases are reported on stderr.")
    p.add_argument("source", help="identification scenario (YAML file or bundled name) or a CSV/NPZ robot log")
    p.add_argument("--out", metavar="DIR", help="results directory (default results/identify_<source name>)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a key of an identification scenario, e.g. "
                   "--set identification.training.duration_s=10 (repeatable; not for logs)")
    p.add_argument("--seed", type=int, metavar="N",
                   help="override the scenario's seed (a non-negative integer; a log uses no randomness)")
    p.add_argument(
        "--max-log-samples",
        type=int,
        default=None,
        metavar="N",
        help="largest identification data set accepted, in samples (default 200000; about 3.7 kB each in "
        "the regressor)",
    )
    p.set_defaults(func=_cmd_identify)
    p = sub.add_parser("sweep", help="run a scenario over a grid / random sample of keys and seeds",
                       description="Run every variant of SCENARIO (grid x random samples x seeds) as a normal "
                       "run in its own folder under DIR/variants/, and write DIR/results.parquet (every "
                       "resolved key, metric and status; query it with DuckDB). Finished variants are "
                       "skipped when run again (resume); Ctrl-C keeps them. Exit 0 when every variant is ok, "
                       "1 when some are not, 2 when the sweep cannot run.")
    p.add_argument("scenario", help="scenario YAML file or bundled scenario name")
    p.add_argument("--grid", action="append", metavar="KEY=V1,V2,...",
                   help="values of one key, e.g. environment.stiffness_npm=1000,5000,20000 (repeatable: "
                   "the Cartesian product)")
    p.add_argument("--random", action="append", metavar="KEY=DIST",
                   help="a random key: uniform(lo,hi), loguniform(lo,hi), normal(mean,std), randint(lo,hi), "
                   "choice(a,b,...) (repeatable)")
    p.add_argument("--samples", type=int, metavar="N", help="number of random draws (needs --random)")
    p.add_argument("--seeds", type=int, default=1, metavar="N",
                   help="seeds per variant: the scenario's seed, +1, ... (default 1)")
    p.add_argument("--seed", type=int, metavar="N", help="base seed (default: the scenario's); also seeds the draws")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key in every variant (repeatable)")
    p.add_argument("--out", metavar="DIR", help="sweep directory (default results/sweep_<name>)")
    p.add_argument("--engine", choices=("local", "dask"), default="local",
                   help="local: a process pool on this machine (default); dask: a Dask distributed cluster")
    p.add_argument("--workers", type=int, metavar="N", help="local engine: processes (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDR", help="dask engine: scheduler address, e.g. tcp://host:8786")
    p.set_defaults(func=_cmd_sweep)
    p = sub.add_parser("atlas", help="map a method's operating envelope against its baseline (heat maps)",
                       description="Run the robustness atlas of METHOD (an entry of impctl/atlas/methods.yaml; "
                       "'list' lists them, 'all' runs every entry): one sweep per map and side (method, "
                       "baseline), heat maps of the success rate and the headline metric, DIR/*.png and "
                       "DIR/index.html. Resumable.")
    p.add_argument("method", help="atlas entry (roveda, li_ge, duan, jung_hsia, huang_chien, ...), 'all' "
                   "(every entry, one after the other) or 'list'")
    p.add_argument("--out", metavar="DIR", help="atlas directory (default results/atlas_<method>; "
                   "with 'all': DIR/atlas_<method> per entry)")
    p.add_argument("--figures", metavar="DIR", help="also write each map's PNG as DIR/<method>_map<N>.png "
                   "(the README's figures: --figures docs/atlas)")
    p.add_argument("--seeds", type=int, metavar="N", help="seeds per cell (default: the entry's, else 1)")
    p.add_argument("--engine", choices=("local", "dask"), default="local", help="as for impctl sweep")
    p.add_argument("--workers", type=int, metavar="N", help="local engine: processes (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDR", help="dask engine: scheduler address")
    p.set_defaults(func=_cmd_atlas)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its usage message
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    try:
        with _interrupt_on_signals():  # SIGTERM/SIGHUP unwind like Ctrl-C (finally blocks, atexit)
            return args.func(args)
    except ImpctlError as exc:
        print(f"impctl: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:  # an output directory that is a file, a read-only disk, ...
        where = f": {exc.filename}" if exc.filename else ""
        print(f"impctl: error: cannot write results{where}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("impctl: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        # a last resort: the limits (impctl.limits) should refuse such input before it allocates
        print("impctl: error: out of memory: the input asks for more memory than this machine has; "
              "reduce durations, sample counts or sizes in it", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
