# Duan et al. 5.3, "putting a doll into a box", on the 4-DoF Barrett WAM (robot_models/wam_4dof).
#
# The controller learns everything in its constructor, before the simulation starts:
#   demonstration (simulated teacher, 500 Hz, 3rd-order 10 Hz Butterworth on the forces:
#     0-4.1 s to the obstacle's right top, 4.1-9.1 s over the obstacle with pushes along z,
#     9.1-17.1 s to the point above the box, 17.1-27.2 s held there with pushes in x and y)
#   -> OS-ELM motion model, chunk by chunk (150 sigmoid nodes, eqs. (5)-(11)) + the named
#      stabilisation (constrained re-solve + CLF, see impctl/duan/motion.py)
#   -> sliding-window force covariance (w = 1 s) -> K in [150, 800] N/m (eq. (16)), B = 2 sqrt(K)
#   -> stability check (23)/(28) with alpha from eq. (25): a failing profile is refused
#      (on_unstable: refuse) or its stiffness rate clamped by eq. (27) (on_unstable: clamp)
#   -> execution: tau = g + J^T F (eq. (29)), F from eq. (4).
# The controller generates its own desired path (logged as info/desired_position); the
# scenario's reference is a constant placeholder. Logged profiles for the plots: info/stiffness
# (N,3,3), info/damping (N,3,3), info/gamma_max_eig (N,).
name: duan_doll_box
description: Duan et al. 5.3, doll into a box on the 4-DoF WAM (OS-ELM DS + force-covariance impedance)
seed: 0
robot:
  name: wam_4dof
  tool_frame: tool
  q0: [0.4833001436504989, 1.2347663907889563, 0.26336561918214085, 1.9455089354813233]  # tool at (0.45, 0.35, -0.20) m, the demonstration's start
plant:
  # the controller's model (model: nominal) is the URDF; the true arm differs, and its encoders
  # and differentiated velocities are noisy (measured effect: benchmarks/duan_reproduction.py)
  perturbation:
    mass_scale: 1.05            # link masses 5 % heavier than the model
    com_offset_m: 0.005         # CoMs 5 mm off along every axis
    inertia_scale: 1.1
  torque_limits: urdf
  sensors:
    joint_position_noise_rad: 1.0e-4     # rad, gaussian (encoder resolution order)
    joint_velocity_noise_radps: 0.01     # rad/s, gaussian (filtered differentiated velocity)
environment:
  kind: force_pulses    # a person pushes the tool during the reproduction (8 N, 1 s each):
  pulses:               # compliant phase, over the obstacle (stiff in z), compliant, at the box (stiff in x)
    - {t_on_s: 1.5, t_off_s: 2.5, force_n: [0.0, 0.0, -8.0]}
    - {t_on_s: 6.0, t_off_s: 7.0, force_n: [0.0, 0.0, -8.0]}
    - {t_on_s: 12.0, t_off_s: 13.0, force_n: [8.0, 0.0, 0.0]}
    - {t_on_s: 22.0, t_off_s: 23.0, force_n: [8.0, 0.0, 0.0]}
reference:
  kind: constant
  space: cartesian
  position: current     # placeholder; the controller's own x_d is in info/desired_position
controller:
  type: duan_unified
  model: nominal
  params:
    demonstration:
      kind: doll_box
      force_amplitude_n: 4.0   # N, main perturbation amplitude
      ramp_s: 1.5              # s, rise/fall of the pushes (1.0 s fails the check for 2 of 20 seeds, 0.2 s always)
      noise_n: 0.15            # N, sensor noise before the filter
    hidden_nodes: 150
    chunk_size: 100            # samples per OS-ELM update (0.2 s at 500 Hz)
    window_s: 1.0
    stiffness_min_npm: 150
    stiffness_max_npm: 800
    lambda_min_n2: 0.05
    lambda_max_n2: 3.0
    gamma: 2.0
    inertia_kg: 2.5            # bounds the WAM's task-space inertia (0.5-2.6 kg)
    on_unstable: refuse
simulation:
  duration_s: 27.2
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: semi_implicit_euler    # the force pulses (steps of the external force) leave both integrators first
                                     # order: tool path within 1.6e-4 m of RK4 at h/8 over trial 1 (RK4: 2.7e-4 m),
                                     # benchmarks/integrator_choice.py
outputs:
  plots: true
  viewer: true
