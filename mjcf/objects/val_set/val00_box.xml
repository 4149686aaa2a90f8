<!-- pushjax procedural object val00_box (pushjax.shapes). -->
<mujoco model="val00_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00904 0.00246 0" mass="0.35" diaginertia="1.474e-04 1.474e-04 2.014e-04"/>
      <geom name="val00_box" type="box" size="0.02938 0.02508 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
