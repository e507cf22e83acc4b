# The flexible-joint plant on a real model: the UR10 with elastic harmonic-drive joints, driven by
# the Huang & Chien known-model controller (section II-A) in 6-D Cartesian impedance (position and
# orientation), torque input (the rotor torque H i_d of the perfect current is the command; a motor
# section would add the current loop (17)). The rigid-model Cartesian impedance baseline on the
# same plant: --set controller.type=cartesian_impedance with its own parameter names, see
# huang_chien_ur10_rigid.yaml.
#
# Values and sources:
# - links: example-robot-data's UR10 URDF (as every UR10 scenario of impctl).
# - transmissions: 101:1 harmonic drives (the ratio of UR's joints); link-side stiffness K of the
#   order of Harmonic Drive CSF/CSG catalogue K3 values for the sizes that carry the UR10's rated
#   torques (about 1e5 N m/rad for size 40, 5e4 for 32, 1.5e4 for 20 and below). These are
#   ORDER-OF-MAGNITUDE ASSUMPTIONS, not a measurement of a UR10.
# - rotor inertias (motor side): 1.0e-4 (shoulder), 5e-5 (elbow), 1.5e-5 kg m^2 (wrist), frameless
#   servo motors of those torque classes (assumed); reflected: 1.0, 1.0, 0.51, 0.15, 0.15, 0.15 kg m^2.
# - step: the stiffest mode (wrist 3 on its transmission) is about 1.2e3 rad/s: physics 0.25 ms.
name: huang_chien_ur10
description: UR10 with elastic harmonic-drive joints under the Huang & Chien known-model impedance controller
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
  type: huang_chien_known
  model: nominal
  params:
    impedance_inertia: [5.0, 5.0, 5.0, 0.5, 0.5, 0.5]           # kg, kg m^2
    impedance_damping: [200.0, 200.0, 200.0, 10.0, 10.0, 10.0]  # N s/m, N m s/rad
    impedance_stiffness: [2000.0, 2000.0, 2000.0, 50.0, 50.0, 50.0]
    lambda_gain: 20.0
    kd: [200.0, 200.0, 200.0, 10.0, 10.0, 10.0]
    reference_model_hz: 30.0
    reference_model_damping: 1.0
    derivative_cutoff_hz: 100.0
    task_axes: [x, y, z, rx, ry, rz]
simulation:
  duration_s: 4.0
  physics_dt_s: 0.00025
  control_dt_s: 0.001
  integrator: rk4
outputs:
  plots: true
  viewer: true
