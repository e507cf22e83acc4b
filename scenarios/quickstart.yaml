# Quickstart: a UR10 in Cartesian impedance with dynamics compensation (Roveda appendix B,
# eqs. (30)-(32)) approaches a spring-damper wall below its tool and presses it with 10 N.
#
# Steady state of two springs in series: the controller's stiffness K_z = 500 N/m and the
# wall's 5000 N/m. The reference goes 2.2 cm past the wall surface, so the force settles at
# f = K_z k_w / (K_z + k_w) * 0.022 m = 10.0 N.
name: quickstart
description: UR10 Cartesian impedance pressing a spring-damper wall with 10 N
seed: 0
robot:
  name: ur10              # example-robot-data's UR10
  tool_frame: tool0
  q0: home                # [0, -pi/2, pi/2, -pi/2, -pi/2, 0] rad
plant:
  perturbation:           # the true link inertias are 10 % above the nominal model's; masses
    inertia_scale: 1.1    # and CoMs are right, so the statics (and the 10 N) are unaffected
  torque_limits: urdf
  sensors:
    force_noise_n: 0.05   # N, gaussian
    force_cutoff_hz: 100
environment:
  kind: plane             # unilateral spring-damper: pushes, never pulls
  stiffness_npm: 5000
  damping_nspm: 20
  point_offset_m: [0.0, 0.0, -0.03]   # the wall surface is 3 cm below the initial tool position
  normal: [0.0, 0.0, 1.0]
reference:
  kind: quintic
  space: cartesian
  start: current
  offset: [0.0, 0.0, -0.052]          # 2.2 cm past the wall surface
  duration: 1.5
controller:
  type: cartesian_impedance
  model: nominal          # knows the URDF's inertias, not the plant's
  params:
    inertia: [5, 5, 5, 0.5, 0.5, 0.5]          # kg, kg m^2
    stiffness: [1000, 1000, 500, 100, 100, 100]  # N/m, N m/rad
    damping_ratio: 1.0
task:
  force_target_n: 10.0
  force_axis: [0, 0, 1]
simulation:
  duration_s: 3.0
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: semi_implicit_euler    # the closed-loop speed benchmark's scenario (bench_closed_loop.py and its
                                     # hand-written loop are semi-implicit Euler); its cost in accuracy, measured
                                     # against RK4 at h/8 (benchmarks/integrator_choice.py): tool path within
                                     # 9.1e-5 m (RK4: 2.0e-6 m), force RMS error -0.9 %, the same steady 10.03 N
outputs:
  plots: true
  viewer: true
