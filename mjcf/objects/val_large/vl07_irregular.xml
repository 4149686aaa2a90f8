<!-- pushjax procedural object vl07_irregular (pushjax.shapes). -->
<mujoco model="vl07_irregular">
  <asset>
    <mesh name="vl07_irregular_mesh" vertex="-0.037153 -0.004576 -0.020000  0.024611 -0.046141 -0.020000  0.013417 0.029080 -0.020000  -0.000874 0.021637 -0.020000  -0.037153 -0.004576 0.020000  0.024611 -0.046141 0.020000  0.013417 0.029080 0.020000  -0.000874 0.021637 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.00396 0.01353 0" mass="0.35" diaginertia="2.140e-04 2.140e-04 3.346e-04"/>
      <geom name="vl07_irregular" type="mesh" mesh="vl07_irregular_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
