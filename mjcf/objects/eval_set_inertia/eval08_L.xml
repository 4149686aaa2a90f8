<!-- pushjax procedural object eval08_L (pushjax.shapes). -->
<mujoco model="eval08_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00437 0.00660 0" mass="0.35" fullinertia="1.6006e-04 1.6006e-04 2.2679e-04 5.5375e-05 0 0"/>
      <geom name="eval08_L_a" type="box" size="0.03185 0.01106 0.02" pos="0.00000 -0.02079 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="eval08_L_b" type="box" size="0.01106 0.02079 0.02" pos="-0.02079 0.01106 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
