# Duan et al. 5.1, placing a tennis ball: 4 kinesthetic demonstrations (simulated teacher, no
# force) to the same target, an OS-ELM motion model learned chunk by chunk, reproduced on the
# WAM from an unseen start (one of the 12 of benchmarks/duan_reproduction.py). No teaching force:
# the stiffness stays at K_min = 150 N/m everywhere.
name: duan_placement
description: Duan et al. 5.1, tennis-ball placement from an unseen start on the 4-DoF WAM
seed: 0
robot:
  name: wam_4dof
  tool_frame: tool
  q0: [0.31461931720159975, 0.8559801919263555, 0.18661333034275895, 1.959732149073886]  # tool at (0.544, 0.252, 0.014) m
plant:
  # the controller's model (model: nominal) is the URDF; the true arm differs, and its encoders
  # and differentiated velocities are noisy (measured effect: benchmarks/duan_reproduction.py)
  perturbation:
    mass_scale: 1.05            # link masses 5 % heavier than the model
    com_offset_m: 0.005         # CoMs 5 mm off along every axis
    inertia_scale: 1.1
  torque_limits: urdf
  sensors:
    joint_position_noise_rad: 1.0e-4     # rad, gaussian (encoder resolution order)
    joint_velocity_noise_radps: 0.01     # rad/s, gaussian (filtered differentiated velocity)
environment:
  kind: free
reference:
  kind: constant
  space: cartesian
  position: current     # placeholder; the controller's own x_d is in info/desired_position
controller:
  type: duan_unified
  model: nominal
  params:
    demonstration:
      kind: placement
      n_demos: 4
      target_spread_m: 0.001   # the teacher's final points scatter by 1 mm
    hidden_nodes: 150
    stabilization: constrained_clf
task:
  failure:
    # Tracking bound of the placement (a failure condition, impctl/outcome.py): the tool may not
    # leave its learned path x_d by more than 20 mm anywhere. Chosen from the task: the ball
    # (tennis ball, ITF diameter 65.4-68.6 mm, radius ~33 mm) is carried 6 cm above the target and
    # set down on it (impctl/duan/demonstrations.py placement_teacher, lift_m = 0.06). 20 mm is a
    # third of that clearance and ~0.6 of the ball's radius: further off, the ball is set down
    # visibly off its spot or meets the surface before the target. (The paper's own figure, 1.86 mm
    # mean final-point error of the learned generator, is about the path, not its execution.)
    position_error_max_m: 0.02
simulation:
  duration_s: 10.0
  physics_dt_s: 0.001
  control_dt_s: 0.001
  integrator: rk4    # tool path within 1e-13 m vs RK4 at h/8 over trial 1, benchmarks/integrator_choice.py
                     # (semi-implicit Euler: 1.2e-4 m)
outputs:
  plots: true
  viewer: true
