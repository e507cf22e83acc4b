# Huang & Chien, FAT adaptive impedance control of a rigid-link flexible-joint electrically driven
# (RLFJED) robot IN CONTACT: the free-space scenario (huang_chien_free.yaml, every value and source
# below) with a wall of UNKNOWN stiffness crossing the circle. The wall (5000 N/m, 20 N s/m, its
# normal -y) stands 3 cm above the circle's centre: in each 2 s period the arm presses into it for
# about a third of the time (target impedance K_i = 400 N/m in series with the wall: about 5 N) and
# leaves it again. The controller only measures the force (Huang & Chien: F_ext precisely measurable
# by a wrist sensor); neither the controller nor the target impedance (7) knows the wall.
#
# The paper's text ends before its simulation section, so every value here is chosen and sourced:
# - links: bundled planar_2dof (m = 1 kg, l = 0.2 m, lc = 0.1 m, I = 0.01 kg m^2 per link, the
#   Li & Ge arm), moving in a VERTICAL plane (gravity -y): g_x is one of the unknowns the FAT learns.
# - motors: Maxon RE 40, 48 V winding (datasheet: R = 1.16 Ohm, L = 0.33 mH, k_t = 60.3 mN m/A,
#   rotor inertia 134 g cm^2), through a 50:1 gear: link side J = 0.0335 kg m^2, H = k_b = 3.0 N m/A;
#   48 V supply, 10 A drive limit (30 N m at the link). L/R = 0.28 ms: the plant integrates the
#   current exactly (impctl.sim.flexible).
# - transmission: K = 1000 N m/rad per joint (a compact elastic gear / series-elastic element; the
#   first spring mode is then about 30 Hz with the arm); the benchmark sweeps K from 100 to 10^5.
# - task: x_d = c + 0.05 m (-sin wt, cos wt), w = 2 pi 0.5 rad/s (period T = 2 s), c the initial tool
#   position; target impedance M_i = 1 kg, B_i = 40 N s/m, K_i = 400 N/m (critically damped, 20 rad/s).
# - controller: FAT with a 5-harmonic Fourier basis in time of period T (beta = 11 per entry): along
#   the circle, N = 5 leaves 8e-4 (D_x) and 4e-4 (g_x) of their variation unrepresented, N = 3 1.5e-2
#   and 8e-3, N = 1 0.25 and 0.16 (benchmarks/huang_chien_reproduction.py --sections 0). Adaptation
#   gains (the controller's defaults): stable for adaptation_scale 0.1-3, diverged at 10 (section 3).
#   current_gain < R: the current settles within one 1 ms control period (L/R = 0.28 ms).
#   ENVELOPE at 1 kHz control: FAT converges for K = 300-1000 N m/rad only (section 4).
name: huang_chien_contact
description: Huang & Chien FAT adaptive impedance control, planar RLFJED arm, periodic target crossing a wall of unknown stiffness
seed: 0
robot:
  name: planar_2dof
  tool_frame: ee
  gravity_mps2: [0.0, -9.81, 0.0]     # vertical plane
  q0: [-0.6, 1.8]                     # rad; elbow bent 103 deg, far from the stretched-arm singularity
plant:
  torque_limits: none                 # voltage input: the limits are the supply and the drive
  transmission:
    stiffness_nm_per_rad: 1000.0      # K, link side
    rotor_inertia_kgm2: 1.34e-5       # Maxon RE 40 rotor (motor side)
    rotor_damping_nms_per_rad: 1.0e-5 # motor side (bearings, brushes); 0.025 N m s/rad at the link
    gear_ratio: 50.0
  motor:
    inductance_h: 3.3e-4
    resistance_ohm: 1.16
    torque_constant_nm_per_a: 0.0603  # k_e = k_t (SI)
    voltage_limit_v: 48.0
    current_limit_a: 10.0
environment:
  kind: plane                         # unilateral spring-damper, pushes, never pulls
  stiffness_npm: 5000.0               # unknown to the controller
  damping_nspm: 20.0
  point_offset_m: [0.0, 0.03, 0.0]    # from the initial tool position = the circle's centre
  normal: [0.0, -1.0, 0.0]            # free space below the wall
task:
  force_axis: [0.0, -1.0, 0.0]
reference:
  kind: sum_of_cosines
  space: cartesian
  q0: current
  amplitude: [0.05, 0.05, 0.0]        # m
  f1: [0.5, 0.5, 0.0]                 # Hz (T = 2 s)
  f2: 0.0
  phase: [1.5707963267948966, 0.0, 0.0]
controller:
  type: huang_chien_fat
  model: none                         # no link dynamics: kinematics + actuator datasheet only
  params:
    impedance_inertia: 1.0            # kg
    impedance_damping: 40.0           # N s/m
    impedance_stiffness: 400.0        # N/m
    lambda_gain: 20.0                 # 1/s
    kd: 50.0                          # N s/m
    reference_model_hz: 20.0
    reference_model_damping: 1.0
    current_gain: 0.5                 # V/A (< R: the current settles within one 1 ms control period, L/R = 0.28 ms)
    derivative_cutoff_hz: 100.0
    task_axes: [x, y]
    period_s: 2.0
    n_harmonics: 5
simulation:
  duration_s: 60.0
  physics_dt_s: 0.0005
  control_dt_s: 0.001
  integrator: rk4
outputs:
  plots: true
  viewer: true
