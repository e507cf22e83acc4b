"""What a run writes by default, and ``impctl plot DIR [--trials ...]`` (issue #17)."""

from __future__ import annotations

import json
import re
import shutil

import pytest

from impctl.cli import main
from impctl.exceptions import ImpctlError
from impctl.outputs import select_trials, shown_trial_keys
from impctl.rundir import MANIFEST_NAME, RunDirectory

TRIALS = 12  # > 10: the old rule also drew every 10th trial (k = 10 here is neither first, best nor last)


@pytest.fixture(scope="module")
def learning_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("li_ge_free")
    rc = main(["run", "li_ge_free", "--out", str(out), "--no-viewer", "--set", f"learner.trials={TRIALS}",
               "--set", "simulation.duration_s=0.3", "--set", "reference.duration=0.3"])
    assert rc in (0, 1)
    summary = json.loads((out / "summary.json").read_text())
    return out, summary


def _per_trial_pngs(out):
    return sorted(p.name for p in out.glob("impedance_error_*.png"))


def test_default_run_writes_per_trial_figures_only_for_first_best_last(learning_run):
    out, summary = learning_run
    assert summary["metrics"]["trials_run"] == TRIALS
    first, last = summary["trials"][0]["k"], summary["trials"][-1]["k"]
    best = summary["metrics"]["best_trial"]
    shown = {first, last} | ({best} if best is not None else set())
    assert _per_trial_pngs(out) == sorted(f"impedance_error_trial_{k:03d}.png" for k in shown)
    # the overview figures are there, and every trial is kept in trajectory.npz (keep_trials: all)
    assert (out / "tracking.png").is_file() and (out / "metrics_per_trial.png").is_file()
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert set(manifest["files"]) == {p.name for p in out.iterdir() if not p.name.startswith(".")}


def test_plot_writes_the_asked_trials_figures_and_records_them(learning_run, capsys, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(learning_run[0], out)
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir() if not p.name.startswith(".")}
    assert "impedance_error_trial_003.png" not in before
    assert main(["plot", str(out), "--trials", "3"]) == 0
    assert "impedance_error_trial_003.png" in capsys.readouterr().out
    after = {p.name: p.stat().st_mtime_ns for p in out.iterdir() if not p.name.startswith(".")}
    assert set(after) == set(before) | {"impedance_error_trial_003.png"}
    assert all(after[name] == mtime for name, mtime in before.items())  # nothing else rewritten
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["status"] == "complete"
    assert set(manifest["files"]) == set(after)
    # a second run into the folder removes what plot added (it is in the manifest)
    with RunDirectory(out):
        pass
    assert not (out / "impedance_error_trial_003.png").exists()
    assert not (out / "summary.json").exists()


