# The robustness atlas: one entry per method (impctl atlas METHOD). Adding a method is adding an
# entry here: its scenario, its baseline (another scenario and/or overrides), the headline metric
# (the summary.json key as the sweep table names it, lower is better), and the 2-D maps (two axes
# of --set keys with their values). Success of a cell = the share of its seeds whose run status is
# "ok" (impctl.outcome: every failure condition, the learner's exit condition).
roveda:
  title: Roveda et al. — force-tracking learning of G_p and ξ (UR10, 10 N on a compliant plate)
  scenario: ur10_force_tracking
  set: []
  headline: {metric: metrics.last.force_rms_error_n, label: "force RMS error after contact, last trial (N)"}
  baseline:
    label: "fixed gains G_p = 1, ξ = 1 (the first trial, no learning)"
    scenario: ur10_force_tracking
    set: [learner.trials=1]
  maps:
    - x: {key: environment.stiffness_npm, values: [1000, 5000, 20000], label: "plate stiffness (N/m)"}
      y: {key: plant.sensors.force_noise_n, values: [0.0, 0.2, 0.5], label: "F/T noise σ (N)"}
    - x: {key: plant.perturbation.mass_scale, values: [0.8, 1.02, 1.25], label: "plant mass / model mass"}
      y: {key: reference.duration, values: [4.0, 8.0], label: "approach duration (s) (speed ∝ 1/duration)"}
li_ge:
  title: Li & Ge — NN learning impedance control (planar 2-DoF arm against a soft wall)
  scenario: li_ge_contact
  set: [learner.trials=10]
  headline: {metric: metrics.last.impedance_error_max_nm, label: "max impedance error ‖w‖, trial 10 (N·m)"}
  baseline:
    label: high-gain learning impedance "[16]" (li_ge_baseline_contact)
    scenario: li_ge_baseline_contact
    set: [learner.trials=10]
  maps:
    - x: {key: environment.stiffness_npm, values: [2.0, 20.0, 200.0], label: "wall stiffness (N/m)"}
      y: {key: plant.sensors.force_noise_n, values: [0.0, 0.01, 0.1], label: "force noise amplitude (N)"}
    - x: {key: plant.perturbation.mass_scale, values: [0.8, 1.0, 1.5], label: "plant mass scale (no model granted)"}
      y: {key: reference.duration, values: [0.7, 1.0], label: "motion duration (s) (speed ∝ 1/duration)"}
duan:
  title: Duan et al. — sequential LfD with variable impedance (4-DoF WAM, tennis-ball placement)
  scenario: duan_placement
  set: [simulation.duration_s=6.0]
  headline: {metric: metrics.position_error_rms_m, label: "tool position error RMS vs the learned path (m)"}
  baseline:
    label: "constant stiffness K = 800 N/m (K_max; no variable impedance)"
    scenario: duan_placement
    set: [simulation.duration_s=6.0, controller.params.stiffness_min_npm=800.0]
  maps:
    - x: {key: plant.perturbation.mass_scale, values: [0.8, 1.0, 1.3], label: "plant mass / model mass"}
      y: {key: plant.sensors.joint_velocity_noise_radps, values: [0.0, 0.02, 0.1], label: "joint velocity noise σ (rad/s)"}
# Jung & Hsia and Huang & Chien: add entries here when their scenarios land (scenario, baseline, maps).
