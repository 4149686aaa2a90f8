<!-- pushjax procedural object val08_L (pushjax.shapes). -->
<mujoco model="val08_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00339 -0.00910 0" mass="0.35" diaginertia="2.245e-04 2.245e-04 3.557e-04"/>
      <geom name="val08_L_a" type="box" size="0.03905 0.01460 0.02" pos="0.00000 -0.02445 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="val08_L_b" type="box" size="0.01460 0.02445 0.02" pos="-0.02445 0.01460 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
