# Jung & Hsia, NN-compensated robust impedance control: free-space tracking of a circle by the
# 3-DOF PUMA 560 under large model error (the paper's claim "highly robust position tracking under
# large uncertainties"; its simulation section is lost, so the task is designed here).
#
# The controller's model is wrong: link masses and inertias x1.3 / x0.7 / x1.3 (+-30 %), no friction
# model, while the plant has the PUMA's joint friction (Corke mdl_puma560, robot_models/puma560_3dof/
# README.md). The tool follows a circle of radius 8 cm in the y-z plane, period 4 s, speed ramped up
# over 1 s. Baselines in benchmarks/jung_hsia_reproduction.py (same scenario, --set):
#   controller.params.compensator=none      plain impedance (3)-(4) with the same wrong model
#   controller.params.compensator=integral  Phi replaced by a plain integral of v
#   controller.params.freeze_after_s=30     the network frozen after 30 s of learning
# Figures: impedance error v (impedance_error_run.png), NN output, position error (tracking.png).
name: jung_hsia_free
description: Jung & Hsia (7)-(15) — PUMA 560 3-DOF, free-space circle, masses +-30 %, no friction model
seed: 0
robot:
  name: puma560_3dof
  tool_frame: tool
  armature_kgm2: [0.784, 2.325, 0.577]   # rotor inertia Jm G^2 (README): part of model AND plant
  q0: [0.0, 0.4, -0.4]                    # tool at (0.418, -0.150, 0.600) m
plant:
  friction:                               # the truth (README: Corke B and Tc at the link side)
    kind: viscous_coulomb
    viscous: [5.80, 9.50, 3.98]           # N m s/rad
    coulomb: [26.0, 10.6, 6.36]           # N m
    smoothing_velocity: 0.01              # rad/s
  torque_limits: urdf
environment:
  kind: free
reference:
  kind: circle
  space: cartesian
  start: current
  radius: 0.08                            # m
  period: 4.0                             # s (0.126 m/s)
  axis_u: [0.0, 1.0, 0.0]
  axis_w: [0.0, 0.0, 1.0]
  ramp: 1.0                               # s
controller:
  type: jung_hsia_impedance
  model: perturbed
  model_perturbation:
    mass_scale: [1.3, 0.7, 1.3]           # per body (link1, link2, link3)
    inertia_scale: [1.3, 0.7, 1.3]
  params:
    inertia: 5.0                          # M, kg
    stiffness: 2500.0                     # K, N/m
    damping_ratio: 1.0                    # B = 2 sqrt(K M) = 224 N s/m
    compensator: nn
    n_hidden: 10
    learning_rate: 0.01
    momentum: 0.5
    input_spacing_steps: 1
    acceleration_filter_hz: 30.0
simulation:
  duration_s: 20.0                      # the benchmark runs 60 s (--set simulation.duration_s=60)
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: rk4    # tool path within 1.9e-8 m vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py
                     # (semi-implicit Euler: 1.5e-5 m)
outputs:
  plots: true
  viewer: true
