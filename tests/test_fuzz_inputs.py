"""Property-based fuzzing of every input format (issue #15): mutated bundled scenarios (tree and
YAML text), robot logs and identified-model files, through ``impctl validate | run | identify``.

The invariant on every case: no traceback, exit 0, 1 (a run that ran and failed) or 2, and an
exit 2 is ONE bounded ``impctl: error: ...`` line. A tree mutation refused with exit 2 names a key
path; a mutation with an oracle (an unknown key, a misspelt key, a non-finite number) is never
accepted, and its refusal names the key that was changed.

Cheap by design (a few hundred cases, in-process, derandomised so the cases are the same on every
run): the long run with memory limits, hang detection, signals and concurrent runs is
``benchmarks/fuzz_inputs.py``.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import json
import re
import resource
import signal

import pytest
import yaml
from fuzz_strategies import Case, check_outcome, load_bundled, log_case, text_mutation, tree_mutation
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from impctl.cli import main
from impctl.resources import bundled_scenarios

NAMES = list(bundled_scenarios())
KEY_PATH = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_-]+|\[\d+\])*$")
_fresh = itertools.count()


class _Hang(BaseException):
    pass


def _alarm(signum, frame):
    raise _Hang


def run_case(tmp_path, files: dict[str, bytes], argv: list[str], timeout_s: int = 60) -> tuple[int, str]:
    """impctl in-process on the case's files in a fresh folder: (exit code, stderr). An exception
    escaping main() is caught and reported as a traceback (exit 3), a hang fails the test."""
    d = tmp_path / f"case{next(_fresh)}"
    d.mkdir()
    for name, data in files.items():
        (d / name).write_bytes(data)
    argv = [a.replace("{dir}", str(d)) for a in argv]
    err = io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout_s)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except Exception as exc:  # noqa: BLE001 - what a user would see as a traceback
                err.write(f"Traceback (most recent call last):\n  {type(exc).__name__}: {exc}\n")
                code = 3
    except _Hang:
        pytest.fail(f"hang: {argv} did not finish in {timeout_s} s")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return code, err.getvalue()


def reported_key(stderr: str) -> str | None:
    """The key path an ``impctl: error: FILE: KEY: message`` line names (None: none named)."""
    lines = [ln for ln in stderr.splitlines() if ln.startswith("impctl: error: ")]
    if len(lines) != 1:
        return None
    parts = lines[0][len("impctl: error: ") :].split(": ")
    for part in parts[:3]:  # the file (a path) comes first, then the key
        if KEY_PATH.match(part) and not part.endswith((".yaml", ".yml")):
            return part
    return None


def related(reported: str, mutated: str) -> bool:
    """The reported key is the mutated one, one of its parents, or a key below it."""
    def below(a: str, b: str) -> bool:
        return a == b or a.startswith(b + ".") or a.startswith(b + "[")

    return below(reported, mutated) or below(mutated, reported)


FUZZ = settings(max_examples=14, deadline=None, derandomize=True, database=None, phases=[Phase.generate],
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                       HealthCheck.data_too_large])


def _scenario_problems(code: int, err: str, case: Case, desc: str) -> list[str]:
    problems = check_outcome(code, err, case)
    if code == 2:
        key = reported_key(err)
        if key is None:
            problems.append("the refusal names no key path")
        elif case.must_refuse:
            if " renamed to " in desc or desc.endswith("zz_unknown_key added"):
                new = "zz_unknown_key" if desc.endswith("added") else desc.rsplit(" renamed to ", 1)[1].strip("'\"")
                # the unknown key, or the required key it was renamed from (now missing)
                if key.rsplit(".", 1)[-1] != new and not (" renamed to " in desc and key == case.mutated_key):
                    problems.append(f"names {key!r}, not the unknown key {new!r}")
            elif not related(key, case.mutated_key or ""):
                problems.append(f"names {key!r}, not the mutated {case.mutated_key!r}")
    return problems


@pytest.mark.parametrize("name", NAMES)
@FUZZ
@given(data=st.data())
def test_mutated_scenarios_validate_or_refuse_cleanly(tmp_path, name, data):
    raw, _ = load_bundled(name)
    tree, desc, must_refuse, key = data.draw(tree_mutation(raw), label="mutation")
    body = yaml.safe_dump(tree, sort_keys=False, allow_unicode=True).encode()
    case = Case("scenario", f"{name}: {desc}", {"s.yaml": body}, ["validate", "{dir}/s.yaml"], must_refuse, key)
    code, err = run_case(tmp_path, case.files, case.argv)
    assert not _scenario_problems(code, err, case, desc), (case.description, code, err[-3000:])


# the run scenarios that simulate fast (0.05 s of a UR10 or a planar arm), run after a mutation
RUNNABLE = ["quickstart", "planar2dof_ilc", "ur10_force_tracking", "li_ge_ur10_joint", "jung_hsia_free"]


@pytest.mark.parametrize("name", RUNNABLE)
@settings(FUZZ, max_examples=8)
@given(data=st.data())
def test_mutated_scenarios_run_or_refuse_cleanly(tmp_path, name, data):
    """A short ``impctl run`` of a mutated scenario: exit 0 (ok), 1 (ran and failed, diverged) or 2."""
    raw, _ = load_bundled(name)
    tree, desc, must_refuse, key = data.draw(tree_mutation(raw), label="mutation")
    if isinstance(tree.get("learner"), dict):
        tree["learner"]["trials"] = 2
    body = yaml.safe_dump(tree, sort_keys=False, allow_unicode=True).encode()
    argv = ["run", "{dir}/s.yaml", "--out", "{dir}/out", "--no-viewer",
            "--set", "simulation.duration_s=0.05", "--set", "outputs.plots=false"]
    overridden = key.startswith(("simulation.duration_s", "outputs.plots", "learner.trials"))  # set above
    case = Case("run", f"{name}: {desc}", {"s.yaml": body}, argv, must_refuse and not overridden, key)
    code, err = run_case(tmp_path, case.files, case.argv)
    problems = [p for p in check_outcome(code, err, case) if p != "exit 1"]
    assert not problems, (case.description, code, err[-3000:])


@pytest.mark.parametrize("name", NAMES[::3])
@settings(FUZZ, max_examples=10)
@given(data=st.data())
def test_mutated_yaml_text_validates_or_refuses_cleanly(tmp_path, name, data):
    """Text-level damage (truncation, stray characters, duplicate lines and keys, non-UTF-8 bytes,
    non-string keys, alias bombs, tabs): a clean result or one bounded error line."""
    _, text = load_bundled(name)
    body, desc = data.draw(text_mutation(text), label="text mutation")
    case = Case("yaml", f"{name}: {desc}", {"s.yaml": body}, ["validate", "{dir}/s.yaml"])
    code, err = run_case(tmp_path, case.files, case.argv)
    assert not check_outcome(code, err, case), (case.description, code, err[-3000:])


@settings(FUZZ, max_examples=10)
@given(data=st.data())
def test_mutated_logs_identify_or_refuse_cleanly(tmp_path, data):
    fname, blob, desc = data.draw(log_case(), label="log")
    case = Case("log", desc, {fname: blob}, ["identify", "{dir}/" + fname, "--out", "{dir}/out"])
    code, err = run_case(tmp_path, case.files, case.argv)
    assert not check_outcome(code, err, case), (case.description, code, err[-3000:])
    if code == 0:  # a consistent results folder: every file of the manifest, nothing else
        out = sorted(tmp_path.glob("case*/out"), key=lambda p: int(p.parent.name[4:]))[-1]
        manifest = json.loads((out / ".impctl-run.json").read_text())
        present = {p.name for p in out.iterdir() if not p.name.startswith(".")}
        assert manifest["status"] == "complete" and set(manifest["files"]) == present, (manifest, present)


@pytest.fixture(scope="module")
def model_text(tmp_path_factory):
    import numpy as np

    from impctl.identification import identify, roveda_excitation, simulate_inverse_dynamics, write_model_file
    from impctl.model import load_robot

    ur10 = load_robot("ur10")
    ref = roveda_excitation("III", ur10.q_home, 0.0)
    t = np.arange(0.0, 20.0, 0.02)
    Q, V, A = ref.sample_many(t)
    data = simulate_inverse_dynamics(ur10, Q, V, A, t=t, rng=np.random.default_rng(0))
    path = tmp_path_factory.mktemp("m") / "model.yaml"
    write_model_file(path, identify(data, ur10, armature=True, method="wls"), ur10)
    return path.read_text()


@settings(FUZZ, max_examples=25)
@given(data=st.data())
def test_mutated_identified_model_files_are_used_or_refused_cleanly(tmp_path, model_text, data):
    raw = yaml.safe_load(model_text)
    if data.draw(st.booleans(), label="text-level"):
        body, desc = data.draw(text_mutation(model_text), label="text mutation")
        must_refuse = desc.startswith("truncated at") and len(body) < len(model_text.encode()) - 1
    else:
        tree, desc, must_refuse, key = data.draw(tree_mutation(raw), label="mutation")
        informational = ("identification", "base_parameters", "parameter_", "inertia_reference",
                         "standard_parameters_method")
        derived = (".mass_kg", ".com_m", ".physically_consistent")  # copies of bodies[j].parameters
        if desc.endswith("zz_unknown_key added") or " renamed to " in desc:
            must_refuse = not key.startswith(("identification", "base_parameters["))
        else:
            must_refuse = must_refuse and not key.startswith(informational) and not any(d in key for d in derived)
        body = yaml.safe_dump(tree, sort_keys=False).encode()
    case = Case("model", desc, {"model.yaml": body},
                ["validate", "quickstart", "--set", "controller.model=identified:{dir}/model.yaml"])
    code, err = run_case(tmp_path, case.files, case.argv)
    assert not check_outcome(code, err, case), (desc, code, err[-3000:])


def test_fuzzing_stayed_within_memory():
    """Runs after the cases above: the process never grew past 2 GB (ru_maxrss is in kB on Linux)."""
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss < 2 * 1024**2
