"""Checks of the bundled robot model files against their published data.

Plain pinocchio only (no impctl code): each URDF is loaded with
``pin.buildModelFromUrdf`` and compared with closed-form / independent numpy results.

* ``planar_2dof``: Li & Ge, "Neural-network learning impedance control", section 4.
* ``wam_4dof``: Barrett WAM 4-DoF, standard DH table (Barrett wiki) and inertial data
  (Barrett AC-02), as restated in ``robot-data/wam4dof.md``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

MODELS = Path(__file__).resolve().parents[1] / "robot_models"
PLANAR_URDF = MODELS / "planar_2dof" / "planar_2dof.urdf"
WAM_URDF = MODELS / "wam_4dof" / "wam_4dof.urdf"

G = 9.81


def _sym(M: np.ndarray) -> np.ndarray:
    """Full symmetric matrix from the upper triangle that ``pin.crba`` fills."""
    M = np.array(M)
    return np.triu(M) + np.triu(M, 1).T


def _frame(model: pin.Model, name: str) -> int:
    assert model.existFrame(name), f"frame {name!r} missing"
    return model.getFrameId(name)


def _check_physical_inertia(I: np.ndarray) -> None:
    """Symmetric, positive definite, principal moments satisfy the triangle inequalities."""
    np.testing.assert_allclose(I, I.T, atol=0.0)
    lam = np.linalg.eigvalsh(I)
    assert lam.min() > 0.0, lam
    a, b, c = lam
    tol = 1e-12
    assert a + b >= c - tol and a + c >= b - tol and b + c >= a - tol, lam


def _urdf_inertials(path: Path) -> dict[str, tuple[float, np.ndarray, np.ndarray, np.ndarray]]:
    """link name -> (mass, CoM xyz, inertial rpy, 3x3 inertia) straight from the XML."""
    out = {}
    for link in ET.parse(path).getroot().iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
        rpy = np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
        mass = float(inertial.find("mass").get("value"))
        i = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        I = np.array(
            [
                [i["ixx"], i["ixy"], i["ixz"]],
                [i["ixy"], i["iyy"], i["iyz"]],
                [i["ixz"], i["iyz"], i["izz"]],
            ]
        )
        out[link.get("name")] = (mass, xyz, rpy, I)
    return out


# ----------------------------------------------------------------------------------------
# planar_2dof
# ----------------------------------------------------------------------------------------
M_LINK, L, LC, IZZ = 1.0, 0.2, 0.1, 0.01


@pytest.fixture(scope="module")
def planar():
    model = pin.buildModelFromUrdf(str(PLANAR_URDF))
    return model, model.createData()


def test_planar_structure(planar):
    model, _ = planar
    assert model.nq == 2 and model.nv == 2
    assert list(model.names)[1:] == ["joint1", "joint2"]
    for name in ("base_link", "link1", "link2", "ee"):
        _frame(model, name)
    assert np.all(model.lowerPositionLimit <= -np.pi + 1e-12)
    assert np.all(model.upperPositionLimit >= np.pi - 1e-12)
    np.testing.assert_allclose(model.velocityLimit, [10.0, 10.0])
    np.testing.assert_allclose(model.effortLimit, [100.0, 100.0])


def test_planar_inertials_physical():
    inertials = _urdf_inertials(PLANAR_URDF)
    assert set(inertials) == {"link1", "link2"}
    for mass, com, rpy, I in inertials.values():
        assert mass == M_LINK
        np.testing.assert_array_equal(com, [LC, 0.0, 0.0])
        np.testing.assert_array_equal(rpy, [0.0, 0.0, 0.0])
        assert I[2, 2] == IZZ
        _check_physical_inertia(I)


def test_planar_gravity_vertical_plane(planar):
    model, data = planar
    model.gravity.linear = np.array([0.0, -G, 0.0])
    try:
        tau = pin.computeGeneralizedGravity(model, data, np.zeros(2))
        # holding torque, arm stretched along +x, gravity along -y
        g1 = M_LINK * G * LC + M_LINK * G * (L + LC)  # = 9.81 * 0.4
        g2 = M_LINK * G * LC
        np.testing.assert_allclose(tau, [g1, g2], rtol=0, atol=1e-12)
        np.testing.assert_allclose(tau, [3.924, 0.981], rtol=0, atol=1e-12)

        rng = np.random.default_rng(0)
        for _ in range(5):
            q1, q2 = rng.uniform(-np.pi, np.pi, 2)
            tau = pin.computeGeneralizedGravity(model, data, np.array([q1, q2]))
            g2 = M_LINK * G * LC * np.cos(q1 + q2)
            g1 = M_LINK * G * LC * np.cos(q1) + M_LINK * G * L * np.cos(q1) + g2
            np.testing.assert_allclose(tau, [g1, g2], rtol=0, atol=1e-12)
    finally:
        model.gravity.linear = np.array([0.0, 0.0, -G])


@pytest.mark.parametrize("q1", [0.0, 0.7, -2.1])
@pytest.mark.parametrize("q2", [0.0, 0.3, np.pi / 2, 2.0, -1.2, np.pi])
def test_planar_mass_matrix_textbook(planar, q1, q2):
    model, data = planar
    M = _sym(pin.crba(model, data, np.array([q1, q2])))
    m, l, lc, I = M_LINK, L, LC, IZZ
    c2 = np.cos(q2)
    M11 = I + I + m * lc**2 + m * (l**2 + lc**2 + 2 * l * lc * c2)
    M12 = I + m * (lc**2 + l * lc * c2)
    M22 = I + m * lc**2
    np.testing.assert_allclose(M, [[M11, M12], [M12, M22]], rtol=0, atol=1e-12)


def test_planar_ee_position(planar):
    model, data = planar
    ee = _frame(model, "ee")
    pin.framesForwardKinematics(model, data, np.zeros(2))
    np.testing.assert_allclose(data.oMf[ee].translation, [0.4, 0.0, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(data.oMf[ee].rotation, np.eye(3), rtol=0, atol=1e-12)
    q1, q2 = 0.4, -1.1
    pin.framesForwardKinematics(model, data, np.array([q1, q2]))
    expected = [L * np.cos(q1) + L * np.cos(q1 + q2), L * np.sin(q1) + L * np.sin(q1 + q2), 0.0]
    np.testing.assert_allclose(data.oMf[ee].translation, expected, rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------------------
# wam_4dof
# ----------------------------------------------------------------------------------------
# standard DH rows (a, alpha, d); theta_i = q_i. Then the tool row (a=0, alpha=0, d=0.35).
WAM_DH = [
    (0.0, -np.pi / 2, 0.0),
    (0.0, np.pi / 2, 0.0),
    (0.045, -np.pi / 2, 0.55),
    (-0.045, np.pi / 2, 0.0),
]
WAM_TOOL_D = 0.35
WAM_MASS = [10.76768767, 3.87493756, 1.80228141, 1.06513649]
WAM_COM = [
    [-0.00443422, 0.12189039, -0.00066489],
    [-0.00236983, 0.03105614, 0.01542114],
    [-0.03825858, 0.20750770, 0.00003309],
    [0.01095471, -0.00002567, 0.14053900],
]
# Ixx, Ixy, Ixz, Iyy, Iyz, Izz about the CoM, in DH frame i
WAM_INERTIA = [
    [0.29486350, -0.00795023, -0.00009311, 0.11350017, -0.00018711, 0.25065343],
    [0.02606840, -0.00001346, -0.00011701, 0.01472202, 0.00003659, 0.01934814],
    [0.13671601, -0.01680434, 0.00000510, 0.00588354, -0.00000530, 0.13951371],
    [0.03952350, 0.00000189, 0.00003117, 0.04008214, 0.00000131, 0.00210299],
]
WAM_LOWER = [-2.6, -2.0, -2.8, -0.9]
WAM_UPPER = [2.6, 2.0, 2.8, 3.1]
WAM_LINKS = ["wam_link1", "wam_link2", "wam_link3", "wam_link4"]


def _tensor(row) -> np.ndarray:
    xx, xy, xz, yy, yz, zz = row
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def _rot_z(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _rot_x(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def _trans(x, y, z):
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def _dh(theta, a, alpha, d):
    """Rot_z(theta) . Trans_z(d) . Trans_x(a) . Rot_x(alpha)."""
    return _rot_z(theta) @ _trans(0, 0, d) @ _trans(a, 0, 0) @ _rot_x(alpha)


def _dh_frames(q):
    """Homogeneous transforms of DH frames 0..4 and the tool in the base (numpy only)."""
    T = [np.eye(4)]
    for qi, (a, alpha, d) in zip(q, WAM_DH, strict=True):
        T.append(T[-1] @ _dh(qi, a, alpha, d))
    T.append(T[-1] @ _dh(0.0, 0.0, 0.0, WAM_TOOL_D))
    return T


@pytest.fixture(scope="module")
def wam():
    model = pin.buildModelFromUrdf(str(WAM_URDF))
    return model, model.createData()


def test_wam_structure_and_limits(wam):
    model, _ = wam
    assert model.nq == 4 and model.nv == 4
    assert list(model.names)[1:] == ["wam_j1", "wam_j2", "wam_j3", "wam_j4"]
    for name in ["base_link", *WAM_LINKS, "tool"]:
        _frame(model, name)
    np.testing.assert_allclose(model.lowerPositionLimit, WAM_LOWER)
    np.testing.assert_allclose(model.upperPositionLimit, WAM_UPPER)
    assert np.all((model.velocityLimit >= 2.0) & (model.velocityLimit <= 3.0))
    assert np.all(model.effortLimit > 0.0)
    np.testing.assert_allclose(model.gravity.linear, [0.0, 0.0, -G])
    assert sum(I.mass for I in model.inertias) == pytest.approx(sum(WAM_MASS), abs=1e-12)


def test_wam_forward_kinematics_matches_dh(wam):
    model, data = wam
    ids = [_frame(model, n) for n in ["base_link", *WAM_LINKS, "tool"]]
    rng = np.random.default_rng(1)
    qs = [np.zeros(4), np.array([0.0, np.pi / 2, 0.0, 0.0])]
    qs += [rng.uniform(WAM_LOWER, WAM_UPPER) for _ in range(8)]
    for q in qs:
        pin.framesForwardKinematics(model, data, q)
        for fid, T in zip(ids, _dh_frames(q), strict=True):
            np.testing.assert_allclose(data.oMf[fid].homogeneous, T, rtol=0, atol=1e-12)
    # zero configuration: arm straight up, tool 0.55 + 0.35 m above the shoulder
    pin.framesForwardKinematics(model, data, np.zeros(4))
    np.testing.assert_allclose(data.oMf[ids[-1]].translation, [0, 0, 0.9], rtol=0, atol=1e-12)


def test_wam_inertial_data_in_dh_frames(wam):
    """URDF values equal the AC-02 table, and pinocchio sees them in DH frame i."""
    model, _ = wam
    inertials = _urdf_inertials(WAM_URDF)
    assert set(inertials) == set(WAM_LINKS)
    for k, name in enumerate(WAM_LINKS):
        mass, com, rpy, I = inertials[name]
        assert mass == WAM_MASS[k]
        np.testing.assert_array_equal(com, WAM_COM[k])
        np.testing.assert_array_equal(rpy, [0.0, 0.0, 0.0])
        np.testing.assert_array_equal(I, _tensor(WAM_INERTIA[k]))

        # pinocchio's body of joint i lives in "DH frame i-1 rotated by q_i"; the link
        # inertia must be the table's (given in DH frame i) moved by the fixed DH offset.
        a, alpha, d = WAM_DH[k]
        offset = pin.SE3(_dh(0.0, a, alpha, d))
        expected = offset.act(pin.Inertia(WAM_MASS[k], np.array(WAM_COM[k]), _tensor(WAM_INERTIA[k])))
        got = model.inertias[k + 1]
        assert got.mass == pytest.approx(expected.mass, abs=1e-12)
        np.testing.assert_allclose(got.lever, expected.lever, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.inertia, expected.inertia, rtol=0, atol=1e-12)


@pytest.mark.parametrize("k", range(4))
def test_wam_inertia_tensors_physical(k):
    _check_physical_inertia(_tensor(WAM_INERTIA[k]))


def _gravity_numpy(q) -> np.ndarray:
    """Holding torque tau_j = -sum_{k>=j} z_{j-1} . ((p_k - o_{j-1}) x m_k g), numpy DH only."""
    T = _dh_frames(q)
    g = np.array([0.0, 0.0, -G])
    coms = [T[k + 1][:3, :3] @ WAM_COM[k] + T[k + 1][:3, 3] for k in range(4)]
    tau = np.zeros(4)
    for j in range(4):
        z, o = T[j][:3, 2], T[j][:3, 3]
        for k in range(j, 4):
            tau[j] -= z @ np.cross(coms[k] - o, WAM_MASS[k] * g)
    return tau


def test_wam_shoulder_gravity_torque_horizontal_arm(wam):
    model, data = wam
    q = np.array([0.0, np.pi / 2, 0.0, 0.0])  # upper arm and forearm horizontal along +x
    tau = pin.computeGeneralizedGravity(model, data, q)

    # by hand: joint-2 axis is the base y axis through the shoulder; each CoM's lever arm
    # is its horizontal (x) distance from that axis; gravity turns the arm about +y, so the
    # holding torque is negative.
    T = _dh_frames(q)
    np.testing.assert_allclose(T[1][:3, 2], [0, 1, 0], atol=1e-15)
    lever = [(T[k + 1][:3, :3] @ WAM_COM[k] + T[k + 1][:3, 3])[0] for k in range(1, 4)]
    tau2_hand = -sum(WAM_MASS[k] * G * x for k, x in zip(range(1, 4), lever, strict=True))
    # the levers are ~1.5 cm (link 2), ~34 cm (upper arm), ~69 cm (forearm)
    np.testing.assert_allclose(lever, [0.0154, 0.3425, 0.6905], atol=1e-3)

    assert tau[1] == pytest.approx(tau2_hand, abs=1e-10)
    assert 10.0 < abs(tau[1]) < 100.0  # "tens of N m"
    assert tau[1] == pytest.approx(-13.857, abs=1e-3)
    assert abs(tau[0]) < 1e-12  # joint 1 axis is vertical
    np.testing.assert_allclose(tau, _gravity_numpy(q), rtol=0, atol=1e-10)


def test_wam_gravity_vector_matches_numpy(wam):
    model, data = wam
    rng = np.random.default_rng(2)
    for _ in range(8):
        q = rng.uniform(WAM_LOWER, WAM_UPPER)
        tau = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(tau, _gravity_numpy(q), rtol=0, atol=1e-10)
