"""robot_models/puma560_3dof against independent computations (plain pinocchio + numpy).

* forward kinematics of every link frame and the tool against a numpy product of the
  standard DH matrices of the PUMA 560 (Corke, mdl_puma560), typed here again;
* gravity torques at two poses against sums worked out by hand (numbers in the README);
* the lumped link-3 inertial against a numpy lumping of the Armstrong–Khatib–Burdick links 3–6
  (written here again, not imported from generate_urdf.py);
* the committed URDF is what generate_urdf.py writes.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

DIR = Path(__file__).resolve().parents[1] / "robot_models" / "puma560_3dof"
URDF = DIR / "puma560_3dof.urdf"
G = 9.81

# standard DH (d, a, alpha) of the PUMA 560, Corke mdl_puma560
DH = [(0.0, 0.0, np.pi / 2), (0.0, 0.4318, 0.0), (0.15005, 0.0203, -np.pi / 2),
      (0.4318, 0.0, np.pi / 2), (0.0, 0.0, -np.pi / 2), (0.0, 0.0, 0.0)]


def _A(d, a, alpha, theta):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1]])


@pytest.fixture(scope="module")
def puma():
    model = pin.buildModelFromUrdf(str(URDF))
    model.gravity.linear = np.array([0.0, 0.0, -G])
    return model, model.createData()


def test_structure(puma):
    model, _ = puma
    assert model.nq == 3 and model.nv == 3
    assert list(model.names)[1:] == ["puma_j1", "puma_j2", "puma_j3"]
    np.testing.assert_allclose(np.rad2deg(model.lowerPositionLimit), [-160, -45, -225])
    np.testing.assert_allclose(np.rad2deg(model.upperPositionLimit), [160, 225, 45])
    assert model.existFrame("tool")


def test_forward_kinematics_equals_dh_product(puma):
    model, data = puma
    rng = np.random.default_rng(3)
    poses = [np.zeros(3), np.array([0.0, np.pi / 2, 0.0]), *rng.uniform(-2.5, 2.5, (6, 3))]
    for q in poses:
        pin.framesForwardKinematics(model, data, q)
        T = np.eye(4)
        for i in range(3):
            T = T @ _A(*DH[i], q[i])
            M = data.oMf[model.getFrameId(f"puma_link{i + 1}")]
            np.testing.assert_allclose(M.homogeneous, T, atol=1e-12)
        # locked wrist (q4 = q5 = q6 = 0): the tool is frame 6 of the 6-DOF table
        T6 = T @ _A(*DH[3], 0.0) @ _A(*DH[4], 0.0) @ _A(*DH[5], 0.0)
        np.testing.assert_allclose(data.oMf[model.getFrameId("tool")].homogeneous, T6, atol=1e-12)


def test_gravity_torque_by_hand(puma):
    """Holding torques g(q) (N·m): τ_j = g Σ_k m_k x_k with x_k the horizontal lever of CoM k
    about joint j's axis (−y0 for joints 2, 3 when q1 = 0); CoM positions worked by hand."""
    model, data = puma
    m2, m3, m4, m5, m6 = 17.4, 4.8, 0.82, 0.34, 0.09
    # q = 0: upper arm along +x0, forearm up. CoM x: link 2 0.4318 − 0.3638 = 0.068;
    # link 3 0.4521 − 0.0203 = 0.4318; wrist links on the forearm axis x = 0.4318 + 0.0203 = 0.4521
    tau2 = G * (m2 * 0.068 + m3 * 0.4318 + (m4 + m5 + m6) * 0.4521)
    tau3 = G * (m3 * (0.4318 - 0.4318) + (m4 + m5 + m6) * (0.4521 - 0.4318))
    got = pin.computeGeneralizedGravity(model, data, np.zeros(3))
    np.testing.assert_allclose(got, [0.0, tau2, tau3], atol=1e-9)
    np.testing.assert_allclose(got[1:], [37.4837, 0.2489], atol=1e-4)
    # q = [0, π/2, 0]: upper arm up, forearm along −x0. CoM x: link 2 −0.006 (its y2 = −x0);
    # link 3 −0.070; wrist link 4 −(0.4318 + 0.019), link 5 −0.4318, link 6 −(0.4318 + 0.032)
    x3, x4, x5, x6 = -0.070, -0.4508, -0.4318, -0.4638
    tau2 = G * (m2 * -0.006 + m3 * x3 + m4 * x4 + m5 * x5 + m6 * x6)
    tau3 = G * (m3 * x3 + m4 * x4 + m5 * x5 + m6 * x6)
    got = pin.computeGeneralizedGravity(model, data, np.array([0.0, np.pi / 2, 0.0]))
    np.testing.assert_allclose(got, [0.0, tau2, tau3], atol=1e-9)
    np.testing.assert_allclose(got[1:], [-9.7964, -8.7722], atol=1e-4)


