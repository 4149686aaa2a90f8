<!-- pushjax procedural object vl00_box (pushjax.shapes). -->
<mujoco model="vl00_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00046 -0.00643 0" mass="0.35" diaginertia="4.449e-04 4.449e-04 7.965e-04"/>
      <geom name="vl00_box" type="box" size="0.05843 0.02239 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
