<!-- pushjax procedural object vl13_L (pushjax.shapes). -->
<mujoco model="vl13_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00239 0.00394 0" mass="0.35" diaginertia="1.900e-04 1.900e-04 2.867e-04"/>
      <geom name="vl13_L_a" type="box" size="0.03505 0.01101 0.02" pos="0.00000 -0.02404 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="vl13_L_b" type="box" size="0.01101 0.02404 0.02" pos="-0.02404 0.01101 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
