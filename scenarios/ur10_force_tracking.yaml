# Roveda et al., section IV / V-B: iterative force-tracking learning with reinforcement on the UR10.
# The tool approaches along +x with the V-A cycloid until the pressing force exceeds 5 N (the surface
# is found), then tracks f_d = 10 N with the set-point law (15); the learner tunes Gp by (17)-(18)
# and the additional damping ratio xi by (20)-(23) from the logarithmic decrement of the force peaks,
# and stops by Remark 3 (|P_Gp| <= 0.1 and |P_xi| <= 0.05). The environment — a compliant plate with
# its own mass, under-damped (a car-door-like part) — is unknown to the controller.
# Figures: benchmarks/roveda_reproduction.py.
#
# The robot is the example-robot-data UR10 as loaded (no added rotor inertia; until issue #12 the
# scenario added 0.1 kg m^2 per joint and ran physics at 0.25 ms, see ur10_friction_learning.yaml).
# The plant has no friction here (it isolates the force-tracking learner; the benchmark also runs it
# with Table I friction compensated by the friction learner's result).
name: ur10_force_tracking
description: Roveda IV / V-B — force-tracking gain and damping learned over repetitions (UR10, 10 N)
seed: 0
robot:
  name: ur10
  tool_frame: tool0
  q0: [-1.5707963268, -1.5707963268, 1.5707963268, -1.5707963268, -1.5707963268, 0.0]
plant:
  actuation_delay_steps: 0            # NOT the learning scenarios' 1 period: with one 8 ms period of delay the V-B
                                      # contact loop of the bare UR10 (no added rotor inertia) diverges in trial 1
                                      # (measured, issue #12; with 0.1 kg m^2 armature per joint it stays stable)
  perturbation:
    mass_scale: 1.02
  friction: null
  torque_limits: urdf
environment:
  kind: moving_plane                  # impctl.sim.contact.MassSpringDamperPlane
  mass_kg: 5.0                        # the plate's own mass
  stiffness_npm: 5000                 # "environment stiffness" of issue #5 (1e3, 5e3, 2e4 in the benchmark)
  damping_nspm: 15.81                 # xi_e = d / (2 sqrt(k m)) = 0.05: under-damped
  contact_stiffness_npm: 100000.0     # tool-plate contact, in series with the plate spring
  contact_damping_nspm: 50.0
  point_offset_m: [0.005, 0.0, 0.0]   # the plate's rest surface 5 mm ahead of the tool
  normal: [-1.0, 0.0, 0.0]            # it pushes back along -x
reference:
  kind: cycloidal                     # the V-A approach: x^d keeps moving until contact is detected
  space: cartesian
  start: current
  offset: [0.2, 0.0, 0.0]
  duration: 8.0
  t0: 0.5
controller:
  type: roveda_force_tracking_impedance
  model: nominal
  params:
    inertia: 10.0                     # M = diag(10, ...)
    stiffness: [100, 100, 100, 10, 10, 10]
    damping_ratio: 1.0                # other axes and the approach (V-B gives no D)
    force_axis: x
    push_sign: 1.0
    target_force_n: 10.0              # f_d
    contact_threshold_n: 5.0          # "detecting f_x > 5 N"
learner:
  type: roveda_force_tracking
  trials: 8
  params:
    target_force_n: 10.0
    force_gain_init: 1.0              # Gp(1)
    damping_ratio_init: 1.0           # xi(1)
    gain_rate_gp: 1.0                 # G_Gp
    gain_rate_xi: 10.0                # G_xi
    tolerance_gp: 0.1                 # Remark 3
    tolerance_xi: 0.05
    steady_window_s: 0.5
    peak_min_amplitude_n: 0.05
    # robust estimates (deviations, issue #14; null / null / null gives the literal ones): a zero-phase 10 Hz
    # low-pass of the measured force; the sensor noise measured before contact and the contact loop's own
    # force fluctuation set the resolution (4 sigma) an overshoot or peak must exceed; the peaks of (21) and
    # f_max of (24) from the step response's successive lobes; f_d / f_s bounded to [1/2, 2] in (17); xi
    # bounded by sqrt(M/K) / (2 T) = 19.8 (the sampled loop's damping limit, from the controller's M, K).
    # On this bare UR10 the force feedback drives the tool with (M Lambda^-1 - 1) ~ 15 times the sensor
    # noise, so with 0.2 N of noise the TRUE force fluctuates 0.55-0.75 N rms whatever G_p and xi; the
    # literal estimates read that as ringing (benchmarks/roveda_noise.py; learning/roveda.py "Robustness").
    force_filter_cutoff_hz: 10.0
    peak_noise_sigmas: 4.0
    force_ratio_max: 2.0
    damping_ratio_max: auto
task:
  force_target_n: 10.0
  force_axis: [-1.0, 0.0, 0.0]        # the measured force on the robot is along -x
  contact_threshold_n: 5.0
  failure:                            # a trial meeting one of these is "failed" (impctl.outcome)
    force_max_n: 30.0                 # 3 f_d: an impact the part would not survive
    contact_loss_max_s: 0.1           # out of contact for longer than 0.1 s after touching
    saturation_fraction_max: 0.05     # joint torques at the URDF limits in > 5 % of the samples
simulation:
  duration_s: 10.0
  physics_dt_s: 0.001
  control_dt_s: 0.008
  integrator: semi_implicit_euler    # with implicit friction (Table I friction is stiff): force RMS error within 5 %
                                     # vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py; RK4 (explicit
                                     # friction) at 1 ms: 35 %
outputs:
  plots: true
  viewer: true
