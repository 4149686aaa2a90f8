<!-- pushjax procedural object vl10_box (pushjax.shapes). -->
<mujoco model="vl10_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.01179 0.00577 0" mass="0.35" diaginertia="2.388e-04 2.388e-04 3.844e-04"/>
      <geom name="vl10_box" type="box" size="0.04059 0.02811 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
