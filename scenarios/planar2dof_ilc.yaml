# P-type ILC of the feed-forward torque on the Li/Ge planar arm (robot_models/planar_2dof):
# a weak PD with the NOMINAL gravity model tracks a quintic joint reference while the tip
# touches a soft wall; the plant is 20 % heavier than the model, so the first trial lags and
# the learned feed-forward removes the error over 30 trials.
name: planar2dof_ilc
description: P-type ILC of joint feed-forward torque, planar 2-DoF arm touching a wall
seed: 1
robot:
  name: planar_2dof
  tool_frame: ee
  gravity_mps2: [0.0, -9.81, 0.0]     # the arm moves in a vertical plane (gravity along -y)
  q0: [-1.0471975512, 2.0943951024]   # [-pi/3, 2pi/3] rad (Li/Ge section 4); tip at (0.2, 0)
plant:
  actuation_delay_steps: 1            # a torque acts one control period after the measurement it came from (a real
                                      # robot's fieldbus; impctl.sim.actuators); 0 gives the ideal loop
  perturbation:
    mass_scale: 1.2
  friction:
    kind: viscous_coulomb
    viscous: 0.05       # N m s/rad
    coulomb: 0.02       # N m
  torque_limits: urdf
environment:
  kind: plane
  stiffness_npm: 200
  damping_nspm: 2
  point_m: [0.29, 0.0, 0.0]           # wall at x = 0.29 m, the tip reaches it near the end
  normal: [-1.0, 0.0, 0.0]
reference:
  kind: quintic
  space: joint
  start: current
  goal: [-0.7227342478, 1.4454684956]  # tip at (0.3, 0) m
  duration: 1.0
controller:
  type: pd_gravity
  model: nominal
  params:
    kp: 20.0            # N m/rad
    kd: 1.0             # N m s/rad
learner:
  type: p_ilc
  trials: 30
  params:
    gain_p: 10.0        # N m/rad
    gain_d: 0.5         # N m s/rad
    # joint RMS error at trial 30 (measured): lead 10 + Q-filter 1.0e-4 rad, falling every trial;
    # lead 10 alone 1.5e-4; lead 1 alone: lowest 9.1e-4 at trial 9, then it grows to 1.7e-3
    lead_steps: 10      # 10 ms lead: the closed loop's phase lag (1 sample is not enough here)
    q_filter_cutoff_hz: 10.0   # zero-phase Q-filter (Butterworth, filtfilt)
  stop:
    metric: joint_error_rms_rad
    tolerance: 1.0e-5
task:
  force_axis: [-1.0, 0.0, 0.0]        # the wall pushes the tip along -x
simulation:
  duration_s: 1.2
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: rk4    # joints within 4.2e-6 rad vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py
                     # (semi-implicit Euler: 1.2e-4 rad)
outputs:
  plots: true
  viewer: true
