# Li/Ge NN learning impedance control in JOINT space on the UR10 (no paper numbers: the issue
# asks whether the same method runs on a 6-DoF industrial arm). Free space, gravity along -z,
# a quintic joint motion of 0.3 rad per joint in 1 s from home, then 0.2 s of hold (the last
# samples of a trial cannot be learned with a lead: the hold keeps that edge off the motion).
#
# Same method and the same engineered law as li_ge_free.yaml, with the gains scaled to the
# robot (the section-4 values are for a 1 kg, 0.2 m arm):
#   target impedance per joint: Md = (1, 1, 0.5, 0.05, 0.05, 0.005) kg m^2, Cd = Gd = 20 Md
#     (per joint Lambda = 1.056 1/s, Gamma = 18.94 1/s);
#   K = (300, 300, 150, 2, 2, 0.3) N m s/rad: K > M Lambda for every joint (the contraction
#     condition of the learning, see impctl/controllers/li_ge.py) and K dt / M < 2 for the
#     light wrist (discrete-time stability at 1 kHz); orders of magnitude of the link inertias
#     are design knowledge, the controller itself is given no model;
#   S_M, S_C, S_G = 0.0033, 0.0025, 0.0033 (the paper's / 100, so that the normalised law's
#     bound gain_bound = K is what limits the step); s_b: null (no switching term: its single
#     bound B for all joints would switch the 0.0005 kg m^2 wrist as hard as the shoulder;
#     Li/Ge Remark 5 allows dropping it).
name: li_ge_ur10_joint
description: Li/Ge NN learning impedance control in joint space on the UR10, free space
seed: 0
robot:
  name: ur10
  tool_frame: tool0
  gravity_mps2: [0.0, 0.0, -9.81]
  q0: home                            # [0, -pi/2, pi/2, -pi/2, -pi/2, 0] rad
plant:
  actuation_delay_steps: 1            # a torque acts one control period after the measurement it came from (a real
                                      # robot's fieldbus; impctl.sim.actuators); 0 gives the ideal loop
  torque_limits: urdf
environment:
  kind: free
reference:
  kind: quintic
  space: joint
  start: current
  offset: [0.3, -0.3, 0.3, 0.3, 0.3, 0.3]   # rad
  duration: 1.0
controller:
  type: li_ge_nn_joint
  model: none
  params:
    md: [1.0, 1.0, 0.5, 0.05, 0.05, 0.005]          # kg m^2
    cd: [20.0, 20.0, 10.0, 1.0, 1.0, 0.1]           # N m s/rad
    gd: [20.0, 20.0, 10.0, 1.0, 1.0, 0.1]           # N m/rad
    feedback_gain: [300.0, 300.0, 150.0, 2.0, 2.0, 0.3]   # N m s/rad
    n_nodes: 10
    centres: trajectory
    switching: saturation
    boundary_layer_radps: 0.5
    lambda_root: small
learner:
  type: li_ge_nn
  trials: 30
  params:
    s_m: 0.0033
    s_c: 0.0025
    s_g: 0.0033
    s_b: null
    law: previous
    lead_steps: 5
    q_filter_cutoff_hz: 20.0
    gain_bound: [300.0, 300.0, 150.0, 2.0, 2.0, 0.3]   # = K, N m s/rad
  keep_trials: first_best_last
simulation:
  duration_s: 1.2
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: rk4    # joints within 9e-13 rad vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py
                     # (semi-implicit Euler: 2.6e-4 rad)
outputs:
  plots: true
  viewer: true
