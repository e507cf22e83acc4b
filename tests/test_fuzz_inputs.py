"""Property-based fuzzing of every input format (issue #15): mutated bundled scenarios, robot logs
and identified-model files. The invariant: exit 0, or exit 2 with one bounded message — never a
traceback — and an unknown key or a non-finite number is never accepted.

Cheap by design (a few hundred cases, mostly ``impctl validate`` in-process): the long run with
memory limits, hang detection, signals and concurrent runs is ``benchmarks/fuzz_inputs.py``.
The Duan scenarios (seconds per build) and the YAML-loader mutations (non-UTF-8, non-string keys,
duplicate keys, alias bombs: owned by the loader's rewrite, issue #13) are fuzzed there only.
"""

from __future__ import annotations

import contextlib
import io
import resource
import signal

import pytest
import yaml
from fuzz_strategies import Case, check_outcome, load_bundled, log_case, text_mutation, tree_mutation
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from impctl.cli import main
from impctl.resources import bundled_scenarios

CHEAP = [n for n in bundled_scenarios() if not n.startswith("duan_") and n != "ur10_identification"]
LOADER_OPS = ("non-UTF-8", "non-string", "duplicated", "alias", "%YAML")  # issue #13's loader


class _Hang(BaseException):
    pass


def _alarm(signum, frame):
    raise _Hang


def run_case(tmp_path, files: dict[str, bytes], argv: list[str], timeout_s: int = 60) -> tuple[int, str]:
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    argv = [a.replace("{dir}", str(tmp_path)) for a in argv]
    err = io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout_s)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code = main(argv)
    except _Hang:
        pytest.fail(f"hang: {argv} did not finish in {timeout_s} s")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return code, err.getvalue()


FUZZ = settings(max_examples=15, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                       HealthCheck.data_too_large])


@pytest.mark.parametrize("name", CHEAP)
@FUZZ
@given(data=st.data())
def test_mutated_scenarios_validate_or_refuse_cleanly(tmp_path, name, data):
    raw, text = load_bundled(name)
    tree, desc, must_refuse, key = data.draw(tree_mutation(raw), label="mutation")
    body = yaml.safe_dump(tree, sort_keys=False, allow_unicode=True).encode()
    case = Case("scenario", f"{name}: {desc}", {"s.yaml": body}, ["validate", "{dir}/s.yaml"], must_refuse, key)
    code, err = run_case(tmp_path, case.files, case.argv)
    assert not check_outcome(code, err, case), (case.description, code, err[-3000:])


@pytest.mark.parametrize("name", CHEAP[:4])
@settings(FUZZ, max_examples=8)
@given(data=st.data())
def test_mutated_yaml_text_validates_or_refuses_cleanly(tmp_path, name, data):
    _, text = load_bundled(name)
    body, desc = data.draw(text_mutation(text), label="text mutation")
    if any(op in desc for op in LOADER_OPS) or b"\xe9\xff" in body:
        return  # the loader's hardening (issue #13): fuzzed in benchmarks/fuzz_inputs.py
    case = Case("yaml", f"{name}: {desc}", {"s.yaml": body}, ["validate", "{dir}/s.yaml"])
    code, err = run_case(tmp_path, case.files, case.argv)
    assert not check_outcome(code, err, case), (case.description, code, err[-3000:])


@settings(FUZZ, max_examples=15)
@given(data=st.data())
def test_mutated_logs_identify_or_refuse_cleanly(tmp_path, data):
    fname, blob, desc = data.draw(log_case(), label="log")
    case = Case("log", desc, {fname: blob}, ["identify", "{dir}/" + fname, "--out", "{dir}/out"])
    code, err = run_case(tmp_path, case.files, case.argv)
    assert not check_outcome(code, err, case), (case.description, code, err[-3000:])
    if code == 0:  # a consistent results folder: every file of the manifest, nothing else
        import json

        manifest = json.loads((tmp_path / "out" / ".impctl-run.json").read_text())
        present = {p.name for p in (tmp_path / "out").iterdir() if not p.name.startswith(".")}
        assert manifest["status"] == "complete" and set(manifest["files"]) == present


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
        if any(op in desc for op in LOADER_OPS) or b"\xe9\xff" in body:
            return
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
    """Runs last in this module: the process never grew past 2 GB over all cases above."""
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss < 2 * 1024**2  # kB
