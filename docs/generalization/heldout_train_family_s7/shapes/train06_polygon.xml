<!-- pushjax procedural object train06_polygon (pushjax.shapes). -->
<mujoco model="train06_polygon">
  <asset>
    <mesh name="train06_polygon_mesh" vertex="-0.028850 -0.011137 -0.020000  -0.004780 -0.030553 -0.020000  0.024070 -0.019416 -0.020000  0.028850 0.011137 -0.020000  0.004780 0.030553 -0.020000  -0.024070 0.019416 -0.020000  -0.028850 -0.011137 0.020000  -0.004780 -0.030553 0.020000  0.024070 -0.019416 0.020000  0.028850 0.011137 0.020000  0.004780 0.030553 0.020000  -0.024070 0.019416 0.020000"/>
  </asset>
  <worldbody>
    <body name="object" pos="0.5 0.15 0.02">
      <freejoint name="object_free"/>
      <inertial pos="0.00134 0.00322 0" mass="0.35" diaginertia="1.582e-04 1.582e-04 2.231e-04"/>
      <geom name="train06_polygon" type="mesh" mesh="train06_polygon_mesh" friction="0.75 0.005 0.0001" rgba="0.9 0.6 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
