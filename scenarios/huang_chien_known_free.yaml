# The known-model baseline of Huang & Chien section II-A on the plant of huang_chien_free.yaml
# (every value and source there): the same planar RLFJED arm, target impedance, reference and
# gains, but the controller is GRANTED the link model (model: nominal, the URDF: exact unless the
# plant is perturbed) instead of learning it by FAT. It is the baseline of the Huang & Chien
# atlas (impctl atlas huang_chien): the FAT controller against what a known model gives, on
# plants the known model does not describe (plant.perturbation) and on other transmissions.
name: huang_chien_known_free
description: Huang & Chien II-A known-model impedance control, planar RLFJED arm, free space, periodic target (FAT baseline)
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
  kind: free
reference:
  kind: sum_of_cosines
  space: cartesian
  q0: current
  amplitude: [0.05, 0.05, 0.0]        # m
  f1: [0.5, 0.5, 0.0]                 # Hz (T = 2 s)
  f2: 0.0
  phase: [1.5707963267948966, 0.0, 0.0]
controller:
  type: huang_chien_known
  model: nominal                      # the link model is granted (II-A)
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
simulation:
  duration_s: 10.0
  physics_dt_s: 0.0005
  control_dt_s: 0.001
  integrator: rk4
outputs:
  plots: true
  viewer: true
