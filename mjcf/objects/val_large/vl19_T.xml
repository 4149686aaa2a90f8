<!-- pushjax procedural object vl19_T (pushjax.shapes). -->
<mujoco model="vl19_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00282 0.00712 0" mass="0.35" diaginertia="2.813e-04 2.813e-04 4.692e-04"/>
      <geom name="vl19_T_a" type="box" size="0.04484 0.01459 0.02" pos="0.00000 0.03025 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="vl19_T_b" type="box" size="0.01459 0.03025 0.02" pos="0.00000 -0.01459 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
