# The robustness atlas: one entry per method (impctl atlas METHOD; impctl atlas all runs every
# entry). Adding a method is adding an entry here: its scenario, its baseline (another scenario
# and/or overrides), the headline metric (the summary.json key as the sweep table names it, lower
# is better), and the 2-D maps (two axes of --set keys with their values; a list-valued key gives
# its axis "ticks"). Success of a cell = the share of its seeds whose run status is "ok"
# (impctl.outcome: every failure condition, the learner's exit condition).
#
# Settings are chosen cheap (short durations, 1 seed per cell) so that each atlas regenerates in a
# few minutes on one core; every entry's "set" states them. Control delay: plant.actuation_delay_steps
# (whole control periods between the measurement a torque is computed from and its application).
roveda:
  title: Roveda et al. — force-tracking learning of G_p and ξ (UR10, 10 N on a compliant plate)
  label: "learned G_p and ξ (section IV, robust estimates), ≤ 8 trials"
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
    - x: {key: environment.stiffness_npm, values: [1000, 5000, 20000], label: "plate stiffness (N/m)"}
      y: {key: plant.actuation_delay_steps, values: [0, 1, 2, 4], label: "control delay (periods of 8 ms)"}
li_ge:
  title: Li & Ge — NN learning impedance control (planar 2-DoF arm against a soft wall)
  label: "Li & Ge NN learning impedance (engineered parameterisation), 10 trials"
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
    - x: {key: environment.stiffness_npm, values: [2.0, 20.0, 200.0], label: "wall stiffness (N/m)"}
      y: {key: plant.actuation_delay_steps, values: [0, 2, 5, 10], label: "control delay (periods of 1 ms)"}
duan:
  title: Duan et al. — sequential LfD with variable impedance (4-DoF WAM, tennis-ball placement)
  label: "learned DS + variable stiffness from the teaching force (none here: K = K_min = 150 N/m)"
  scenario: duan_placement
  # failure: the scenario's tracking bound, tool within 20 mm of the learned path (duan_placement.yaml)
  set: [simulation.duration_s=6.0]
  headline: {metric: metrics.position_error_rms_m, label: "tool position error RMS vs the learned path (m)"}
  baseline:
    label: "constant stiffness K = 800 N/m (K_max; no variable impedance)"
    scenario: duan_placement
    set: [simulation.duration_s=6.0, controller.params.stiffness_min_npm=800.0]
  maps:
    - x: {key: plant.perturbation.mass_scale, values: [0.8, 1.0, 1.3], label: "plant mass / model mass"}
      y: {key: plant.sensors.joint_velocity_noise_radps, values: [0.0, 0.02, 0.1], label: "joint velocity noise σ (rad/s)"}
    - x: {key: plant.perturbation.mass_scale, values: [1.0, 1.05, 1.15], label: "plant mass / model mass"}
      y: {key: plant.actuation_delay_steps, values: [0, 2, 5, 10], label: "control delay (periods of 1 ms)"}
jung_hsia:
  title: Jung & Hsia — NN-compensated impedance with on-line k_e estimate (PUMA 560, 20 N on a wall, model ±30 %)
  label: "NN compensator (7)-(15) and the k̂_e reference (27)"
  scenario: jung_hsia_wall
  # failure: the scenario's conditions (force above 60 N = 3 f_d, out of contact > 0.1 s after the
  # first touch); 8 s = 2 circle periods (the bundled run is 15 s, the benchmark 30 s)
  set: [simulation.duration_s=8.0]
  headline: {metric: metrics.force_rms_error_n, label: "true force RMS error from first contact (N)"}
  baseline:
    label: "no compensator (plain impedance (3)-(4) with the same wrong model and k_e estimate)"
    scenario: jung_hsia_wall
    set: [simulation.duration_s=8.0, controller.params.compensator=none]
  maps:
    - x: {key: environment.stiffness_npm, values: [1000, 10000, 100000], label: "wall stiffness k_e (N/m) (the controller guesses 3300)"}
      y: {key: plant.sensors.force_noise_n, values: [0.0, 0.5, 2.0], label: "force-sensor noise σ (N)"}
    - x: {key: plant.perturbation.mass_scale, values: [0.8, 1.0, 1.25], label: "plant mass scale (on top of the model's ±30 %)"}
      y: {key: reference.period, values: [2.0, 4.0, 8.0], label: "circle period (s) (speed ∝ 1/period)"}
    - x: {key: environment.stiffness_npm, values: [1000, 10000, 100000], label: "wall stiffness k_e (N/m)"}
      y: {key: plant.actuation_delay_steps, values: [0, 2, 5, 10], label: "control delay (periods of 1 ms)"}
