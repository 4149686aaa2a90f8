<!-- pushjax procedural object train05_box (pushjax.shapes). -->
<mujoco model="train05_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00220 0.00486 0" mass="0.35" diaginertia="2.031e-04 2.031e-04 3.129e-04"/>
      <geom name="train05_box" type="box" size="0.03662 0.01853 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
