<!-- pushjax procedural object train00_box (pushjax.shapes). -->
<mujoco model="train00_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00622 -0.00680 0" mass="0.35" diaginertia="1.873e-04 1.873e-04 2.813e-04"/>
      <geom name="train00_box" type="box" size="0.03472 0.01961 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
