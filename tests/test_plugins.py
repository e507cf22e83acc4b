"""Third-party components through entry points: tests/plugins holds a package that registers a
controller and a reference (its ``.dist-info/entry_points.txt`` is what pip writes), and a
scenario that uses them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from impctl import registry
from impctl.build import check
from impctl.experiment import run_scenario
from impctl.loading import load_scenario
from impctl.schema import json_schema

PLUGINS = Path(__file__).parent / "plugins"


@pytest.fixture
def example_plugin(monkeypatch):
    monkeypatch.syspath_prepend(str(PLUGINS))
    registry.reload_plugins()
    yield
    monkeypatch.undo()
    registry.reload_plugins()


def test_a_third_party_controller_and_reference_run_from_a_scenario(example_plugin, tmp_path):
    assert "example_joint_spring" in registry.names("controller")
    assert "example_hold" in registry.names("reference")
    scenario = load_scenario(PLUGINS / "plugin_scenario.yaml")
    check(scenario)
    result = run_scenario(scenario, tmp_path, viewer=False, plots=False)
    assert result.summary["status"] == "ok", result.summary.get("status_reason")
    traj = result.trajectories[""]
    err = np.linalg.norm(traj.info["spring_error"], axis=1)
    assert err[-1] < 0.2 * err[0]  # the spring pulls the arm towards the held position
    # its parameters are checked from its constructor, like a built-in controller's
    with pytest.raises(Exception, match=r"controller\.params\.stifness: unknown parameter of 'example_joint_spring'"):
        load_scenario(PLUGINS / "plugin_scenario.yaml", ["controller.params.stifness=1"])
    # and the exported JSON Schema knows them
    rules = json_schema()["$defs"]["Controller"]["allOf"]
    spring = next(r for r in rules if r["if"]["properties"]["type"]["const"] == "example_joint_spring")
    assert spring["then"]["properties"]["params"]["required"] == ["stiffness_nmprad"]


def test_without_the_package_the_names_are_unknown():
    assert "example_joint_spring" not in registry.names("controller")
    with pytest.raises(Exception, match="reference.kind: got 'example_hold'; accepted: "):
        load_scenario(PLUGINS / "plugin_scenario.yaml")