@pytest.mark.parametrize("argv, message", [
    (["--trials", "x"], "'x' is not a trial"),
    (["--trials", "0"], "'0' is not a trial"),
    (["--trials", "3,,4"], "empty entry"),
    (["--trials", "all,3"], "cannot be combined"),
    (["--trials", "99"], "trial 99 was not run (the run has trials 1-12)"),
])
def test_plot_bad_trials_exit_2(learning_run, argv, message, capsys):
    out, _ = learning_run
    assert main(["plot", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_plot_refuses_a_folder_that_is_not_a_run(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("x")
    assert main(["plot", str(tmp_path)]) == 2
    assert "is not a results directory: summary.json is missing" in capsys.readouterr().err
    assert main(["plot", str(tmp_path / "nope")]) == 2
    assert "no such folder" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]  # no lock, no manifest left


def test_plot_refuses_a_folder_in_use_or_a_damaged_run(learning_run, capsys, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(learning_run[0], out)
    with RunDirectory(out, adding=True):  # another run's lock (flock: per open file description)
        assert main(["plot", str(out)]) == 2
    assert "in use by another impctl run" in capsys.readouterr().err
    (out / "trajectory.npz").write_bytes(b"")
    assert main(["plot", str(out)]) == 2
    assert "trajectory.npz: not a trajectory file written by impctl run" in capsys.readouterr().err


def _summary(ks, best):
    return {"trials": [{"k": k} for k in ks], "metrics": {"best_trial": best}}


def test_select_trials_names_numbers_and_all():
    keys = [f"trial_{k:03d}" for k in range(1, 11)]
    s = _summary(range(1, 11), 4)
    assert select_trials(s, keys, "last, first,best,4") == ["trial_001", "trial_004", "trial_010"]
    assert select_trials(s, keys, "ALL") == keys
    assert shown_trial_keys(s, keys) == ["trial_001", "trial_004", "trial_010"]
    kept = ["trial_001", "trial_004", "trial_010"]  # keep_trials: first_best_last
    with pytest.raises(ImpctlError, match=r"trial 5 was not kept .*kept: 1, 4, 10.*keep_trials=all"):
        select_trials(s, kept, "5")
    with pytest.raises(ImpctlError, match="no best trial"):
        select_trials(_summary([1, 2], None), ["trial_001", "trial_002"], "best")
    single = {"trials": [], "metrics": {}}
    assert select_trials(single, [""], "all") == [""]
    with pytest.raises(ImpctlError, match="single run"):
        select_trials(single, [""], "1")


def test_adding_keeps_the_manifest_and_marks_a_failure_incomplete(tmp_path):
    with RunDirectory(tmp_path) as rd:
        (tmp_path / "summary.json").write_text("{}")
        rd.record(tmp_path / "summary.json")
    with pytest.raises(RuntimeError):
        with RunDirectory(tmp_path, adding=True) as rd:
            (tmp_path / "a.png").write_bytes(b"")
            raise RuntimeError("plotting failed")
    manifest = json.loads((tmp_path / MANIFEST_NAME).read_text())
    assert manifest["files"] == ["summary.json"] and manifest["status"] == "incomplete"
    with RunDirectory(tmp_path):  # the next run cleans by output names, a.png included
        pass
    assert not (tmp_path / "a.png").exists()


def test_plot_workers_write_the_same_files_as_one_process(learning_run, tmp_path):
    from impctl.outputs import PlotWriter, load_results

    summary, trajectories = load_results(learning_run[0])
    some = dict(trials=["trial_001", "trial_002", "trial_003"], overview=False)  # three cheap figures
    serial = PlotWriter(tmp_path / "serial", summary, trajectories, workers=0, **some).start().wait()
    calls = []
    parallel = PlotWriter(tmp_path / "parallel", summary, trajectories, workers=2, **some,
                          progress=lambda i, n, name: calls.append((i, n, name))).start().wait()
    assert [p.name for p in parallel] == [p.name for p in serial] == [
        f"impedance_error_trial_00{k}.png" for k in (1, 2, 3)]
    for a, b in zip(serial, parallel):
        assert a.read_bytes() == b.read_bytes(), a.name
    assert sorted(i for i, _, _ in calls) == list(range(1, calls[0][1] + 1))  # one line per figure


def test_a_failing_plot_worker_fails_the_writer(learning_run, tmp_path, monkeypatch):
    from impctl.outputs import PlotWriter, load_results
    from impctl.viz import plots

    def broken(summary):
        raise ValueError("metrics figure broken")

    monkeypatch.setattr(plots, "figure_metrics_per_trial", broken)  # the forked workers inherit it
    summary, trajectories = load_results(learning_run[0])
    monkeypatch.setattr(plots, "figure_tracking", lambda *a: None)  # nothing else to draw
    with pytest.raises(ValueError, match="metrics figure broken"):
        PlotWriter(tmp_path, summary, trajectories, workers=2, trials=[]).start().wait()


# --- the output worker (impctl.outputs.OutputWorker): a learning run's figures and viewer.html,
# prepared while the trials run -------------------------------------------------------------------

SHORT = ["simulation.duration_s=0.3", "reference.duration=0.3", "learner.trials=4"]


def _run_li_ge(out, monkeypatch=None, worker=True, sets=()):
    from impctl import outputs
    from impctl.experiment import run_scenario
    from impctl.scenario import load_scenario

    if not worker:
        monkeypatch.setattr(outputs, "may_fork_worker", lambda: False)
    return run_scenario(load_scenario("li_ge_free", [*SHORT, *sets]), out)


def test_the_output_worker_writes_the_same_files_as_the_run_itself(tmp_path, monkeypatch):
    from impctl.outputs import may_fork_worker

    if not may_fork_worker():
        pytest.skip("this process may not fork an output worker (threads, one core, or a pool worker)")
    with_worker = _run_li_ge(tmp_path / "worker")
    alone = _run_li_ge(tmp_path / "alone", monkeypatch, worker=False)
    names = sorted(p.name for p in with_worker.files)
    assert names == sorted(p.name for p in alone.files)
    assert {"viewer.html", "tracking.png", "metrics_per_trial.png", "impedance_error_trial_001.png"} <= set(names)
    for name in names:
        if name.endswith(".png"):  # the same pixels, wherever they were drawn
            assert (tmp_path / "worker" / name).read_bytes() == (tmp_path / "alone" / name).read_bytes(), name
    # the same page (meshcat names its objects with time-based UUIDs: compare the trials it offers)
    pages = [(tmp_path / d / "viewer.html").read_text() for d in ("worker", "alone")]
    options = [re.findall(r'<option value="([^"]+)">([^<]+)</option>', page) for page in pages]
    assert options[0] == options[1] and len(options[0]) >= 2, options  # first, best, last
    manifest = json.loads((tmp_path / "worker" / MANIFEST_NAME).read_text())
    assert manifest["status"] == "complete" and set(manifest["files"]) == set(names)


def test_a_failure_in_the_output_worker_fails_the_run_with_its_message(tmp_path):
    from impctl.outputs import OutputError, may_fork_worker
    from impctl.viz import plots

    if not may_fork_worker():
        pytest.skip("this process may not fork an output worker")
    original = plots.figure_metrics_per_trial
    plots.figure_metrics_per_trial = lambda summary: 1 / 0  # the forked worker inherits it
    try:
        with pytest.raises(OutputError, match="ZeroDivisionError: division by zero"):
            _run_li_ge(tmp_path)
    finally:
        plots.figure_metrics_per_trial = original
    manifest = json.loads((tmp_path / MANIFEST_NAME).read_text())
    assert manifest["status"] == "incomplete"  # the next run into the folder cleans it by output names
    assert (tmp_path / "trajectory.npz").is_file()  # what was finished stays


def test_an_output_worker_that_dies_is_reported_with_its_exit_code(tmp_path, monkeypatch):
    import os

    from impctl import outputs

    if not outputs.may_fork_worker():
        pytest.skip("this process may not fork an output worker")
    monkeypatch.setattr(outputs, "_finish", lambda *args: os._exit(3))  # dies at the end, as if killed
    with pytest.raises(outputs.OutputError, match=r"ended before writing them \(exit code 3\)"):
        _run_li_ge(tmp_path)


def test_figures_drawn_early_are_written_at_the_end_and_not_drawn_again(learning_run, tmp_path):
    from impctl.outputs import _finish, load_results

    summary, trajectories = load_results(learning_run[0])
    job = {"plots": True, "viewer": False}
    messages = []
    early = {"impedance_error_trial_001.png": b"drawn while the trials ran"}
    written = _finish(tmp_path, job, summary, trajectories, early, lambda *m: messages.append(m))
    assert (tmp_path / "impedance_error_trial_001.png").read_bytes() == b"drawn while the trials ran"
    assert sorted(p.name for p in written) == sorted(p.name for p in learning_run[0].glob("*.png"))
    n = len([m for m in messages if m[0] == "progress"])
    assert n and messages[-1][1].startswith(f"plot {n}/{n} ")  # one progress line per figure
