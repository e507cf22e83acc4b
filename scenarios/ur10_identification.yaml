# UR10 dynamic identification by least squares (Roveda et al., appendix A), simulated plant.
#
#   impctl identify scenarios/ur10_identification.yaml --out results/ur10_identification
#
# Training along Roveda eq. (27) with Table III, validation along Table V; the nominal start
# (and the prior of the physically consistent fit) is Table II's CAD masses and principal
# inertias with example-robot-data's centres of mass (Table II gives none). The TRUE plant is the
# example-robot-data UR10 perturbed below, with viscous + Coulomb friction of Table IV's
# magnitude. Measured torque = k_t · (current + noise), Roveda eq. (28).
# The identification never reads the plant's parameters: it sees only the logged q, q̇, τ.
name: ur10_identification
seed: 7
robot:
  name: ur10
  tool_frame: tool0
  q0: home
  # reflected rotor inertias (an assumption: the paper gives none). Part of the robot, so the
  # nominal model and the plant share them; the identification estimates them anyway. Without
  # them Table IV's wrist friction on the bare URDF wrist inertias (~6e-4 kg·m²) makes the plant
  # too stiff for a 1 kHz simulation.
  armature_kgm2: [1.5, 1.5, 0.6, 0.2, 0.2, 0.2]
plant:
  perturbation:                 # truth = URDF perturbed (and so different from Table II too)
    mass_scale: [1.0, 1.08, 0.93, 1.05, 0.95, 1.2]
    com_offset_m: [[0.0, 0.0, 0.0], [0.01, 0.0, -0.02], [0.0, 0.005, 0.015], [0.0, 0.003, 0.0],
                   [0.002, 0.0, 0.004], [0.0, 0.0, 0.01]]
    inertia_scale: 1.2
  friction:                     # Table IV's magnitude (Roveda: viscous 79.63 ... 8.22, Coulomb 21.26 ... 1.51)
    kind: viscous_coulomb
    viscous: [75.0, 60.0, 30.0, 8.0, 15.0, 12.0]
    coulomb: [20.0, 18.0, 10.0, 2.5, 2.8, 1.5]
    smoothing_velocity: 0.01
  torque_limits: urdf
# semi_implicit_euler: the fit is limited by the torque noise, not the integrator (rk4 gives the same validation
# RMS, 0.1757 against 0.1759 N m on joint 1, at 3x the data-generation time; issue #12)
simulation: {physics_dt_s: 0.0005, control_dt_s: 0.001, integrator: semi_implicit_euler}
identification:
  nominal: roveda_table_ii      # roveda_table_ii | urdf
  training:
    reference: {kind: sum_of_cosines, table: III, q0: home, phase: random}   # Roveda eq. (27), Table III
    duration_s: 60.0            # one period of f2; peak joint-6 speed 2.97 rad/s (limit 3.2)
  validation:
    reference: {kind: sum_of_cosines, table: V, q0: home, phase: random}     # Roveda eq. (27), Table V
    duration_s: 60.0
  data:
    source: closed_loop         # closed_loop (simulator + PD/feed-forward tracking) | inverse_dynamics
    sample_rate_hz: 125.0       # the UR10 controller's logging rate in the paper
    derivatives: filter         # zero-phase low-pass + differentiation, as for a real log
    filter_cutoff_hz: 10.0
    filter_order: 4
    tracking: {kp: [4000, 4000, 2000, 500, 500, 500], kd: [200, 200, 100, 20, 20, 20]}
  measurement:
    current_noise_a: 0.1        # σ of the current noise [A]; σ_τ = k_t σ_i = 1.27 N·m
    k_t_nmpa: 12.7              # Roveda: k_t = 12.7 N·m/A
    torque_noise_nm: 0.0
  model:
    friction: viscous_coulomb   # none | viscous_coulomb (eq. (26)) | exponential (eq. (25))
    friction_offset: false
    armature: true
    method: physically_consistent      # written to model.yaml
    compare: [ols, wls, roveda_mass_com]
outputs: {plots: true}
