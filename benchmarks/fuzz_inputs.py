"""Fuzz every input format and the fault paths of impctl; print the counts table of issue #15.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/fuzz_inputs.py [--cases 5000] [--seed 0]

Cases (mutations from tests/fuzz_strategies.py, drawn with hypothesis from one seed):
- every bundled scenario, mutated in types, values, keys and YAML text, through ``impctl validate``
  (plus, for a share of the accepted ones, a short ``impctl run`` into a fresh folder);
- CSV and NPZ robot logs through ``impctl identify``; identified-model files through a scenario.
Each case runs in a child forked from this (pre-imported) process with an address-space limit,
a wall-clock limit and its peak RSS read back (``os.wait4``): a traceback, an exit other than
0/2, more than one error line, an error message above 2000 characters, a hang (time limit) or a
peak above 2 GB each count. A mutation with an oracle (an unknown key, a non-finite number, a
truncated model file) counts as a wrong accept when exit 0.

Faults (after the input cases): SIGINT, SIGTERM and SIGHUP at random times during a learning run
and a single run (data lost = a finished trial missing from trajectory.npz or summary.json, or a
status other than stopped / ok); two runs started together into one folder (mixed = the folder's
summary, trajectory and manifest not from one run); ``impctl view`` and its server on every signal.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import random
import resource
import shutil
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import numpy as np  # noqa: E402
import yaml  # noqa: E402
from fuzz_strategies import (  # noqa: E402
    Case,
    check_outcome,
    load_bundled,
    log_case,
    text_mutation,
    tree_mutation,
)
from hypothesis import strategies as st  # noqa: E402

MEMORY_LIMIT = 2 * 1024**3  # peak RSS per case
ADDRESS_LIMIT = 6 * 1024**3  # RLIMIT_AS of a child (virtual: numpy/BLAS reserve more than they touch)


def run_forked(argv: list[str], cwd: Path, timeout_s: float) -> dict:
    """Run impctl's main(argv) in a forked child: exit code, stderr, peak RSS (bytes), hang flag."""
    pid, t0 = spawn(argv, cwd)
    while True:
        res = reap(pid, t0, cwd, timeout_s)
        if res is not None:
            return res
        time.sleep(0.005)


