"""Pure contact models (force a function of state, environment advanced by the given force) and
Hunt–Crossley contact (no force jump at impact)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import context

from impctl.controllers.cartesian import CartesianImpedance
from impctl.dynamics import RobotDynamics
from impctl.exceptions import ImpctlError
from impctl.model import load_robot
from impctl.references import ConstantReference
from impctl.sim.contact import HuntCrossleyPlane, MassSpringDamperPlane, SpringDamperPlane
from impctl.sim.plant import Plant
from impctl.sim.simulator import Simulator


def test_force_changes_no_state_and_advance_uses_the_force_it_is_given():
    plane = MassSpringDamperPlane(2.0, 1000.0, 20.0, [0, 0, 0], [0, 0, 1], contact_stiffness_npm=1e5)
    plane.s, plane.s_dot = 0.002, -0.01
    x_in = np.array([0.0, 0.0, -0.01])
    f_in = plane.force(x_in, np.zeros(3)).copy()
    # evaluations elsewhere (an integrator's stages) neither move the plane nor change f(x_in)
    for z in (-0.02, 0.01, -0.005):
        plane.force(np.array([0.0, 0.0, z]), np.array([0.0, 0.0, 0.3]))
    assert (plane.s, plane.s_dot) == (0.002, -0.01)
    np.testing.assert_array_equal(plane.force(x_in, np.zeros(3)), f_in)
    # m s̈ = f_n − k s − d ṡ with f_n the GIVEN force's normal part (semi-implicit Euler)
    plane.advance(1e-3, np.array([0.0, 0.0, 50.0]))
    acc = (50.0 - 1000.0 * 0.002 - 20.0 * -0.01) / 2.0
    assert plane.s_dot == pytest.approx(-0.01 + acc * 1e-3)
    assert plane.s == pytest.approx(0.002 + plane.s_dot * 1e-3)


class _StageProbing(MassSpringDamperPlane):
    """Evaluates the force at an unrelated state after every real evaluation (as an extra stage
    of some integrator would); a pure model gives the same trajectory as without the probes."""

    def __init__(self, *args, rng, **kwargs):
        super().__init__(*args, **kwargs)
        self.rng = rng

    def force(self, position_m, velocity_mps):
        out = np.array(super().force(position_m, velocity_mps))
        super().force(position_m + self.rng.normal(0, 0.01, 3), self.rng.normal(0, 0.5, 3))
        return out


@pytest.mark.parametrize("integrator", ["rk4", "semi_implicit_euler"])
def test_simulation_does_not_depend_on_extra_force_evaluations(integrator):
    robot = load_robot("ur10")
    q0 = robot.q_home
    p0 = RobotDynamics(robot).frame_placement(q0, robot.tool_frame).translation_m
    ref = ConstantReference(p0 + [0.0, 0.0, -0.02], space="cartesian")
    args = (5.0, 5e3, 20.0, p0 - [0.0, 0.0, 0.002], [0.0, 0.0, 1.0])
    runs = []
    for env in (MassSpringDamperPlane(*args), _StageProbing(*args, rng=np.random.default_rng(3))):
        ctrl = CartesianImpedance(context(robot, ref, duration_s=0.3), inertia=2.0, stiffness=[2000.0] * 3 + [200.0] * 3)
        sim = Simulator(Plant(robot), env, physics_dt_s=5e-4, control_dt_s=1e-3, integrator=integrator)
        runs.append(sim.run(ctrl, ref, q0, duration_s=0.3, rng=np.random.default_rng(0)))
    a, b = runs
    assert a.status == b.status == "ok"
    assert np.abs(a.wrench_true[:, 2]).max() > 5.0          # it did press on the moving plane
    assert np.abs(a.env_state[:, 0]).max() > 1e-4           # and moved it
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.env_state, b.env_state)


def _impact(plane, v0, h):
    """Force samples of a point pushed into the plane at constant speed v0 (m/s), step h (s)."""
    t = np.arange(0.0, 0.01, h)
    z = 0.002 - v0 * t                                      # reaches the surface at t = 2 ms
    return np.array([plane.force(np.array([0.0, 0.0, zi]), np.array([0.0, 0.0, -v0]))[2] for zi in z])


def test_hunt_crossley_has_no_force_jump_at_impact_kelvin_voigt_has():
    v0 = 0.5
    kv = SpringDamperPlane(1e4, 200.0, [0, 0, 0], [0, 0, 1])
    hc = HuntCrossleyPlane(1e4, 1.5, [0, 0, 0], [0, 0, 1], exponent=1.0)
    for h in (1e-4, 1e-5):
        f_kv, f_hc = _impact(kv, v0, h), _impact(hc, v0, h)
        first_kv = f_kv[np.nonzero(f_kv)[0][0]]
        assert first_kv >= 200.0 * v0                        # D δ̇₀ = 100 N at the first contact sample
        # Hunt–Crossley: the largest step between samples shrinks with h (continuous in time)
        assert np.abs(np.diff(f_hc)).max() < 1e4 * v0 * h * (1 + 1.5 * v0) * 1.01 + 1e-12
    assert np.abs(np.diff(_impact(hc, v0, 1e-5))).max() < 0.1        # N, where Kelvin–Voigt jumps 100 N


def _bounce(plane, v0, mass=1.0, h=2e-6):
    """Exit/entry speed ratio of a point mass dropped at v0 (m/s) onto the plane (RK4 in 1-D)."""
    def acc(x, v):
        return plane.force(np.array([0.0, 0.0, x]), np.array([0.0, 0.0, v]))[2] / mass

    x, v = 0.0, -v0
    for _ in range(200000):
        k1 = acc(x, v)
        k2 = acc(x + 0.5 * h * v, v + 0.5 * h * k1)
        k3 = acc(x + 0.5 * h * (v + 0.5 * h * k1), v + 0.5 * h * k2)
        k4 = acc(x + h * (v + 0.5 * h * k2), v + h * k3)
        x, v = x + h * (v + h / 6 * (k1 + k2 + k3)), v + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if x > 0 and v > 0:
            return v / v0
    raise AssertionError("no rebound")


def test_hunt_crossley_restitution_matches_lambda_3_1_minus_e_over_2_v0():
    # Hunt & Crossley: λ = 3(1 − e)/(2 v₀) gives a coefficient of restitution ≈ e for e near 1
    v0, e = 0.5, 0.95
    hc = HuntCrossleyPlane(1e5, 3 * (1 - e) / (2 * v0), [0, 0, 0], [0, 0, 1], exponent=1.5)
    assert _bounce(hc, v0) == pytest.approx(e, abs=0.005)
    assert _bounce(HuntCrossleyPlane(1e5, 0.0, [0, 0, 0], [0, 0, 1]), v0) == pytest.approx(1.0, abs=1e-4)


def test_hunt_crossley_checks_its_parameters():
    with pytest.raises(ImpctlError, match="stiffness must be > 0"):
        HuntCrossleyPlane(0.0, 1.0, [0, 0, 0], [0, 0, 1])
    with pytest.raises(ImpctlError, match="exponent must be >= 1"):
        HuntCrossleyPlane(1e4, 1.0, [0, 0, 0], [0, 0, 1], exponent=0.5)
    with pytest.raises(ImpctlError, match="damping λ must be >= 0"):
        HuntCrossleyPlane(1e4, -1.0, [0, 0, 0], [0, 0, 1])


def test_scenario_plane_with_hunt_crossley_contact(tmp_path):
    import yaml

    from impctl.build import build
    from impctl.exceptions import ScenarioError
    from impctl.loading import load_scenario

    doc = yaml.safe_load((__import__("pathlib").Path(__file__).resolve().parents[1] / "scenarios" /
                          "quickstart.yaml").read_text())
    doc["environment"] = {"kind": "plane", "stiffness_npm": 2e5, "contact_model": "hunt_crossley",
                          "exponent": 1.5, "hc_damping_spm": 0.3, "point_offset_m": [0, 0, -0.03],
                          "normal": [0, 0, 1]}
    path = tmp_path / "hc.yaml"
    path.write_text(yaml.safe_dump(doc))
    env = build(load_scenario(path)).simulator.environment
    assert isinstance(env, HuntCrossleyPlane) and env.exponent == 1.5 and env.damping == 0.3
    doc["environment"]["damping_nspm"] = 20.0
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ScenarioError, match="hc_damping_spm"):
        build(load_scenario(path))
