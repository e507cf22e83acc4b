"""Typed contracts: controllers declare what they log; learners name the protocols they need."""

from __future__ import annotations

import numpy as np
import pytest

from impctl import registry
from impctl.build import build
from impctl.cli import main
from impctl.controllers.base import AcceptsFeedforward, AcceptsFriction, TracksForce
from impctl.exceptions import ScenarioError
from impctl.loading import load_document, load_scenario
from impctl.logged import ROLES, find
from impctl.resources import bundled_scenarios
from impctl.schema import Scenario
from impctl.trajectory import load_trajectories, save_trajectories

# every bundled run scenario but duan_doll_box (the same controller as duan_placement, 3x the learning)
RUN_SCENARIOS = sorted(n for n, p in bundled_scenarios().items()
                       if "identification:" not in p.read_text() and n != "duan_doll_box")


@pytest.mark.parametrize("name", RUN_SCENARIOS)
def test_logged_quantities_are_the_declared_ones(name, tmp_path):
    """Every key a controller logs is declared (name, rank, fixed sizes), and nothing else is."""
    doc = load_document(bundled_scenarios()[name])
    assert isinstance(doc, Scenario)
    doc = Scenario.from_dict({**doc.to_dict(), "simulation": {**doc.to_dict()["simulation"],
                                                            "duration_s": 5 * doc.simulation.control_dt_s}})
    exp = build(doc)
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, exp.v0, duration_s=doc.simulation.duration_s,
                             rng=np.random.default_rng(0))
    declared = {entry.name: entry for entry in type(exp.controller).logged}
    sensors = {"q_measured", "v_measured", "tau_applied"} & set(traj.info)  # the simulator's own (impctl.logged.SENSOR_LOGGED)
    # and the flexible-joint plant's actuator logs (impctl.sim.flexible.LOGGED)
    sensors |= {entry.name for entry in getattr(exp.simulator.plant, "logged", ())}
    assert set(traj.info) - sensors == set(declared), (set(traj.info) ^ set(declared))
    assert {e["name"] for e in traj.metadata["logged"]} == set(declared) | sensors
    for key, values in traj.info.items():
        if key in sensors:
            continue
        shape = np.shape(values)[1:]
        entry = declared[key]
        assert len(shape) == len(entry.shape), (key, shape, entry.shape)
        for got, want in zip(shape, entry.shape):
            if isinstance(want, int):
                assert got == want, (key, shape, entry.shape)
            elif want == "nv":
                assert got == exp.robot.nv, (key, shape)
        assert entry.unit, key
    # the declarations travel with the trajectory (the viewer and plots read files)
    path = tmp_path / "t.npz"
    save_trajectories(path, traj)
    again = load_trajectories(path)[""]
    for entry in declared.values():
        if entry.role is not None:
            np.testing.assert_array_equal(find(again, entry.role), traj.info[entry.name])


def test_every_registered_controller_declares_its_log():
    for name in registry.names("controller"):
        cls = registry.lookup("controller", name)
        assert cls.logged, f"controller {name!r} declares no logged quantities"
        assert all(entry.role is None or entry.role in ROLES for entry in cls.logged)


def test_protocols_match_the_controllers():
    lookup = registry.lookup
    assert issubclass(lookup("controller", "pd_gravity"), AcceptsFeedforward)
    assert issubclass(lookup("controller", "joint_impedance"), AcceptsFeedforward)
    assert not issubclass(lookup("controller", "cartesian_impedance"), AcceptsFeedforward)
    assert issubclass(lookup("controller", "roveda_friction_impedance"), AcceptsFriction)
    assert not issubclass(lookup("controller", "cartesian_impedance"), AcceptsFriction)
    assert issubclass(lookup("controller", "roveda_force_tracking_impedance"), TracksForce)
    assert not issubclass(lookup("controller", "roveda_friction_impedance"), TracksForce)


def test_a_learner_with_the_wrong_controller_is_refused_before_running(capsys):
    err = []
    for overrides, message in [
        (["learner={type: p_ilc, trials: 2}"],
         "learner.type: learner 'p_ilc' needs a controller that is AcceptsFeedforward (impctl.controllers.base); "
         "controller 'cartesian_impedance' is not"),
        (["learner={type: roveda_force_tracking, trials: 2}"],
         "learner.type: learner 'roveda_force_tracking' needs a controller that is TracksForce"),
    ]:
        args = ["validate", "quickstart"]
        for o in overrides:
            args += ["--set", o]
        assert main(args) == 2
        err.append(capsys.readouterr().err.strip())
        assert message in err[-1], err[-1]
    with pytest.raises(ScenarioError, match="AcceptsFriction"):
        build(load_scenario("quickstart", ["learner={type: roveda_friction, trials: 2}"]))


def test_the_runner_and_viewer_read_the_declared_desired_path():
    """Duan's controller generates its own x_d: the tracking metric is against it (role
    desired_tool_position), not against the placeholder reference."""
    from impctl.experiment import trial_metrics

    doc = load_scenario("duan_placement", ["simulation.duration_s=0.5"])
    exp = build(doc)
    traj = exp.simulator.run(exp.controller, exp.reference, exp.q0, exp.v0, duration_s=0.5,
                             rng=np.random.default_rng(0))
    own = find(traj, "desired_tool_position")
    assert own is not None and not np.allclose(own, traj.desired_position)
    m = trial_metrics(traj, doc.task.model_dump())
    err = np.linalg.norm(own - traj.tool_position, axis=1)
    assert m["position_error_max_m"] == pytest.approx(err.max())
