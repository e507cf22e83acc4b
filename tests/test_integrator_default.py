"""The default integrator conserves energy on a free swing, and every bundled scenario states its
integrator (issue #12: the choice is per scenario, for accuracy)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from impctl.build import build
from impctl.dynamics import RobotDynamics
from impctl.resources import bundled_scenarios
from impctl.schema import Scenario
from impctl.sim.contact import FreeSpace
from impctl.sim.plant import Plant
from impctl.sim.simulator import Simulator

SWING_S = 5.0
# the free WAM's energy may wander by 1 mJ over the 5 s swing (peak kinetic energy ~23 J):
# semi-implicit Euler, not symplectic for a configuration-dependent M(q), drifts by joules there
DRIFT_J = 1e-3


def _minimal_scenario() -> Scenario:
    """A scenario that does not name an integrator: it gets the schema's default."""
    return Scenario.from_dict({
        "name": "free_swing",
        "robot": {"name": "wam_4dof"},
        "reference": {"kind": "constant", "space": "joint", "position": "current"},
        "controller": {"type": "pd_gravity", "model": "nominal", "params": {"kp": 1.0, "kd": 1.0}},  # unused: the swing is torque-free,
        "simulation": {"duration_s": SWING_S},
    })


def _energy_drift_j(integrator: str, h: float = 1e-3) -> float:
    exp = build(_minimal_scenario())
    robot = exp.plant_robot
    # no friction and no joint damping: the total energy is a constant of the motion
    sim = Simulator(Plant(robot, joint_damping=False), FreeSpace(), physics_dt_s=h, control_dt_s=h,
                    integrator=integrator)
    dyn = RobotDynamics(robot)
    q0 = np.asarray(robot.q_home, dtype=float) + np.array([0.3, 0.8, 0.2, 0.5])
    sim.reset(q0, seed=0)
    tau = np.zeros(robot.nv)
    energy = []
    for _ in range(int(round(SWING_S / h))):
        truth = sim.true_state()
        energy.append(dyn.kinetic_energy(truth.q, truth.v) + dyn.potential_energy(truth.q))
        assert sim.step(tau).status == "ok"
    e = np.array(energy)
    return float(np.abs(e - e[0]).max())


def test_the_default_integrator_conserves_the_energy_of_a_free_swing():
    integrator = build(_minimal_scenario()).simulator.integrator
    drift = _energy_drift_j(integrator)
    assert drift < DRIFT_J, (integrator, drift)


def test_the_drift_bound_tells_semi_implicit_euler_apart():
    # the bound is not met by construction: the first-order step misses it by three orders
    assert _energy_drift_j("semi_implicit_euler") > 1000 * DRIFT_J


@pytest.mark.parametrize("name", sorted(bundled_scenarios()))
def test_every_bundled_scenario_states_its_integrator(name):
    raw = yaml.safe_load(bundled_scenarios()[name].read_text(encoding="utf-8"))
    assert "integrator" in raw.get("simulation", {}), f"{name}: simulation.integrator is not stated"
