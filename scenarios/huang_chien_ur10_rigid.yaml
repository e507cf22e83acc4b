# The rigid-model baseline on the plant of huang_chien_ur10.yaml (every value and source there): the
# UR10 with elastic harmonic-drive joints under impctl's Cartesian impedance controller with dynamics
# compensation (Roveda appendix B), which models the joints as rigid. Same target impedance
# (M, B, K per axis) as the Huang & Chien known-model run; the rotor torque is the command.
name: huang_chien_ur10_rigid
description: UR10 with elastic harmonic-drive joints under the rigid-model Cartesian impedance controller (baseline)
seed: 0
robot:
  name: ur10
  tool_frame: tool0
  q0: [0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0.3]
plant:
  torque_limits: urdf
  transmission:
    stiffness_nm_per_rad: [1.0e5, 1.0e5, 5.0e4, 1.5e4, 1.5e4, 1.5e4]
    rotor_inertia_kgm2: [1.0e-4, 1.0e-4, 5.0e-5, 1.5e-5, 1.5e-5, 1.5e-5]
    rotor_damping_nms_per_rad: 1.0e-5
    gear_ratio: 101.0
environment:
  kind: free
reference:
  kind: sum_of_cosines                 # a 5 cm circle in the horizontal plane, T = 2 s
  space: cartesian
  q0: current
  amplitude: [0.05, 0.05, 0.0]
  f1: [0.5, 0.5, 0.0]
  f2: 0.0
  phase: [1.5707963267948966, 0.0, 0.0]
controller:
  type: cartesian_impedance
  model: nominal                       # the link model, joints taken as rigid
  params:
    inertia: [5.0, 5.0, 5.0, 0.5, 0.5, 0.5]           # kg, kg m^2
    damping: [200.0, 200.0, 200.0, 10.0, 10.0, 10.0]  # N s/m, N m s/rad
    stiffness: [2000.0, 2000.0, 2000.0, 50.0, 50.0, 50.0]
simulation:
  duration_s: 4.0
  physics_dt_s: 0.00025
  control_dt_s: 0.001
  integrator: rk4
outputs:
  plots: true
  viewer: true
