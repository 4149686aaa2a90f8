<!-- pushjax procedural object val03_L (pushjax.shapes). -->
<mujoco model="val03_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00255 -0.00086 0" mass="0.35" diaginertia="1.726e-04 1.726e-04 2.518e-04"/>
      <geom name="val03_L_a" type="box" size="0.03285 0.01903 0.02" pos="0.00000 -0.01382 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="val03_L_b" type="box" size="0.01903 0.01382 0.02" pos="-0.01382 0.01903 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
