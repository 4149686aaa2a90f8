<!-- pushjax procedural object vl12_irregular (pushjax.shapes). -->
<mujoco model="vl12_irregular">
  <asset>
    <mesh name="vl12_irregular_mesh" vertex="-0.036755 0.007754 -0.020000  -0.021087 -0.018830 -0.020000  -0.018397 -0.023124 -0.020000  0.006154 -0.008778 -0.020000  0.034485 0.014150 -0.020000  0.035600 0.028828 -0.020000  -0.036755 0.007754 0.020000  -0.021087 -0.018830 0.020000  -0.018397 -0.023124 0.020000  0.006154 -0.008778 0.020000  0.034485 0.014150 0.020000  0.035600 0.028828 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.01376 -0.00548 0" mass="0.35" diaginertia="2.888e-04 2.888e-04 4.842e-04"/>
      <geom name="vl12_irregular" type="mesh" mesh="vl12_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
