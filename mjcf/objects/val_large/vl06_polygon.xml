<!-- pushjax procedural object vl06_polygon (pushjax.shapes). -->
<mujoco model="vl06_polygon">
  <asset>
    <mesh name="vl06_polygon_mesh" vertex="-0.045480 0.004842 -0.020000  -0.026933 -0.036966 -0.020000  0.018546 -0.041808 -0.020000  0.045480 -0.004842 -0.020000  0.026933 0.036966 -0.020000  -0.018546 0.041808 -0.020000  -0.045480 0.004842 0.020000  -0.026933 -0.036966 0.020000  0.018546 -0.041808 0.020000  0.045480 -0.004842 0.020000  0.026933 0.036966 0.020000  -0.018546 0.041808 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="-0.01053 0.00596 0" mass="0.35" diaginertia="2.907e-04 2.907e-04 4.881e-04"/>
      <geom name="vl06_polygon" type="mesh" mesh="vl06_polygon_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
