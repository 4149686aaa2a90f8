<!-- pushjax procedural object vl04_T (pushjax.shapes). -->
<mujoco model="vl04_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.01444 0.00622 0" mass="0.35" diaginertia="3.086e-04 3.086e-04 5.239e-04"/>
      <geom name="vl04_T_a" type="box" size="0.04739 0.01885 0.02" pos="0.00000 0.02854 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="vl04_T_b" type="box" size="0.01885 0.02854 0.02" pos="0.00000 -0.01885 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
