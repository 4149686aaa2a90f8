<!-- pushjax procedural object eval00_box (pushjax.shapes). -->
<mujoco model="eval00_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.01068 0.01346 0" mass="0.35" fullinertia="1.3029e-04 3.8911e-04 4.2606e-04 -0.0000e+00 0 0"/>
      <geom name="eval00_box" type="box" size="0.05418 0.02677 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
