# Jung & Hsia on the UR10 — the method is not tied to the PUMA: the paper's law (7) with the NN acts
# on the tool's translation (3 DOF, the paper's x), the orientation is held at its initial value by
# a plain impedance (rotational stiffness 200 N m/rad, critically damped) through the same
# computed-torque call. The Fig. 9 task on a horizontal table: a circle of radius 6 cm in x-y while
# pressing down with f_d = 20 N on a surface of unknown stiffness (true 2e4 N/m, guess 6.7e3 N/m),
# force-sensor noise 0.5 N. Controller model: link masses and inertias +-30 %, no friction model;
# the plant has Roveda Table IV joint friction. Baselines: --set controller.params.compensator=none,
# --set controller.params.force_tracking=fixed (benchmarks/jung_hsia_reproduction.py).
name: jung_hsia_ur10
description: Jung & Hsia (7), (27) on the UR10 — translational NN impedance + force tracking, orientation held
seed: 0
robot:
  name: ur10
  tool_frame: tool0
  armature_kgm2: 0.1                      # reflected rotor inertia (as the Roveda scenarios)
  q0: [-1.5707963268, -1.5707963268, 1.5707963268, -1.5707963268, -1.5707963268, 0.0]
plant:
  friction:
    kind: viscous_coulomb
    preset: roveda_table_iv
  torque_limits: urdf
  sensors:
    force_noise_n: 0.5
environment:
  kind: plane
  stiffness_npm: 20000.0
  damping_nspm: 0.0
  point_offset_m: [0.0, 0.0, -0.005]      # the table 5 mm below the tool
  normal: [0.0, 0.0, 1.0]
reference:
  kind: circle
  space: cartesian
  start: current
  radius: 0.06
  period: 4.0
  axis_u: [1.0, 0.0, 0.0]
  axis_w: [0.0, 1.0, 0.0]
  ramp: 1.0
  shift: [0.0, 0.0, -0.02]                # x_d 20 mm below the start (15 mm into the table)
  shift_duration: 1.0
controller:
  type: jung_hsia_impedance
  model: perturbed
  model_perturbation:
    mass_scale: [1.3, 0.7, 1.3, 0.7, 1.3, 0.7]
    inertia_scale: [1.3, 0.7, 1.3, 0.7, 1.3, 0.7]
  params:
    inertia: 5.0
    stiffness: 2500.0
    damping_ratio: 1.0
    rotational_inertia: 0.5
    rotational_stiffness: 200.0
    rotational_damping_ratio: 1.0
    compensator: nn
    n_hidden: 10
    learning_rate: 0.01
    momentum: 0.5
    acceleration_filter_hz: 30.0
    force_tracking: estimated
    target_force_n: 20.0
    push_direction: [0.0, 0.0, -1.0]
    surface_offset_m: 0.005
    stiffness_guess_npm: 6700.0
    estimate_filter_hz: 20.0
    contact_threshold_n: 2.0
task:
  force_target_n: 20.0
  force_axis: [0.0, 0.0, 1.0]
  contact_threshold_n: 2.0
simulation:
  duration_s: 10.0                      # the benchmark runs 20 s
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: rk4    # force RMS error within 8e-5 (relative) vs RK4 at h/8 over trial 1,
                     # benchmarks/integrator_choice.py (semi-implicit Euler: 7.8e-3)
outputs:
  plots: true
  viewer: true
