<!-- pushjax procedural object train08_L (pushjax.shapes). -->
<mujoco model="train08_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00473 -0.00885 0" mass="0.35" diaginertia="2.207e-04 2.207e-04 3.480e-04"/>
      <geom name="train08_L_a" type="box" size="0.03862 0.01517 0.02" pos="0.00000 -0.02345 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="train08_L_b" type="box" size="0.01517 0.02345 0.02" pos="-0.02345 0.01517 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
