<!-- pushjax procedural object val05_box (pushjax.shapes). -->
<mujoco model="val05_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.01294 -0.00878 0" mass="0.35" diaginertia="2.067e-04 2.067e-04 3.200e-04"/>
      <geom name="val05_box" type="box" size="0.03703 0.03134 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
