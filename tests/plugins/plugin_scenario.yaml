# A scenario using a third-party controller and reference (tests/plugins/impctl_example_plugin).
name: plugin_example
robot:
  name: planar_2dof
  q0: [0.3, 0.5]
plant:
  torque_limits: none
reference:
  kind: example_hold
  space: joint
  position: [0.0, 0.0]
controller:
  type: example_joint_spring
  model: none
  params:
    stiffness_nmprad: 20.0
    damping_nmsprad: 2.0
simulation:
  duration_s: 2.0
outputs: {plots: false, viewer: false, trajectory: false}
