<!-- pushjax procedural object train09_T (pushjax.shapes). -->
<mujoco model="train09_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00698 0.00901 0" mass="0.35" diaginertia="2.166e-04 2.166e-04 3.398e-04"/>
      <geom name="train09_T_a" type="box" size="0.03816 0.01377 0.02" pos="0.00000 0.02439 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="train09_T_b" type="box" size="0.01377 0.02439 0.02" pos="0.00000 -0.01377 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
