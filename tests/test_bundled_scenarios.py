"""Every bundled scenario runs as shipped through the CLI, with its default outputs.

This is ``for s in $(impctl list --scenarios); do impctl run $s; done`` (the README's loop),
shortened only through ``--set`` on durations and trial counts: plots and the viewer stay
on, as a user gets them. Each run must exit 0 and leave a complete results folder whose
``viewer.html`` carries the scene (the robot, one animated node per shown trial). The
full-length runs are timed in the closing note of issue #18, not here.
"""

from __future__ import annotations

import base64
import html.parser
import json
import re
import zlib
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
import yaml

from impctl import cli
from impctl.resources import bundled_scenarios
from impctl.trajectory import load_trajectories
from impctl.units import metric_unit, units_of

# --set overrides per kind of scenario: durations and trial counts only, never outputs
LEARNING = ["learner.trials=2", "simulation.duration_s=0.5"]  # first and last; best is one of them
SHORT = {
    "duan_doll_box": ["simulation.duration_s=1.5"],  # cost: the OS-ELM learning in the constructor
    "duan_placement": ["simulation.duration_s=1.5"],
    "jung_hsia_free": ["simulation.duration_s=2"],  # 60 s runs in benchmarks/jung_hsia_reproduction.py
    "jung_hsia_ur10": ["simulation.duration_s=2"],
    "jung_hsia_varying_ke": ["simulation.duration_s=2"],
    "jung_hsia_wall": ["simulation.duration_s=2"],
    "huang_chien_contact": ["simulation.duration_s=1"],  # 60 s of FAT adaptation: benchmarks/
    "huang_chien_free": ["simulation.duration_s=1"],
    "huang_chien_known_free": ["simulation.duration_s=1"],
    "huang_chien_ur10": ["simulation.duration_s=0.5"],  # 0.25 ms physics steps (stiff wrist springs)
    "huang_chien_ur10_rigid": ["simulation.duration_s=0.5"],
    "li_ge_baseline_contact": LEARNING,
    "li_ge_baseline_free": LEARNING,
    "li_ge_contact": LEARNING,
    "li_ge_free": LEARNING,
    "li_ge_ur10_joint": LEARNING,
    "planar2dof_ilc": LEARNING,
    "quickstart": ["simulation.duration_s=1.5"],
    # full 10 s trials: contact comes at 3 s, and the learner's exit condition (Remark 3) is met in
    # trial 2 (a shorter trial never touches and the run is honestly "not_converged")
    "ur10_force_tracking": ["learner.trials=2"],
    "ur10_friction_learning": ["learner.trials=2", "simulation.duration_s=3"],
    "ur10_identification": ["identification.training.duration_s=8", "identification.validation.duration_s=4"],
}
"""Unknown (newly bundled) scenarios run at full length: add them here only if they are slow."""
# Honest statuses other than ok (impctl.outcome; exit code 1). ur10_friction_learning: the paper's
# iteration 1 imposes Table IV's friction on a plant with Table I's; it over-compensates (P ≈ 60–140x
# P(0), actuators saturated in ≈ 98 % of the samples), the learner's divergence rule flags it and halves
# G (Roveda III-A) — the run is "degraded" (1 of N trials diverged), its best trial is the result.
# huang_chien_ur10_rigid: the rigid-model baseline on elastic harmonic-drive joints saturates its
# torque limits in ≈ 48 % of the first 0.5 s ("failed") and diverges at 2.0 s of the full 4 s run
# (benchmarks/huang_chien_reproduction.py, section 5): the measured failure the scenario exists to show.
NOT_OK = {"ur10_friction_learning": "degraded", "huang_chien_ur10_rigid": "failed"}


def _scenario_names() -> list[str]:
    return sorted(bundled_scenarios())


def test_list_scenarios_prints_every_bundled_name_one_a_line(capsys):
    assert cli.main(["list", "--scenarios"]) == 0
    assert capsys.readouterr().out.split("\n") == [*_scenario_names(), ""]


class _PageParser(html.parser.HTMLParser):
    """Collects the title and the inline scripts of a page (an HTML syntax check on the way)."""

    def __init__(self):
        super().__init__()
        self.tags: list[str] = []
        self.title = ""
        self.scripts: list[str] = []
        self._in = None

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self._in = tag

    def handle_endtag(self, tag):
        self._in = None

    def handle_data(self, data):
        if self._in == "title":
            self.title += data
        elif self._in == "script":
            self.scripts.append(data)


