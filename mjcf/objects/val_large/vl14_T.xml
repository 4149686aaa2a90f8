<!-- pushjax procedural object vl14_T (pushjax.shapes). -->
<mujoco model="vl14_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00518 0.01467 0" mass="0.35" diaginertia="3.197e-04 3.197e-04 5.460e-04"/>
      <geom name="vl14_T_a" type="box" size="0.04837 0.01931 0.02" pos="0.00000 0.02906 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="vl14_T_b" type="box" size="0.01931 0.02906 0.02" pos="0.00000 -0.01931 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
