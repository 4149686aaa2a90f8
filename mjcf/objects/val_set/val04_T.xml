<!-- pushjax procedural object val04_T (pushjax.shapes). -->
<mujoco model="val04_T">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00621 -0.00377 0" mass="0.35" diaginertia="2.760e-04 2.760e-04 4.586e-04"/>
      <geom name="val04_T_a" type="box" size="0.04433 0.01127 0.02" pos="0.00000 0.03306 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="val04_T_b" type="box" size="0.01127 0.03306 0.02" pos="0.00000 -0.01127 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