jung_hsia_free:
  title: Jung & Hsia — NN-compensated impedance, free-space circle (PUMA 560, model ±30 %, no friction model)
  label: "NN compensator (7)-(15)"
  scenario: jung_hsia_free
  # failure bound (chosen): steady-state tracking RMS over the last quarter of the run ≤ 1 mm
  # (about 1 % of the 8 cm circle radius); 12 s = 3 periods (the NN has learned by ~7 s)
  set: [simulation.duration_s=12.0, task.failure.position_error_rms_final_max_m=0.001]
  headline: {metric: metrics.position_error_rms_final_m, label: "tool position error RMS, last quarter (m)"}
  baseline:
    label: "no compensator (plain impedance (3)-(4) with the same wrong model)"
    scenario: jung_hsia_free
    set: [simulation.duration_s=12.0, task.failure.position_error_rms_final_max_m=0.001,
          controller.params.compensator=none]
  maps:
    - x: {key: reference.period, values: [2.0, 4.0, 8.0], label: "circle period (s) (speed ∝ 1/period)"}
      y: {key: plant.actuation_delay_steps, values: [0, 2, 5, 10], label: "control delay (periods of 1 ms)"}
    - x: {key: plant.perturbation.mass_scale, values: [0.7, 1.0, 1.5], label: "plant mass scale (on top of the model's ±30 %)"}
      y: {key: plant.sensors.joint_velocity_noise_radps, values: [0.0, 0.01, 0.05], label: "joint velocity noise σ (rad/s)"}
huang_chien:
  title: Huang & Chien — FAT adaptive impedance, no link model (planar flexible-joint arm, DC motors, 5 cm circle)
  label: "FAT (II-B), no link model: 5-harmonic Fourier weights learned on line"
  scenario: huang_chien_free
  # failure bound: steady-state impedance-tracking RMS over the last quarter ≤ 1 mm (issue 11's
  # acceptance figure for this task; 2 % of the circle radius); 16 s = 8 periods of T = 2 s
  # (FAT is within 10 % of its final error by period 7; the bundled run is 60 s)
  set: [simulation.duration_s=16.0, task.failure.position_error_rms_final_max_m=0.001]
  headline: {metric: metrics.position_error_rms_final_m, label: "tool position error RMS, last quarter (m)"}
  baseline:
    label: "known model (II-A, granted the URDF link model; huang_chien_known_free)"
    scenario: huang_chien_known_free
    set: [simulation.duration_s=16.0, task.failure.position_error_rms_final_max_m=0.001]
  maps:
    - x: {key: plant.transmission.stiffness_nm_per_rad, values: [300, 1000, 3000, 10000], label: "joint transmission stiffness K (N·m/rad)"}
      y: {key: plant.perturbation.mass_scale, values: [0.8, 1.0, 1.25], label: "plant link mass / URDF mass"}
    - x: {key: reference.amplitude, values: [[0.025, 0.025, 0.0], [0.05, 0.05, 0.0], [0.1, 0.1, 0.0]],
          ticks: [0.025, 0.05, 0.1], label: "circle radius (m) at T = 2 s (speed ∝ radius)"}
      y: {key: plant.actuation_delay_steps, values: [0, 1, 2, 5], label: "control delay (periods of 1 ms)"}
