# Li/Ge, NN learning impedance control (RBF networks for M, C, G; iterative learning), section 4,
# first case: the planar 2-DoF arm in free space, 30 trials from the same initial state.
#
# Section 4's values are kept: q(0) = [-pi/3, 2pi/3] (tip at (0.2, 0) m), the quintic x_d(t) of
# eq. (43) from x = 0.2 to 0.3 m in t_f = 1 s, Md = 0.1 I, Cd = 8 I, Gd = 8 I, K = I,
# S_M = 0.33 I, S_C = 0.25 I, S_G = 0.33 I, S_B = 0.67 I, 10 nodes per network.
#
# GRAVITY (the paper does not say): perpendicular to the plane of motion, so the gravity torque
# is zero (the arm moves in a horizontal plane). Reasons: the paper's arm "moves in the X-Y plane"
# with joints about Z and was simulated with the Robotics Toolbox, whose default gravity is along
# Z; and the magnitudes in Fig. 8 (|w| about 1 N m, y error below 2 mm) are those of this case
# (a vertical plane gives |w| about 15 N m at k = 1). benchmarks/li_ge_reproduction.py also runs
# the vertical plane (gravity_mps2: [0, -9.81, 0]).
#
# ENGINEERED parameterisation (the literal one diverges within the first trial at 1 kHz; see the
# benchmark). Changed from the paper, each named in impctl/controllers/li_ge.py and
# impctl/learning/li_ge.py:
#   centres: trajectory        (paper: every centre at 0.1, sigma^2 = 1 -> activations ~0.005)
#   switching: saturation, boundary_layer_radps: 0.5   (paper: sgn; Remark 4's smooth threshold)
#   law: previous, lead_steps: 5, q_filter_cutoff_hz: 20, gain_bound: 1.0
#                              (paper: eq. (23) inside the trial with the current z-bar)
# The literal run: --set controller.params.centres=paper --set controller.params.switching=sign
#   --set learner.params.law=current --set learner.params.lead_steps=0
#   --set learner.params.q_filter_cutoff_hz=null --set learner.params.gain_bound=null
name: li_ge_free
description: Li/Ge NN learning impedance control, planar 2-DoF arm, free space (section 4, case 1)
seed: 0
robot:
  name: planar_2dof
  tool_frame: ee
  gravity_mps2: [0.0, 0.0, -9.81]     # normal to the plane of motion: no gravity torque (see above)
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
  type: li_ge_nn
  model: none                         # no dynamic model: the networks learn M, C, G
  params:
    md: 0.1                           # kg m^2   (target impedance, eq. (44), joint space)
    cd: 8.0                           # N m s/rad
    gd: 8.0                           # N m/rad
    feedback_gain: 1.0                # K = I, N m s/rad (eq. (22))
    n_nodes: 10
    centres: trajectory               # ENGINEERED (paper: paper, centre_value 0.1, sigma2 1)
    centre_width: 1.0
    switching: saturation             # ENGINEERED (paper: sign)
    boundary_layer_radps: 0.5
    lambda_root: small                # Lambda = 1.013 1/s, Gamma = 78.99 1/s (eq. (11))
    task_axes: [x, y]
learner:
  type: li_ge_nn
  trials: 30
  params:
    s_m: 0.33
    s_c: 0.25
    s_g: 0.33
    s_b: 0.67
    law: previous                     # ENGINEERED (paper: current)
    lead_steps: 5
    q_filter_cutoff_hz: 20.0
    gain_bound: 1.0                   # N m s/rad (= K: |1 - gamma/K| = 0 at low frequency)
  keep_trials: all                    # Figs. 2-4 need k = 1, 10, 30
simulation:
  duration_s: 1.0                     # t_f
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: rk4    # tool path within 7e-15 m vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py
                     # (semi-implicit Euler: 7.6e-5 m)
outputs:
  plots: true
  viewer: true