def test_lumped_wrist_inertial(puma):
    """Link 3's body inertia = links 3–6 of the AKB table combined at q4..6 = 0 (numpy here)."""
    model, _ = puma
    parts = [  # (mass kg, CoM in own frame m, principal inertias kg m^2)
        (4.8, [-0.0203, -0.0141, 0.070], [0.066, 0.086, 0.0125]),
        (0.82, [0.0, 0.019, 0.0], [1.8e-3, 1.3e-3, 1.8e-3]),
        (0.34, [0.0, 0.0, 0.0], [0.3e-3, 0.4e-3, 0.3e-3]),
        (0.09, [0.0, 0.0, 0.032], [0.15e-3, 0.15e-3, 0.04e-3]),
    ]
    T = np.eye(4)
    total = pin.Inertia.Zero()
    for i, (m, c, diag) in enumerate(parts):
        if i:
            T = T @ _A(*DH[i + 2], 0.0)
        frame = pin.SE3(T[:3, :3], T[:3, 3])
        total += frame.act(pin.Inertia(m, np.array(c), np.diag(diag)))
    # joint 3's body holds puma_link3 placed by the fixed DH offset of row 3
    offset = pin.SE3(_A(*DH[2], 0.0)[:3, :3], _A(*DH[2], 0.0)[:3, 3])
    expected = offset.act(total)
    got = model.inertias[3]
    assert got.mass == pytest.approx(6.05, abs=1e-12)
    np.testing.assert_allclose(got.lever, expected.lever, atol=1e-9)
    np.testing.assert_allclose(got.inertia, expected.inertia, atol=1e-9)
    assert np.linalg.eigvalsh(got.inertia).min() > 0


def test_link1_placeholder_mass_has_no_effect(puma):
    """m1 (a placeholder, AKB give none) sits on the joint-1 axis: M(q) and g(q) do not depend on it."""
    model, data = puma
    other = pin.Model(model)
    I1 = model.inertias[1]
    other.inertias[1] = pin.Inertia(7.0 * I1.mass, I1.lever, I1.inertia)
    od = other.createData()
    rng = np.random.default_rng(7)
    for q in rng.uniform(-2.0, 2.0, (5, 3)):
        np.testing.assert_allclose(pin.crba(other, od, q), pin.crba(model, data, q), atol=1e-12)
        np.testing.assert_allclose(pin.computeGeneralizedGravity(other, od, q),
                                   pin.computeGeneralizedGravity(model, data, q), atol=1e-12)


def test_mass_matrix_positive_definite(puma):
    """AKB's link-3 tensor breaks the triangle inequality (0.066 + 0.0125 < 0.086, README);
    M(q) must still be positive definite over the workspace."""
    model, data = puma
    rng = np.random.default_rng(5)
    for q in rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, (50, 3)):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        assert np.linalg.eigvalsh(M).min() > 1e-3


def test_urdf_is_generated_file():
    spec = importlib.util.spec_from_file_location("_puma_gen", DIR / "generate_urdf.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert gen.urdf_text() == URDF.read_text()
