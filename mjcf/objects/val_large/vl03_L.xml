<!-- pushjax procedural object vl03_L (pushjax.shapes). -->
<mujoco model="vl03_L">
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.01110 -0.00818 0" mass="0.35" diaginertia="1.292e-04 1.292e-04 1.652e-04"/>
      <geom name="vl03_L_a" type="box" size="0.02661 0.01711 0.02" pos="0.00000 -0.00949 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
      <geom name="vl03_L_b" type="box" size="0.01711 0.00949 0.02" pos="-0.00949 0.01711 0" friction="0.75 0.005 0.0001" rgba="0.3 0.6 0.9 1"/>
    </body>
  </worldbody>
</mujoco>
