# Jung & Hsia, Fig. 9 task: the PUMA 560 (3 DOF) draws a circle on a wall of UNKNOWN stiffness while
# pressing with f_d = 20 N, the reference x_r along the wall normal from the on-line stiffness
# estimate k_e_hat = f / (x - x_e) (eqs. (25), (27), (29)), the NN compensating the model error (7).
#
# Wall: a vertical spring plane 5 mm in front of the tool (normal -x; the tool presses along +x),
# k_e = 1e4 N/m; the controller's guess is 3.3e3 N/m (true k_e = 3 x guess). Force sensor noise:
# 0.5 N (gaussian, per axis). Controller model: masses and inertias +-30 %, no friction model; the
# plant has the PUMA's joint friction. The desired path x_d is the circle moved 20 mm behind its
# start over 1 s (it goes 15 mm into the wall): x_r = x_d until contact (29).
# Baselines (benchmarks/jung_hsia_reproduction.py, same scenario with --set):
#   controller.params.force_tracking=fixed   x_r from (22)-(23) with the wrong k_e guess
#   controller.params.compensator=none       no NN (plain impedance (3)-(4))
# Sweep k_e: --set environment.stiffness_npm=1e5 --set controller.params.stiffness_guess_npm=3.3e5
# Figures: force.png (force vs f_d), stiffness_estimate (k_e_hat vs true k_e), tracking.png.
name: jung_hsia_wall
description: Jung & Hsia Fig. 9 — PUMA 560 circle on a wall of unknown stiffness, f_d = 20 N, k_e estimated
seed: 0
robot:
  name: puma560_3dof
  tool_frame: tool
  armature_kgm2: [0.784, 2.325, 0.577]   # rotor inertia Jm G^2 (README)
  q0: [0.0, 0.4, -0.4]                    # tool at (0.418, -0.150, 0.600) m
plant:
  friction:                               # the truth (README)
    kind: viscous_coulomb
    viscous: [5.80, 9.50, 3.98]
    coulomb: [26.0, 10.6, 6.36]
    smoothing_velocity: 0.01
  torque_limits: urdf
  sensors:
    force_noise_n: 0.5                    # N, gaussian per axis
environment:
  kind: plane
  stiffness_npm: 10000.0                  # true k_e (unknown to the controller)
  damping_nspm: 0.0
  point_offset_m: [0.005, 0.0, 0.0]       # the wall 5 mm in front of the tool
  normal: [-1.0, 0.0, 0.0]
reference:
  kind: circle
  space: cartesian
  start: current
  radius: 0.08
  period: 4.0
  axis_u: [0.0, 1.0, 0.0]
  axis_w: [0.0, 0.0, 1.0]
  ramp: 1.0
  shift: [0.02, 0.0, 0.0]                 # x_d 20 mm behind the start: 15 mm into the wall
  shift_duration: 1.0
controller:
  type: jung_hsia_impedance
  model: perturbed
  model_perturbation:
    mass_scale: [1.3, 0.7, 1.3]
    inertia_scale: [1.3, 0.7, 1.3]
  params:
    inertia: 5.0
    stiffness: 2500.0
    damping_ratio: 1.0
    compensator: nn
    n_hidden: 10
    learning_rate: 0.01
    momentum: 0.5
    acceleration_filter_hz: 30.0
    force_tracking: estimated
    target_force_n: 20.0                  # f_d
    push_direction: [1.0, 0.0, 0.0]
    surface_offset_m: 0.005               # the controller's x_e (here right; the benchmark also runs it wrong)
    stiffness_guess_npm: 3300.0           # k_e guess: true k_e is 3x this
    estimate_filter_hz: 20.0
    contact_threshold_n: 2.0              # N (4 sigma of the sensor noise)
task:
  force_target_n: 20.0
  force_axis: [-1.0, 0.0, 0.0]            # the measured force on the robot is along -x
  contact_threshold_n: 2.0
  failure:                                # the task's failure conditions (impctl/outcome.py), chosen:
    force_max_n: 60.0                     # 3 f_d: a tool pressing at three times its commanded force fails the task
    contact_loss_max_s: 0.1               # the tool drawing on the wall may not lift off it for more than 0.1 s
simulation:
  duration_s: 15.0                      # the benchmark runs 30 s
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: rk4    # tool path within 1.7e-8 m vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py
                     # (semi-implicit Euler: 2.8e-5 m)
outputs:
  plots: true
  viewer: true