def _decode(cmd: dict):
    import umsgpack

    raw = base64.b64decode(cmd["d"])
    return umsgpack.unpackb(zlib.decompress(raw) if cmd["z"] else raw)


def _check_viewer_page(path: Path, name: str, shown_keys: list[str]) -> None:
    page = _PageParser()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    assert page.title == name
    assert {"html", "head", "body", "script", "title"} <= set(page.tags)
    script = "\n".join(page.scripts)
    assert "MeshCat.Viewer" in script
    data = json.loads(re.search(r"const IMPCTL_DATA = (\{.*?\});\n", script, re.S).group(1))
    commands = json.loads(re.search(r"const IMPCTL_COMMANDS = (\{.*?\});\n", script, re.S).group(1))
    assert [t["key"] for t in data["trials"]] == shown_keys
    assert all(t["n_frames"] > 1 and t["duration_s"] > 0 for t in data["trials"])
    scene = [_decode(c) for c in commands["scene"]]
    robot_meshes = [c for c in scene if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/")]
    assert robot_meshes, "the page draws the robot"
    paths = {c["path"] for c in scene if c["type"] == "set_object"}
    for t in data["trials"]:
        assert any(p.startswith(f"/meshcat/{t['node']}/") for p in paths), f"no path drawn for {t['key']}"
        anim = _decode(commands["animations"][t["key"]])
        assert anim["type"] == "set_animation" and anim["animations"]


@pytest.mark.parametrize("name", _scenario_names())
def test_bundled_scenario_runs_with_default_outputs(name, tmp_path, capsys):
    out = tmp_path / name
    argv = ["run", name, "--out", str(out)]
    for assignment in SHORT.get(name, []):
        argv += ["--set", assignment]
    code = cli.main(argv)
    captured = capsys.readouterr()
    assert code == (1 if name in NOT_OK else 0), captured.err
    assert captured.err.count("Traceback") == 0
    files = {p.name for p in out.iterdir()}
    pngs = sorted(p for p in out.iterdir() if p.suffix == ".png")
    assert pngs, f"no plots in {sorted(files)}"
    for png in pngs:  # every figure is a readable image with content
        image = matplotlib.image.imread(png)
        assert image.shape[0] > 100 and image.shape[1] > 100 and np.ptp(image[..., :3]) > 0, png.name
    summary = json.loads((out / "summary.json").read_text())
    if "identification" in yaml.safe_load(bundled_scenarios()[name].read_text()):
        assert {"model.yaml", "identified_parameters.yaml", "validation.md", "validation.json",
                "training_data.npz", "validation_data.npz"} <= files
        assert summary["n_base_parameters"] > 0 and summary["files"]
        assert all(Path(f).is_file() for f in summary["files"].values())
        # the phases are reported on stderr with the elapsed time, in order
        phases = re.findall(r"^identify \[\s*[\d.]+ s\] (\w[\w ]*?):", captured.err, re.M)
        assert phases == ["data generation", "data generation", "fit", "validation", "report"], captured.err
        return
    assert {"summary.json", "trajectory.npz", "viewer.html"} <= files
    expected = NOT_OK.get(name, "ok")
    assert summary["status"] == expected, summary.get("status_reason")
    assert f"status: {expected}" in captured.out
    if expected != "ok":
        assert summary["status_reason"] and all(t.get("reason") for t in summary["trials"] if t["status"] != "ok")
    # every numeric metric written has a unit in the one table (impctl/units.py)
    for record in [summary["metrics"], *summary["trials"]]:
        for key, value in record.items():
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                assert metric_unit(key) is not None, f"{name}: metric {key!r} has no unit in impctl/units.py"
    assert summary["units"] == units_of(summary["metrics"], *summary["trials"])
    trajectories = load_trajectories(out / "trajectory.npz")
    if summary["trials"]:
        ks = [t["k"] for t in summary["trials"]]
        wanted = sorted({ks[0], summary["metrics"]["best_trial"], ks[-1]})
        shown = [f"trial_{k:03d}" for k in wanted]
        assert set(shown) <= set(trajectories)
    else:
        shown = [""]
    _check_viewer_page(out / "viewer.html", name, shown)
