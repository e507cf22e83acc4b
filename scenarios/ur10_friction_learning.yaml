# Roveda et al., section III / V-A: iterative friction learning with reinforcement on the UR10.
# Free motion along x with the cycloidal reference of V-A in Cartesian impedance (M 5, K 5000/250,
# xi 0.7) with dynamics compensation (appendix B); the plant carries the Table I friction (eq. (25),
# Stribeck reading) that the controller does not know. The learner runs iteration k = 0 without
# compensation (G from R(:, 0)), k = 1 with Table IV, then eqs. (6)-(10); exits: rho, n, sigma.
# Figures: benchmarks/roveda_reproduction.py (the closing note of issue #5).
#
# The robot is the example-robot-data UR10 as loaded (no added rotor inertia): Table I's friction is
# stiff against the bare wrist (M66 = 5.7e-4 kg m^2), so the simulator integrates it implicitly
# (simulation.friction_integration: implicit, the default; see impctl/sim/plant.py) and runs at 1 ms.
# Until issue #12 the scenario added 0.1 kg m^2 of armature per joint and ran physics at 0.25 ms.
# Measured on this bare robot (benchmarks/roveda_envelope.py, roveda_reproduction.py): the V-A impedance's
# rotational target inertia (5 kg m^2) against the wrist's 5e-4..1.3e-2 kg m^2 leaves the loop 0.03-0.7 N m/rad
# stiff against unmodelled joint torques, so even the TRUE friction compensated keeps P_E at 0.71 P(0)
# (0.60 without the delay): Roveda's P_best/P(0) <= 0.5 cannot be met here (the rule: 0.977). With 0.01 kg m^2
# of armature the floor is 0.10 P(0) (rule 0.93 in 40 iterations), with 0.1 kg m^2 0.19 (rule 0.52).
name: ur10_friction_learning
description: Roveda III / V-A — friction parameters learned over repetitions of a free x motion (UR10)
seed: 0
robot:
  name: ur10
  tool_frame: tool0
  q0: [-1.5707963268, -1.5707963268, 1.5707963268, -1.5707963268, -1.5707963268, 0.0]  # +x is tangential
plant:
  actuation_delay_steps: 1            # a torque acts one control period after the measurement it came from (a real
                                      # robot's fieldbus; impctl.sim.actuators); 0 gives the ideal loop
  perturbation:
    mass_scale: 1.02                  # the controller's rigid-body model is 2 % off (cf. Table VI residuals)
  friction:
    kind: exponential
    preset: roveda_table_i            # the truth; the controller never sees it
    smoothing_velocity: 0.01          # rad/s
  torque_limits: urdf
environment:
  kind: free
reference:
  kind: cycloidal                     # x^d = x0 + h (c - sin(2 pi c) / (2 pi)), V-A
  space: cartesian
  start: current
  offset: [0.2, 0.0, 0.0]             # h = 0.2 m (the paper gives no h)
  duration: 8.0                       # c = 0:0.001:1 sampled at 125 Hz
  t0: 0.5
controller:
  type: roveda_friction_impedance
  model: nominal
  friction: null                      # F_p^0 = 0; the learner sets the estimate before every trial
  params:
    inertia: 5.0                      # M = diag(5, ...) (kg, kg m^2)
    stiffness: [5000, 5000, 5000, 250, 250, 250]   # N/m, N m/rad
    damping_ratio: 0.7                # D_ii = 2 xi sqrt(K_ii M_ii)
learner:
  type: roveda_friction
  trials: 41                          # iterations k = 0..40
  params:
    initial_params: roveda_table_iv   # F_p at k = 1 (eta1 = alpha1, eta2 = eta3 = alpha2)
    prior_params: initial             # F̄_p of G = diag(R(:, 0))^-1 F̄_p kappa_f
    kappa_f: 0.1                      # V-A range [0.01, 0.1]
    reduction_lambda: 0.5             # V-A
    tolerance_rho_nm: 0.0             # rho (N m); 0: never
    patience_sigma: 5                 # sigma iterations without improving min P
    max_iterations_n: 40              # n
    divergence_ratio: 2.0             # P(k) > 2 min P counts as over-compensation / divergence
    smoothing_velocity_radps: 0.01
    signal: E                         # the paper's error function; "mapped" = our variant
task:
  force_axis: [1.0, 0.0, 0.0]
simulation:
  duration_s: 9.5
  physics_dt_s: 0.001                 # with implicit friction (explicit would diverge within 16 ms)
  control_dt_s: 0.008                 # 125 Hz, as the paper's UR10 controller
  integrator: semi_implicit_euler    # with implicit friction (Table I friction is stiff): tool path within 1.2e-4 m
                                     # vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py; RK4 (explicit
                                     # friction) diverges within 8 ms
outputs:
  plots: true
  viewer: true