def spawn(argv: list[str], cwd: Path) -> tuple[int, float]:
    """Fork a child running impctl's main(argv) in ``cwd`` (stderr to cwd/.stderr)."""
    err_path = cwd / ".stderr"
    pid = os.fork()
    if pid == 0:  # child
        code = 3
        try:
            os.chdir(cwd)
            resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_LIMIT, ADDRESS_LIMIT))
            fd = os.open(err_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(fd, 2)
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            sys.stderr = io.TextIOWrapper(os.fdopen(2, "wb", closefd=False), write_through=True)
            sys.stdout = io.TextIOWrapper(os.fdopen(1, "wb", closefd=False), write_through=True)
            from impctl.cli import main

            code = main(argv)
        except BaseException:  # noqa: BLE001 - the child reports any escape as a traceback
            traceback.print_exc()
            code = 3
        finally:
            with contextlib.suppress(Exception):
                sys.stderr.flush()
            os._exit(code if isinstance(code, int) else 3)
    return pid, time.monotonic()


def reap(pid: int, t0: float, cwd: Path, timeout_s: float) -> dict | None:
    """The child's result when it has ended (killed after ``timeout_s``: a hang), else None."""
    err_path = cwd / ".stderr"
    hang = False
    wpid, status, usage = os.wait4(pid, os.WNOHANG)
    if not wpid:
        if time.monotonic() - t0 <= timeout_s:
            return None
        os.kill(pid, signal.SIGKILL)
        wpid, status, usage = os.wait4(pid, 0)
        hang = True
    code = os.waitstatus_to_exitcode(status)
    stderr = err_path.read_text(errors="replace") if err_path.exists() else ""
    return {"code": code, "stderr": stderr, "rss": usage.ru_maxrss * 1024, "hang": hang,
            "elapsed": time.monotonic() - t0}


def timeout_for(case: Case) -> float:
    """The wall-clock limit a case's input justifies (s): a validate builds the scenario (Duan's
    learning from demonstrations takes seconds); a run simulates at most 0.5 s; an identification
    of a log of ≤ 800 samples is quick."""
    base = 60.0 if "duan" in case.description else 30.0
    return base * (2 if case.argv[0] in ("run", "identify") else 1)


# ------------------------------------------------------------------ case generation


def scenario_case(data, name: str, raw: dict, text: str) -> Case:
    if data.draw(st.floats(0, 1)) < 0.75:
        tree, desc, must_refuse, key = data.draw(tree_mutation(raw))
        body = yaml.safe_dump(tree, sort_keys=False, allow_unicode=True).encode()
    else:
        body, desc = data.draw(text_mutation(text))
        must_refuse, key = False, None
    cmd = "identify" if "identification" in raw else "validate"
    argv = [cmd, "{dir}/s.yaml"] + (["--out", "{dir}/out"] if cmd == "identify" else [])
    return Case("scenario", f"{name}: {desc}", {"s.yaml": body}, argv, must_refuse, key)


def cheapened(name: str, raw: dict) -> dict:
    """The identification scenario with short phases (its bundled 60 s phases take ~40 s)."""
    import copy

    raw = copy.deepcopy(raw)
    if "identification" in raw:
        for phase in ("training", "validation"):
            raw["identification"][phase]["duration_s"] = 4.0
        raw["identification"]["data"]["source"] = "inverse_dynamics"
        raw["identification"]["model"]["compare"] = []
        raw["identification"]["model"]["method"] = "wls"
    return raw


def log_case_(data) -> Case:
    fname, blob, desc = data.draw(log_case())
    return Case("log", desc, {fname: blob}, ["identify", "{dir}/" + fname, "--out", "{dir}/out"])


def consistent_folder(out: Path) -> list[str]:
    """Problems of a results folder: manifest complete and listing exactly the files present;
    summary and trajectory from one run (same scenario name and seed)."""
    problems = []
    try:
        manifest = json.loads((out / ".impctl-run.json").read_text())
    except (OSError, ValueError):
        return ["no manifest"]
    present = {p.name for p in out.iterdir() if not p.name.startswith(".")}
    if manifest.get("status") != "complete":
        problems.append(f"manifest status {manifest.get('status')}")
    if set(manifest.get("files", [])) != present:
        problems.append(f"manifest {sorted(manifest.get('files', []))} != files {sorted(present)}")
    if (out / "trajectory.npz").exists() and (out / "summary.json").exists():
        from impctl.trajectory import load_trajectories

        summary = json.loads((out / "summary.json").read_text())
        for key, traj in load_trajectories(out / "trajectory.npz").items():
            same = traj.metadata.get("seed") == summary.get("seed")
            if not same or traj.metadata.get("scenario") != summary["scenario"]["name"]:
                problems.append(f"trajectory {key!r} from another run")
    return problems


# ------------------------------------------------------------------ faults


def _wait_trials(summary: Path, n: int, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with contextlib.suppress(OSError, ValueError, KeyError):
            if len(json.loads(summary.read_text())["trials"]) >= n:
                return True
        time.sleep(0.02)
    return False


def signal_case(sig, single: bool, rnd: random.Random, work: Path) -> list[str]:
    """Start a run as a subprocess, signal it at a random moment, check nothing finished was lost."""
    import subprocess

    from impctl.trajectory import load_trajectories

    out = work / "sig"
    shutil.rmtree(out, ignore_errors=True)
    if single:
        args = ["run", "quickstart", "--set", "simulation.duration_s=60.0", "--set", "outputs.plots=false"]
    else:
        args = ["run", "planar2dof_ilc", "--set", "learner.trials=200", "--set", "learner.keep_trials=all",
                "--set", "outputs.plots=false"]
    proc = subprocess.Popen([sys.executable, "-m", "impctl.cli", *args, "--no-viewer", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if single:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (out / ".impctl-run.json").exists():
            time.sleep(0.02)  # the run owns its folder from the start of the simulation
        time.sleep(rnd.uniform(0.0, 3.0))
    else:
        _wait_trials(out / "summary.json", rnd.randint(1, 4), 90)
        time.sleep(rnd.uniform(0.0, 0.8))
    proc.send_signal(sig)
    try:
        _, stderr = proc.communicate(timeout=90)
    except subprocess.TimeoutExpired:
        proc.kill()
        return ["did not stop"]
    problems = []
    if proc.returncode != 0:
        problems.append(f"exit {proc.returncode}: {stderr[-300:]}")
    try:
        summary = json.loads((out / "summary.json").read_text())
        trajs = load_trajectories(out / "trajectory.npz")
    except (OSError, ValueError) as exc:
        return problems + [f"results unreadable: {exc}"]
    if summary["status"] not in ("stopped", "ok"):
        problems.append(f"status {summary['status']}")
    if single:
        if len(trajs[""]) == 0 and summary["status"] != "stopped":
            problems.append("no samples kept")
    else:
        want = {f"trial_{r['k']:03d}" for r in summary["trials"]}
        if want != set(trajs):
            problems.append(f"trials {sorted(want - set(trajs))} lost")
    return problems


def mixed_case(rnd: random.Random, work: Path) -> list[str]:
    """Two runs (different seeds) started together into one folder."""
    import subprocess

    out = work / "mixed"
    if rnd.random() < 0.5:
        shutil.rmtree(out, ignore_errors=True)
    procs = []
    for seed in (rnd.randint(0, 1000), rnd.randint(1001, 2000)):
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "impctl.cli", "run", "quickstart", "--seed", str(seed), "--out", str(out),
             "--set", "simulation.duration_s=0.3", "--set", f"outputs.plots={rnd.choice(['true', 'false'])}",
             *(["--no-viewer"] if rnd.random() < 0.5 else [])],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
        time.sleep(rnd.uniform(0.0, 0.5))
    codes = [p.wait(timeout=300) for p in procs]
    errs = [p.stderr.read() for p in procs]
    problems = []
    if 0 not in codes:
        problems.append(f"no run succeeded: {codes} {errs}")
    for c, e in zip(codes, errs, strict=True):
        if c == 2 and "is in use by another impctl run (PID" not in e:
            problems.append(f"unexpected refusal: {e[-200:]}")
        elif c not in (0, 2):
            problems.append(f"exit {c}")
    return problems + consistent_folder(out)


def view_case(sig, work: Path, results: Path) -> list[str]:
    import subprocess

    proc = subprocess.Popen([sys.executable, "-m", "impctl.cli", "view", str(results), "--no-browser"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    if not line.startswith("viewer: "):
        proc.kill()
        _, err = proc.communicate()
        return [f"viewer did not start: {line!r} {err.strip()[-300:]!r}"]
    children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()
    proc.send_signal(sig)
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        return ["impctl view did not stop"]
    time.sleep(1.0)
    alive = [c for c in children if Path(f"/proc/{c}").exists()]
    for c in alive:
        os.kill(int(c), signal.SIGKILL)
    return [f"server {alive} left running"] if alive else []


# ------------------------------------------------------------------ main


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--faults", type=int, default=10, help="signal cases per (signal, run kind)")
    parser.add_argument("--mixed", type=int, default=20)
    parser.add_argument("--run-share", type=float, default=0.03, help="share of accepted scenarios also run")
    parser.add_argument("--show", type=int, default=3, help="examples printed per problem kind")
    parser.add_argument("--verbose", action="store_true", help="one line per case on stderr")
    parser.add_argument("--workers", type=int, default=2, help="cases run at once")
    args = parser.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    rnd = random.Random(args.seed)

    import impctl.cli  # noqa: F401 - imported once here, shared by every forked child
    import impctl.experiment  # noqa: F401
    import impctl.identification.pipeline  # noqa: F401
    from impctl.resources import bundled_scenarios

    names = list(bundled_scenarios())
    bases = {}
    for name in names:
        raw, text = load_bundled(name)
        raw = cheapened(name, raw)
        bases[name] = (raw, yaml.safe_dump(raw, sort_keys=False) if "identification" in raw else text)
    # every bundled scenario is fuzzed; the ones whose build takes seconds (Duan's learning from
    # demonstrations, the identification) get a smaller share of the cases
    heavy = {"duan_doll_box": 1, "duan_placement": 2, "ur10_identification": 1}
    weighted_names = [n for n in names for _ in range(heavy.get(n, 8))]
    work = Path(tempfile.mkdtemp(prefix="impctl_fuzz_"))
    counts = Counter()
    by_kind: dict[str, Counter] = defaultdict(Counter)
    examples: dict[str, list[str]] = defaultdict(list)
    t_start = time.monotonic()
    peak = 0
    from hypothesis import HealthCheck, Phase, given, seed, settings

    cases: list[Case] = []

    @seed(args.seed)
    @settings(max_examples=args.cases, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(st.data())
    def one_case(data):
        if data.draw(st.floats(0, 1)) < 0.80:
            name = data.draw(st.sampled_from(weighted_names))
            cases.append(scenario_case(data, name, *bases[name]))
        else:
            cases.append(log_case_(data))

    one_case()
    print(f"[{time.monotonic() - t_start:7.1f} s] {len(cases)} cases drawn", file=sys.stderr, flush=True)
    running: dict[int, tuple] = {}
    free_slots = list(range(args.workers))
    queue = list(enumerate(cases))

    def finish(i, case, d, res):
        nonlocal peak
        peak = max(peak, res["rss"])
        problems = [] if res["hang"] else check_outcome(res["code"], res["stderr"], case)
        if res["hang"]:
            problems.append("hang")
        if res["rss"] > MEMORY_LIMIT:
            problems.append("memory")
        if not problems and res["code"] == 0 and case.argv[0] == "validate" and rnd.random() < args.run_share:
            run = run_forked(["run", str(d / "s.yaml"), "--out", str(d / "out"), "--no-viewer",
                              "--set", "simulation.duration_s=0.2", "--set", "outputs.plots=false"], d, 120)
            problems += ["run: " + p for p in ([] if not run["hang"] else ["hang"])]
            # exit 1 is a run that ran and did not succeed (failed, diverged): a clean outcome
            problems += ["run: " + p for p in check_outcome(run["code"], run["stderr"], Case("run", "", {}, ["run"]))
                         if p != "exit 1"]
            if run["code"] != 0 and any(p.startswith("run: ") for p in problems):
                res = {**res, "code": run["code"], "stderr": run["stderr"]}  # the example shows the run
            if run["code"] in (0, 1):
                problems += ["run: " + p for p in consistent_folder(d / "out")]
            counts["runs"] += 1
        if case.argv[0] == "identify" and res["code"] == 0 and not problems:
            problems += ["identify: " + p for p in consistent_folder(d / "out")]
        counts["cases"] += 1
        by_kind[case.kind]["cases"] += 1
        if args.verbose:
            print(f"{i} {res['elapsed']:6.2f} s exit {res['code']} {case.description[:100]} {problems}",
                  file=sys.stderr, flush=True)
        for p in problems:
            head, _, rest = p.partition(":")
            label = head if head not in ("run", "identify") else f"{head}: {rest.strip().split(' ')[0]}"
            counts[label] += 1
            by_kind[case.kind][label] += 1
            if len(examples[label]) < args.show:
                tail = res["stderr"].strip().splitlines()[-1:] if res["stderr"].strip() else [""]
                examples[label].append(f"{case.description} -> exit {res['code']}: {tail[0][:300]}")
        if counts["cases"] % 100 == 0:
            el = time.monotonic() - t_start
            bad = sum(v for k, v in counts.items() if k not in ("cases", "runs"))
            print(f"[{el:7.1f} s] {counts['cases']}/{len(cases)} cases, {bad} problems", file=sys.stderr, flush=True)

    while queue or running:
        while queue and free_slots:
            i, case = queue.pop(0)
            slot = free_slots.pop()
            d = work / f"c{slot}"
            shutil.rmtree(d, ignore_errors=True)
            d.mkdir()
            for fname, blob in case.files.items():
                (d / fname).write_bytes(blob)
            argv = [a.replace("{dir}", str(d)) for a in case.argv]
            pid, t0 = spawn(argv, d)
            running[pid] = (i, case, d, t0, slot)
        for pid, (i, case, d, t0, slot) in list(running.items()):
            res = reap(pid, t0, d, timeout_for(case))
            if res is not None:
                del running[pid]
                finish(i, case, d, res)
                free_slots.append(slot)
        time.sleep(0.005)

    # faults: signals, concurrent runs, the viewer
    fault = Counter()
    fault_examples = defaultdict(list)
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        for single in (False, True):
            for _ in range(args.faults):
                problems = signal_case(sig, single, rnd, work)
                key = f"{signal.Signals(sig).name} {'single' if single else 'learning'}"
                fault[key + " cases"] += 1
                if problems:
                    fault[key + " data lost"] += 1
                    fault_examples[key].append("; ".join(problems))
            print(f"[{time.monotonic() - t_start:7.1f} s] signal {signal.Signals(sig).name} done", file=sys.stderr)
    for _ in range(args.mixed):
        problems = mixed_case(rnd, work)
        fault["concurrent cases"] += 1
        if problems:
            fault["runs mixed"] += 1
            fault_examples["mixed"].append("; ".join(problems))
    res_dir = work / "viewres"
    run_forked(["run", "quickstart", "--out", str(res_dir), "--no-viewer", "--set", "simulation.duration_s=0.05",
                "--set", "outputs.plots=false"], work, 120)
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        problems = view_case(sig, work, res_dir)
        fault["view cases"] += 1
        if problems:
            fault["view server orphaned"] += 1
            fault_examples["view"].append(f"{signal.Signals(sig).name}: {'; '.join(problems)}")

    elapsed = time.monotonic() - t_start
    print(f"\nimpctl fuzzing, seed {args.seed}, {elapsed:.0f} s, peak RSS of a case {peak / 1e6:.0f} MB\n")
    print("| input cases | tracebacks | other exits | hangs | > 2 GB | wrong accepts | bad messages | runs "
          "| run problems |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    other = sum(v for k, v in counts.items() if k.startswith("exit"))
    msgs = sum(v for k, v in counts.items() if "error lines" in k or "error message" in k)
    runp = sum(v for k, v in counts.items() if k.startswith(("run:", "identify:")))
    print(f"| {counts['cases']} | {counts['traceback']} | {other} | {counts['hang']} | {counts['memory']} | "
          f"{counts['wrong accept']} | {msgs} | {counts['runs']} | {runp} |")
    print("\nby input kind: " + ", ".join(f"{k}: {dict(v)}" for k, v in by_kind.items()))
    sig_cases = sum(v for k, v in fault.items()
                    if k.endswith(" cases") and k.split()[0] in ("SIGINT", "SIGTERM", "SIGHUP"))
    lost = sum(v for k, v in fault.items() if k.endswith("data lost"))
    print("\n| signal cases | data lost | concurrent runs | runs mixed | view signals | servers orphaned |")
    print("|---:|---:|---:|---:|---:|---:|")
    print(f"| {sig_cases} | {lost} | {fault['concurrent cases']} | {fault['runs mixed']} | {fault['view cases']} | "
          f"{fault['view server orphaned']} |")
    print("\nper signal: " + ", ".join(f"{k}: {v}" for k, v in sorted(fault.items())))
    for label, ex in sorted(examples.items()):
        print(f"\n{label} ({counts[label]}):")
        for e in ex:
            print("   ", e)
    for label, ex in fault_examples.items():
        print(f"\n{label}:")
        for e in ex[: args.show]:
            print("   ", e)
    shutil.rmtree(work, ignore_errors=True)
    bad = sum(v for k, v in counts.items() if k not in ("cases", "runs"))
    bad += lost + fault["runs mixed"] + fault["view server orphaned"]
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
