# Li/Ge section 4's comparison method "[16]": learning impedance control from BOUNDS of the
# dynamics (sign function, high-gain switching term, learning rate L = 0.04 I), free space (Fig. 8).
# Reconstructed from Li/Ge's description (Remark 4, section 4); what and why is in the
# docstring of impctl.controllers.li_ge.LiGeHighGainBaseline. Everything else as the NN run
# (same robot, gravity choice, reference, target impedance, K = I, Lambda/Gamma, force filter).
name: li_ge_baseline_free
description: Li/Ge's baseline [16] (learning the dynamics' bounds, sign function), free space (Fig. 8)
seed: 0
robot:
  name: planar_2dof
  tool_frame: ee
  gravity_mps2: [0.0, 0.0, -9.81]     # normal to the plane of motion: no gravity torque (see li_ge_free.yaml)
  q0: [-1.0471975511965976, 2.0943951023931953]   # [-pi/3, 2pi/3] rad
plant:
  actuation_delay_steps: 1            # a torque acts one control period after the measurement it came from (a real
                                      # robot's fieldbus; impctl.sim.actuators); 0 gives the ideal loop
  torque_limits: urdf                 # 100 N m, never reached
environment:
  kind: free
reference:
  kind: quintic                       # Li/Ge eq. (43): x_d = 0.2 + 0.1 (6t^5 - 15t^4 + 10t^3), y_d = 0
  space: cartesian
  start: current                      # (0.2, 0, 0) m
  goal: [0.3, 0.0, 0.0]
  duration: 1.0
controller:
  type: li_ge_high_gain
  model: none                         # no dynamic model
  params:
    md: 0.1                           # kg m^2
    cd: 8.0                           # N m s/rad
    gd: 8.0                           # N m/rad
    feedback_gain: 1.0                # K = I, N m s/rad
    switching: sign                   # [16]: sign function
    initial_bounds: 0.0               # the bounds are learned from zero
    lambda_root: small
    task_axes: [x, y]
learner:
  type: li_ge_high_gain
  trials: 30
  params:
    rate: 0.04                        # L = 0.04 I (section 4)
    law: current                      # bounds updated pointwise in time with the current trial's z-bar
  keep_trials: all
simulation:
  duration_s: 1.0                     # t_f
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: rk4    # tool path within 7e-15 m vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py
                     # (semi-implicit Euler: 7.6e-5 m)
outputs:
  plots: true
  viewer: true
