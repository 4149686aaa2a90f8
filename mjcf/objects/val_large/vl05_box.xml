<!-- pushjax procedural object vl05_box (pushjax.shapes). -->
<mujoco model="vl05_box">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00190 -0.00890 0" mass="0.35" diaginertia="1.640e-04 1.640e-04 2.347e-04"/>
      <geom name="vl05_box" type="box" size="0.03171 0.03164 0.02" pos="0.00000 0.00000 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
