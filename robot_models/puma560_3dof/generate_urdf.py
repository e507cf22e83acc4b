"""Write puma560_3dof.urdf from the published PUMA 560 tables (run: python generate_urdf.py).

Sources (see README.md for the value-by-value provenance):
- kinematics: standard DH table of the PUMA 560 in P. Corke's Robotics Toolbox
  (``mdl_puma560``; Paul & Zhang's lengths a2 = 0.4318, d3 = 0.15005, a3 = 0.0203, d4 = 0.4318 m);
- link masses, centres of mass and inertias: B. Armstrong, O. Khatib, J. Burdick, "The explicit
  dynamic model and inertial parameters of the PUMA 560 arm", ICRA 1986, as restated in the
  standard-DH link frames by the same ``mdl_puma560``.

The wrist (links 4, 5, 6) is locked at q4 = q5 = q6 = 0 and its mass is lumped onto link 3:
the combined mass, centre of mass and inertia (about the combined CoM, parallel-axis theorem)
are computed below and written into link 3's <inertial>. The tool frame is the wrist centre
(frame 6 of the table, d6 = 0), 0.4318 m along z3 from the elbow frame.

Only numpy; no impctl import, so the file's numbers do not depend on the code they test.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

PI_2 = np.pi / 2

# standard DH (theta = q_i, d_i [m], a_i [m], alpha_i [rad]) — Corke mdl_puma560
DH = [
    (0.0, 0.0, PI_2),
    (0.0, 0.4318, 0.0),
    (0.15005, 0.0203, -PI_2),
    (0.4318, 0.0, PI_2),
    (0.0, 0.0, -PI_2),
    (0.0, 0.0, 0.0),
]
# Armstrong-Khatib-Burdick (1986), in the standard-DH link frames (Corke mdl_puma560)
# m1: AKB publish none (Corke: 0). Its CoM sits on the fixed vertical joint-1 axis, so no value
# changes M(q) or g(q); 1 kg is a PLACEHOLDER that keeps the body physical (a mass-less body with
# an inertia is not) and lets mass perturbations apply to every body.
MASS = [1.0, 17.4, 4.8, 0.82, 0.34, 0.09]                        # kg
COM = [                                                          # m, in link frame i
    (0.0, 0.0, 0.0),
    (-0.3638, 0.006, 0.2275),
    (-0.0203, -0.0141, 0.070),
    (0.0, 0.019, 0.0),
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 0.032),
]
INERTIA_DIAG = [                                                 # kg m^2 about the CoM, link axes
    (0.175, 0.35, 0.175),   # only Iyy (about the joint-1 axis) is published and enters the dynamics
    (0.13, 0.524, 0.539),
    (0.066, 0.086, 0.0125),
    (1.8e-3, 1.3e-3, 1.8e-3),
    (0.3e-3, 0.4e-3, 0.3e-3),
    (0.15e-3, 0.15e-3, 0.04e-3),
]
# Corke qlim (deg) for joints 1-3
QLIM_DEG = [(-160.0, 160.0), (-45.0, 225.0), (-225.0, 45.0)]
# ASSUMPTIONS (see README): effort and velocity limits
EFFORT_NM = [97.6, 186.4, 89.4]
VELOCITY_RADPS = [4.0, 4.0, 4.0]


def dh(d: float, a: float, alpha: float, theta: float = 0.0) -> np.ndarray:
    """A = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def lumped_link3() -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, CoM (frame 3) and inertia about that CoM (frame-3 axes) of links 3-6 at q4..6 = 0."""
    T = np.eye(4)
    parts = []
    for i in (2, 3, 4, 5):
        if i > 2:
            T = T @ dh(*DH[i])          # frame 3 -> frame i+1 at q = 0
        R, p = T[:3, :3], T[:3, 3]
        parts.append((MASS[i], p + R @ np.array(COM[i]), R @ np.diag(INERTIA_DIAG[i]) @ R.T))
    m = sum(pm for pm, _, _ in parts)
    c = sum(pm * pc for pm, pc, _ in parts) / m
    inertia = np.zeros((3, 3))
    for pm, pc, pI in parts:
        r = pc - c
        inertia += pI + pm * (r @ r * np.eye(3) - np.outer(r, r))
    return m, c, inertia


def _f(x: float) -> str:
    """Shortest text that reads back as the same float (π/2 keeps all its digits)."""
    return repr(float(x))


def _inertial(mass: float, com, inertia: np.ndarray) -> str:
    I = inertia
    return (
        "    <inertial>\n"
        f'      <origin xyz="{_f(com[0])} {_f(com[1])} {_f(com[2])}" rpy="0 0 0"/>\n'
        f'      <mass value="{_f(mass)}"/>\n'
        f'      <inertia ixx="{_f(I[0, 0])}" ixy="{_f(I[0, 1])}" ixz="{_f(I[0, 2])}"\n'
        f'               iyy="{_f(I[1, 1])}" iyz="{_f(I[1, 2])}" izz="{_f(I[2, 2])}"/>\n'
        "    </inertial>\n"
    )


# display-only cylinders: (origin xyz, rpy, radius, length) in link frame i
VISUALS = {
    1: ("0 0 0", "0 0 0", 0.09, 0.25),                       # shoulder drum along the joint-2 axis (z1)
    2: ("-0.2159 0 0.12", f"0 {_f(PI_2)} 0", 0.06, 0.4318),   # upper arm along -x2, offset towards the body
    3: ("0 0 0.2159", "0 0 0", 0.045, 0.4318),                 # forearm along z3 to the wrist
}


def urdf_text() -> str:
    m3, c3, I3 = lumped_link3()
    lines = [
        '<?xml version="1.0"?>',
        "<!--",
        "  puma560_3dof: the first three joints of the PUMA 560, wrist locked at q4 = q5 = q6 = 0",
        "  and its mass lumped onto link 3. WRITTEN BY generate_urdf.py (do not edit by hand).",
        "  Kinematics: standard DH table of Corke's Robotics Toolbox mdl_puma560; inertial data:",
        "  Armstrong, Khatib & Burdick (ICRA 1986) in the standard-DH link frames (mdl_puma560).",
        "  Frame layout as wam_4dof: puma_j<i> = Rot_z(q_i); puma_dh<i> (fixed) = Trans_z(d_i)",
        "  Trans_x(a_i) Rot_x(alpha_i); puma_link<i> = exactly DH frame i. Base = DH frame 0 at",
        "  the shoulder, z up; gravity (0, 0, -9.81). Tool = wrist centre (0.4318 m along z3).",
        "  No rotor inertia here: give robot.armature_kgm2 (README) in a scenario.",
        "-->",
        '<robot name="puma560_3dof">',
        '  <material name="grey"><color rgba="0.6 0.6 0.62 1.0"/></material>',
        '  <material name="dark"><color rgba="0.25 0.25 0.28 1.0"/></material>',
        '  <link name="base_link">',
        "    <visual>",
        '      <origin xyz="0 0 -0.35" rpy="0 0 0"/>',
        '      <geometry><cylinder radius="0.1" length="0.6"/></geometry>',
        '      <material name="dark"/>',
        "    </visual>",
        "  </link>",
    ]
    parent = "base_link"
    for i in range(3):
        n = i + 1
        d, a, alpha = DH[i]
        lo, hi = (np.deg2rad(x) for x in QLIM_DEG[i])
        lines += [
            f'  <joint name="puma_j{n}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="puma_j{n}_rot"/>',
            '    <origin xyz="0 0 0" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" velocity="{_f(VELOCITY_RADPS[i])}" '
            f'effort="{_f(EFFORT_NM[i])}"/>',
            "  </joint>",
            f'  <link name="puma_j{n}_rot"/>',
            f"  <!-- d{n} = {d}, a{n} = {a}, alpha{n} = {alpha:.6f} -->",
            f'  <joint name="puma_dh{n}" type="fixed">',
            f'    <parent link="puma_j{n}_rot"/>',
            f'    <child link="puma_link{n}"/>',
            f'    <origin xyz="{_f(a)} 0 {_f(d)}" rpy="{_f(alpha)} 0 0"/>',
            "  </joint>",
            f'  <link name="puma_link{n}">',
        ]
        if i < 2:
            lines.append(_inertial(MASS[i], COM[i], np.diag(INERTIA_DIAG[i])).rstrip("\n"))
        else:
            lines.append("    <!-- links 3-6 lumped at q4 = q5 = q6 = 0 (generate_urdf.lumped_link3) -->")
            lines.append(_inertial(m3, c3, I3).rstrip("\n"))
        xyz, rpy, r, length = VISUALS[n]
        lines += [
            "    <visual>",
            f'      <origin xyz="{xyz}" rpy="{rpy}"/>',
            f'      <geometry><cylinder radius="{r}" length="{length}"/></geometry>',
            '      <material name="grey"/>',
            "    </visual>",
            "  </link>",
        ]
        parent = f"puma_link{n}"
    lines += [
        '  <joint name="puma_tool_joint" type="fixed">',
        '    <parent link="puma_link3"/>',
        '    <child link="tool"/>',
        f'    <origin xyz="0 0 {_f(DH[3][0])}" rpy="0 0 0"/>',
        "  </joint>",
        '  <link name="tool">',
        "    <visual>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        '      <geometry><sphere radius="0.03"/></geometry>',
        '      <material name="dark"/>',
        "    </visual>",
        "  </link>",
        "</robot>",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    out = Path(__file__).with_name("puma560_3dof.urdf")
    out.write_text(urdf_text())
    m, c, inertia = lumped_link3()
    print(f"wrote {out}; lumped link 3: m = {m} kg, CoM = {c} m, I = {inertia.tolist()} kg m^2")
