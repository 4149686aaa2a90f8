<!-- pushjax procedural object train03_L (pushjax.shapes). -->
<mujoco model="train03_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00954 -0.00260 0" mass="0.35" diaginertia="1.572e-04 1.572e-04 2.211e-04"/>
      <geom name="train03_L_a" type="box" size="0.03079 0.01314 0.02" pos="0.00000 -0.01764 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="train03_L_b" type="box" size="0.01314 0.01764 0.02" pos="-0.01764 0.01314 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
