<!-- pushjax procedural object vl08_L (pushjax.shapes). -->
<mujoco model="vl08_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00168 -0.00780 0" mass="0.35" diaginertia="1.895e-04 1.895e-04 2.856e-04"/>
      <geom name="vl08_L_a" type="box" size="0.03499 0.01943 0.02" pos="0.00000 -0.01556 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="vl08_L_b" type="box" size="0.01943 0.01556 0.02" pos="-0.01556 0.01943 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
