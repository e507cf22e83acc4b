<!--
  planar_2dof in MJCF: the same two-link planar arm as planar_2dof.urdf (Li & Ge, section 4;
  provenance of every value in README.md), written for impctl's MJCF loader test.
  m = 1 kg, l = 0.2 m, lc = 0.1 m per link; inertia about the CoM diag(0.001, 0.01, 0.01) kg m^2.
  Both joints rotate about z. Gravity is set by the scenario/loader, as for the URDF.
-->
<mujoco model="planar_2dof">
  <compiler angle="radian"/>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1" type="hinge" axis="0 0 1" range="-3.14159265358979 3.14159265358979"
             actuatorfrcrange="-100 100"/>
      <inertial pos="0.1 0 0" mass="1.0" diaginertia="0.001 0.01 0.01"/>
      <geom type="cylinder" size="0.015 0.1" pos="0.1 0 0" euler="0 1.5707963267948966 0" mass="0"/>
      <body name="link2" pos="0.2 0 0">
        <joint name="joint2" type="hinge" axis="0 0 1" range="-3.14159265358979 3.14159265358979"
               actuatorfrcrange="-100 100"/>
        <inertial pos="0.1 0 0" mass="1.0" diaginertia="0.001 0.01 0.01"/>
        <geom type="cylinder" size="0.015 0.1" pos="0.1 0 0" euler="0 1.5707963267948966 0" mass="0"/>
        <site name="ee" pos="0.2 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
