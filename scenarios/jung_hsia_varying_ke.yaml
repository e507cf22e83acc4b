# Jung & Hsia, section 6 ("the force tracking performances are excellent ... even though k_e is
# varying"): the Fig. 9 task (jung_hsia_wall.yaml) on a wall made of two stiffness patches,
# 5e3 N/m below the circle's centre line and 5e4 N/m above (VaryingStiffnessPlane, boundary along
# y at the centre): the tool crosses a step in k_e twice per revolution (every 2 s), so the force
# jumps (x10 or x0.1 at constant penetration) and the on-line estimate k_e_hat must follow.
# The true k_e along the path: VaryingStiffnessPlane.stiffness_along(tool path). The benchmark runs 60 s
# (also the "nothing grows without bound" run).
# benchmarks/jung_hsia_reproduction.py measures the re-convergence time after each change.
name: jung_hsia_varying_ke
description: Jung & Hsia section 6 — wall whose stiffness changes along the path, 5e3 <-> 5e4 N/m, k_e estimated on line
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
  kind: varying_plane
  stiffness_npm: [50000.0, 5000.0]        # N/m: y below / above the boundary (true k_e, unknown)
  boundaries_m: [-0.08]                   # along y from the wall point: the circle's centre line
  along: [0.0, 1.0, 0.0]
  damping_nspm: 0.0
  point_offset_m: [0.005, 0.0, 0.0]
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
    stiffness_guess_npm: 15000.0          # k_e guess (3x the first patch, 0.3x the second)
    estimate_filter_hz: 20.0
    contact_threshold_n: 2.0              # N (4 sigma of the sensor noise)
task:
  force_target_n: 20.0
  force_axis: [-1.0, 0.0, 0.0]            # the measured force on the robot is along -x
  contact_threshold_n: 2.0
simulation:
  duration_s: 20.0                      # the benchmark runs 60 s (--set simulation.duration_s=60)
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: rk4    # tool path within 1.2e-4 m vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py
                     # (semi-implicit Euler: 3.6e-4 m)
outputs:
  plots: true
  viewer: true
