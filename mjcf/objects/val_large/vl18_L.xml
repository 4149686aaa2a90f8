<!-- pushjax procedural object vl18_L (pushjax.shapes). -->
<mujoco model="vl18_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.01076 -0.00488 0" mass="0.35" diaginertia="2.010e-04 2.010e-04 3.086e-04"/>
      <geom name="vl18_L_a" type="box" size="0.03637 0.01700 0.02" pos="0.00000 -0.01937 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="vl18_L_b" type="box" size="0.01700 0.01937 0.02" pos="-0.01937 0.01700 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
