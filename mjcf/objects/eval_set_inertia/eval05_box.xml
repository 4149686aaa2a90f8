<!-- pushjax procedural object eval05_box (pushjax.shapes). -->
<mujoco model="eval05_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00830 0.00339 0" mass="0.35" fullinertia="1.5308e-04 2.0811e-04 2.6786e-04 -0.0000e+00 0 0"/>
      <geom name="eval05_box" type="box" size="0.03720 0.03020 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
