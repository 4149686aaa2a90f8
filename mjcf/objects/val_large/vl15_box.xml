<!-- pushjax procedural object vl15_box (pushjax.shapes). -->
<mujoco model="vl15_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.01028 -0.00285 0" mass="0.35" diaginertia="2.590e-04 2.590e-04 4.247e-04"/>
      <geom name="vl15_box" type="box" size="0.04266 0.03102 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
